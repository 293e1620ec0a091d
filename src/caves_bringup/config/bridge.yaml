# caves_bridge/fcu_bridge: each robot's link to its PX4 (docs/robots.md). The FCU URL and baud
# come from the launch (auv.launch / asv.launch fcu_url:=...).
setpoint_rate_hz: 20.0      # velocity setpoints streamed always (PX4 needs > 2 Hz; we keep >= 10)
heartbeat_rate_hz: 1.0      # our HEARTBEAT, as an onboard computer
cmd_vel_timeout_s: 0.5      # no cmd_vel for longer: zero-velocity setpoints
fcu_timeout_s: 2.0          # no FCU HEARTBEAT for longer: link lost (error), reconnect
reconnect_period_s: 1.0     # how often to reopen the connection while the link is lost
offboard_stream_s: 1.0      # PX4: setpoints must stream for over this before OFFBOARD
command_timeout_s: 3.0      # wait for COMMAND_ACK and the mode or arming in the HEARTBEAT
pressure_message: SCALED_PRESSURE2   # the Bar30 on BlueROV2; SCALED_PRESSURE for the FCU's own
attitude_rate_hz: 50.0      # asked of PX4 (SET_MESSAGE_INTERVAL) each time the link comes up
pressure_rate_hz: 20.0      # likewise for pressure_message: U's self-state times out after 0.5 s
water_density_kg_m3: 997.0  # fresh water (pond); 1025 for sea water
surface_pressure_hpa: 0.0   # 0: calibrate from the first surface_samples (robot at the surface)
surface_samples: 20
system_id: 1                # ours: the vehicle's system id, onboard-computer component
component_id: 191
fcu_system_id: 1            # the FCU we obey and command: PX4's MAV_SYS_ID (default 1) and its
fcu_component_id: 1         # autopilot component; MAVLink from anyone else is ignored, counted
signing_key: ""             # MAVLink 2 signing: the 32-byte key shared with PX4, as 64 hex
                            # digits; "" = unsigned (docs/security.md)
# The autopilot profile (caves_bridge/profiles.py, docs/robots.md): how cmd_vel reaches the FCU.
# The launch's autopilot:= overrides it. px4_velocity: a PX4 that flies velocity setpoints (the
# paper's stack); px4_uuv: stock PX4 UUV modules; ardusub: stock ArduSub (a BlueROV2 as it ships);
# ardurover: stock ArduPilot Rover on the boat (S).
autopilot: px4_velocity
# Per profile: keys that differ from the ones above, and `firmware`: the FCU parameters the
# profile's mapping assumes (`caves fcu-check` reads them on the vehicle and says what differs).
profiles:
  px4_velocity: {}
  px4_uuv:
    firmware: {UUV_THRUST_SAT: 0.1}     # uuv_att_control clips thrust_body to this (default 0.1)
  ardusub:
    system_id: 255                      # ArduSub takes MANUAL_CONTROL only from SYSID_MYGCS
    component_id: 190
    firmware: {JS_GAIN_DEFAULT: 0.5, JS_THR_GAIN: 1.0, ACRO_YAW_P: 3.375, PILOT_SPEED_UP: 100.0,
               PILOT_SPEED_DN: 0.0, THR_DZ: 100}   # ArduSub 4.5's defaults
  ardurover:
    system_id: 255                      # Rover takes RC overrides only from SYSID_MYGCS
    component_id: 190
    firmware: {PILOT_STEER_TYPE: 0}     # 0 (default): steering reversed astern, compensated
# The paper's low level tau = Lambda_K u (eq:sys_inputs) for autopilots that take thrust: the
# mixer fraction per m/s (per rad/s for yaw) = Lambda_K / the vehicle's full thrust on that axis
# (config/sim.yaml lambda_k over the thrusters' axis maximum; a test keeps the two equal).
thrust_per_velocity:
  auv: {x: 0.3276, y: 0.2557, z: 0.4333, yaw: 0.01324}
  asv: {x: 0.29, y: 0.29, yaw: 0.06956}
