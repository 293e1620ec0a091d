"""udpin: each MAVLink message with the address it came from, and the link pinned to the FCU.

pymavlink's udpin (mavutil.mavudp) answers every address it has heard from and parses one
datagram's messages across later reads, so a message cannot be traced to its sender; a flooder
claiming the FCU's ids was answered in the FCU's place. Here a datagram's messages are all parsed
at once and carry its address (``source``). Once the bridge trusts the FCU's heartbeat, ``pin``
connects the socket to that address: the kernel then drops every other sender's datagram before
it costs the bridge anything, and replies go to the FCU alone. A new connection (a reconnect
after the link was lost) starts unpinned.
"""
import collections
from typing import Deque, Optional, Tuple

Address = Tuple[str, int]
MAX_DATAGRAM = 65535


class UdpPin:
    def __init__(self, conn) -> None:
        """conn: a pymavlink mavudp listening (udpin); its recv_msg is replaced by ours."""
        self.conn = conn
        self.pinned: Optional[Address] = None
        self.source: Optional[Address] = None       # of the message recv_msg returned last
        self.dropped = 0                            # datagrams from others while pinned
        self._pending: Deque = collections.deque()
        conn.recv_msg = self.recv_msg

    def recv_msg(self):
        """mavudp.recv_msg, one datagram's messages at a time, each with its sender."""
        conn = self.conn
        while not self._pending:
            try:
                data, address = conn.port.recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return None
            except ConnectionRefusedError:   # an ICMP error for an earlier reply: no data
                return None
            if self.pinned is not None and address != self.pinned:
                self.dropped += 1            # queued before the pin: never parsed
                continue
            if conn.first_byte:
                conn.auto_mavlink_version(data)
            if self.pinned is None:
                conn.clients.add(address)
            for msg in conn.mav.parse_buffer(data) or ():
                self._pending.append((msg, address))
        msg, self.source = self._pending.popleft()
        conn.post_message(msg)
        return msg

    def pin(self, address: Address) -> None:
        """From now on only this address is heard and answered."""
        if self.pinned == address:
            return
        self.conn.port.connect(address)
        self.pinned = address
        self.conn.clients.clear()
        self.conn.clients.add(address)
        self._pending = collections.deque(m for m in self._pending if m[1] == address)


def pin_of(conn) -> Optional[UdpPin]:
    """A UdpPin for a listening UDP connection, None for any other kind (serial, tcp, udpout)."""
    if getattr(conn, "udp_server", False) and hasattr(conn, "port"):
        return UdpPin(conn)
    return None
