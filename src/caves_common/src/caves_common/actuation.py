"""What a flight controller's own loops hand its motor mixer: the one type the autopilot fakes
(caves_bridge) produce and the simulated vehicles (caves_sim.world) take."""
from dataclasses import dataclass
from typing import Tuple

AXES = ("forward", "lateral", "throttle", "roll", "pitch", "yaw")   # body FLU: x, y, z, p, q, r


@dataclass(frozen=True)
class MixerInput:
    """Per body axis (AXES), -1..1 of the thrust the vehicle's thrusters give on that axis alone:
    ArduPilot's AP_Motors6DOF / AP_MotorsUGV inputs and PX4's normalised torque and thrust
    setpoints, in REP 103's body frame (the fakes convert from the firmware's FRD)."""
    inputs: Tuple[float, ...]
