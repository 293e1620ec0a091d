"""The FCU link from its heartbeats: waiting (none yet), up, or lost (none for timeout_s)."""
from typing import Optional

WAITING, UP, LOST = "waiting", "up", "lost"


class LinkMonitor:
    def __init__(self, timeout_s: float) -> None:
        self.timeout_s = timeout_s
        self.last_beat: Optional[float] = None
        self.state = WAITING
        self.losses = 0

    def beat(self, now: float) -> Optional[str]:
        """A heartbeat arrived; returns 'recovered' if the link had been lost."""
        self.last_beat = now
        previous, self.state = self.state, UP
        return "recovered" if previous == LOST else None

    def update(self, now: float) -> Optional[str]:
        """Returns 'lost' once, when the heartbeats stop for over timeout_s."""
        if self.state == UP and self.last_beat is not None \
                and now - self.last_beat > self.timeout_s:
            self.state = LOST
            self.losses += 1
            return "lost"
        return None

    def age(self, now: float) -> Optional[float]:
        return None if self.last_beat is None else now - self.last_beat
