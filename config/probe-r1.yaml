# Tele-echography probe holder, axis 1 (seed DS03; docs/sources.md, probe).
# SI units. Values marked [assumption] are not in the seed; [derived] ones are computed in
# docs/tuning.md from the seed's model.
rig:
  name: probe-r1
  model: dcaxis                   # lib/sim/models/dcaxis.h: one DC-motor axis, voltage in
  period_us: 1000                 # 1 kHz
  channel_prefix: ""

model:
  joint: R1
  initial_position: 0.0           # rad, stretched-arm reference
  motor:                          # seed Fig. 14
    resistance: 4.1               # R, ohm
    inductance: 0.18e-3           # L, H (tau_e = L/R = 43.9 us)
    back_emf: 1.6e-2              # k_e, V/(rad/s)
    torque_constant: 1.6e-2       # k_c, N m/A
    inertia: 8.6e-6               # J_eq at the motor shaft, kg m^2 (max of 7.2e-6 .. 8.6e-6)
    viscous_friction: 0.0         # [assumption] the seed models none
    supply_voltage: 24.0          # [assumption] amplifier saturation, V
  transmission:
    reducer: 0.0325732899         # r = 1/30.7
    pulley_in: 0.013              # D1 on the reducer output, m
    pulley_out: 0.042             # D0 on axis 1, m: ratio -(D1/D0) r = -0.01008

plant:
  watchdog_us: 5000               # a command may be applied until 5 ms after its state
  lockstep_resend_us: 100000
  duration_s: 0                   # run until stopped
  rtol: 1.0e-8
  atol: 1.0e-10

controller:
  position:                       # joint rad -> joint speed reference rad/s [derived]
    kp: 55.0                      # 1/s: linear 5 % response 45 ms (seed exigence 1.2.1.2)
    ki: 0.0                       # the speed PI already removes static error (docs/tuning.md)
    kd: 0.0
    derivative_hz: 100.0
    limit: 13.0                   # rad/s joint = 1290 rad/s motor, 86 % of no-load speed at 24 V
  speed:                          # motor rad/s -> armature volts [derived]
    kp: 0.551                     # V/(rad/s): crossover 250 rad/s = kp K_m / tau_em
    ki: 4.0                       # V/rad: kp / tau_em, cancels the mechanical pole
    kd: 0.0
    limit: 24.0                   # V, = supply
  acceleration_ff: 2.2038e-3       # V per motor rad/s^2 = R J_eq / k_c [derived]: the current a
                                  #   target acceleration needs, ahead of the speed error
  state_timeout_us: 50000
  status_period_us: 20000         # RIG_STATUS at 50 Hz
  start_enabled: false            # an operator enables (rig-operator enable); demo sets true

teleop:
  rate_hz: 100
  lead_us: 10000
  script: probe-demo.csv
  feed_forward: true              # the script's slope as velocity feed-forward

can:                              # the CAN backend (plant --backend can) and rig-candrive: lib/rig/can_rig.h
  interface: can0
  bitrate: 1000000                # bit/s
  bus_load_limit: 0.8             # SYNC + 1 RPDO + 2 TPDOs of 6 bytes a ms: 40 % worst case
  heartbeat_ms: 100
  heartbeat_timeout_ms: 300
  rpdo_timeout_ms: 20
  joint:
    R1:
      node: 1
      mode: csv                   # the amplifiers are voltage-driven DC motors: over CAN the drive
                                  #   closes the speed loop (controller.speed_loop: drive, plant.drive.speed)
      counts_per_rev: 4096        # [assumption] 1024-line quadrature encoder on the motor shaft
      rated_torque: 3.0           # N m at the joint [assumption] ~2 A: 2 * k_c / 0.01008
      eds: eds/hilrig-drive.eds   # the drive's CiA 306 EDS (rig-candrive's); a real drive's file here
