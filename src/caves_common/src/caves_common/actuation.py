"""What a flight controller's own loops hand its motor mixer: the one type the autopilot fakes
(caves_bridge) produce and the simulated vehicles (caves_sim.world) take."""
from dataclasses import dataclass
from typing import Callable, Optional, Tuple

AXES = ("forward", "lateral", "throttle", "roll", "pitch", "yaw")   # body FLU: x, y, z, p, q, r


@dataclass
class VehicleState:
    """A vehicle's state as REP 103 sees it: attitude of FLU in ENU, body rates, world z and its
    rate (up), and the body's forward and leftward speed through the water."""
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    p: float = 0.0
    q: float = 0.0
    r: float = 0.0
    z: float = 0.0
    w: float = 0.0
    u: float = 0.0
    v: float = 0.0


InnerLoop = Callable[[VehicleState, float], Tuple[float, ...]]


@dataclass(frozen=True)
class MixerInput:
    """Per body axis (AXES), -1..1 of the thrust the vehicle's thrusters give on that axis alone:
    ArduPilot's AP_Motors6DOF / AP_MotorsUGV inputs and PX4's normalised torque and thrust
    setpoints, in REP 103's body frame (the fakes convert from the firmware's FRD).
    With a loop, the autopilot's inner loop is run by the vehicle at each integration step
    (loop(state, dt) -> inputs), as fast as the firmware runs it, and inputs is unused."""
    inputs: Tuple[float, ...]
    loop: Optional[InnerLoop] = None
