"""Physical constants, each defined once with its source (the simulator's vehicles, the bridge's
depth from pressure)."""

# Standard acceleration of gravity, m/s^2 (3rd CGPM, 1901; ISO 80000-3): the value of PX4's
# CONSTANTS_ONE_G (src/lib/geo/geo.h) and ArduPilot's GRAVITY_MSS (AP_Math/definitions.h).
STANDARD_GRAVITY = 9.80665
