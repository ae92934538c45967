# Two-link ("two-arm") planar co-manipulation robot, Jlassi (2013) Part II §3.2, Part III §4.3
# and §5.5 (seed 001; docs/sources.md, comanipulation §3.2). SI units.
# Coordinates: absolute link angles q1, q2 from the horizontal; the human force acts at P.
# Values marked [assumption] are not in the thesis.
rig:
  name: twolink
  model: twolink                 # lib/sim/models/twolink.h
  period_us: 1000

model:
  link1:
    mass: 10.0                    # m1, kg (III.4.3.2 = III.5.5)
    length: 5.0                   # L1, m (III.4.3.2 = III.5.5)
  link2:
    mass: 8.0                     # m2, kg (III.4.3.2 = III.5.5)
    length: 4.0                   # L2, m (III.4.3.2 = III.5.5)
  payload:
    mass: 2.0                     # M, kg, point mass at P (III.4.3.2 = III.5.5)
  joint1:
    viscous_friction: 0.0         # f1, N m s/rad: the thesis simulates without friction
                                  # (III.5.3.1); [assumption] the viscous law for C_fo1 (II.3.2.145)
  joint2:
    viscous_friction: 0.0         # f2, N m s/rad: as f1, for C_fo2 [assumption: viscous law]
  gravity: 9.81                   # g, m/s^2 (III.4.3.2 = III.5.5)
  initial:                        # at rest, the start of runs R1-R3 (III.4.3.2 = III.5.5)
    q1: -1.0471975511965976       # q1(0) = -pi/3, rad
    q2: 0.17453292519943295       # q2(0) = pi/18, rad (absolute angle of link 2)

plant:
  watchdog_us: 5000
  lockstep_resend_us: 100000
  duration_s: 0
  rtol: 1.0e-8
  atol: 1.0e-10

controller:
  law: comanip                    # lib/laws/comanip.h: the RTTG feeding the co-manipulation law
  position:                       # (the cascade's gains: unused by this law, required by the file)
    kp: 10.0
    limit: 5.0
  speed:
    kp: 10.0
    limit: 1000.0
  start_enabled: false

teleop:
  rate_hz: 100
