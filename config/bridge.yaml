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
