# Tele-echography probe holder (seed DS03; docs/sources.md, probe): rotary axes
# R1, R2, R3 of the spherical wrist and the translation T pressing the probe on the skin.
# SI units, angles in rad. [assumption] marks what the seed does not give.
rig:
  name: probe
  model: probe                    # lib/sim/models/probe.h
  period_us: 1000

model:
  motor:                          # seed Fig. 14 (axis 1); axes 2, 3 and T use the same [assumption]
    resistance: 4.1               # R, ohm
    inductance: 0.18e-3           # L, H
    back_emf: 1.6e-2              # k_e, V/(rad/s)
    torque_constant: 1.6e-2       # k_c, N m/A
    viscous_friction: 0.0         # [assumption] the seed models none
    supply_voltage: 24.0          # [assumption]
  transmission:                   # axis 1's reducer and pulleys, also on R2, R3 [assumption]
    reducer: 0.0325732899         # r = 1/30.7
    pulley_in: 0.013              # D1, m
    pulley_out: 0.042             # D0, m
  inertia:                        # J_eq at each motor shaft, kg m^2
    r1: 8.6e-6                    # seed: 7.2e-6 .. 8.6e-6 (the max, for design)
    r2: 8.6e-6                    # [assumption] as R1
    r3: 8.6e-6                    # [assumption] as R1
    t: 2.0e-6                     # [assumption] motor rotor and screw
  geometry:
    alpha: 0.39269908169872414    # 22.5 deg between successive axes
  stops:                          # seed: theta1 in [-165, 165] deg, theta2 in [20, 340] deg
    r1_min: -2.8797932657906435
    r1_max: 2.8797932657906435
    r2_min: 0.3490658503988659
    r2_max: 5.934119456780721
    stiffness: 1.0e4              # [assumption] N m/rad at the joint
    damping: 30.0                 # [assumption] N m s/rad (about 0.5 of critical on R1)
  translation:
    lead: 0.002                   # [assumption] ball screw, m per revolution
    carriage_mass: 0.5            # [assumption] kg
  skin:                           # [assumption] soft tissue, unilateral spring-damper
    position: 0.01                # T travel at first contact, m
    stiffness: 1000.0             # N/m (1 N/mm)
    damping: 10.0                 # N s/m
  initial:
    r1: 0.0
    r2: 1.5707963267948966        # [assumption] 90 deg: theta2 = 0 (arm stretched) is outside the stops
    r3: 0.0
    t: 0.0

plant:
  watchdog_us: 5000
  lockstep_resend_us: 100000
  duration_s: 0
  rtol: 1.0e-8
  atol: 1.0e-10

controller:                       # the cascade of config/probe-r1.yaml, per axis
  laws: probe                     # rig-operator law probe: follow the expert (lib/laws/probe_law.h)
  position:
    kp: 55.0
    limit: 13.0
  speed:
    kp: 0.551
    ki: 4.0
    limit: 24.0
  start_enabled: false

teleop:
  rate_hz: 100

can:                              # lib/rig/can_rig.h. Four CSV axes at 1 ms are 143 % of 1 Mbit/s worst
  interface: can0                 #   case (practice.md: 4 axes too much): the CAN backend refuses
  bitrate: 1000000                #   this cycle (bus_load_limit), as it should
  joint:                          # [assumption] as probe-r1; T's rated torque: N at the carriage
    R1: {node: 1, mode: csv, counts_per_rev: 4096, rated_torque: 3.0, eds: eds/hilrig-drive.eds}
    R2: {node: 2, mode: csv, counts_per_rev: 4096, rated_torque: 3.0, eds: eds/hilrig-drive.eds}
    R3: {node: 3, mode: csv, counts_per_rev: 4096, rated_torque: 3.0, eds: eds/hilrig-drive.eds}
    T:  {node: 4, mode: csv, counts_per_rev: 4096, rated_torque: 50.0, eds: eds/hilrig-drive.eds}
