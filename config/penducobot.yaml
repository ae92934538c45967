# Penducobot: actuated arm carrying a passive pendulum, Jlassi (2013) Part II §3.1, Part III
# §3.2-3.3 (seed 001; docs/sources.md, comanipulation §3.1). SI units.
# Coordinates: theta (arm, from the horizontal), alpha = theta + phi + 3 pi/2 (rod, absolute).
# Values marked [assumption] are not in the thesis.
rig:
  name: penducobot
  model: penducobot                 # lib/sim/models/penducobot.h
  period_us: 1000

model:
  arm:
    mass: 10.0                    # m, kg, homogeneous bar (III.3.3)
    length: 5.0                   # L = |OP|, m, where the human pushes (III.3.3)
    viscous_friction: 0.8         # f_O, N m s/rad at O (III.3.3, printed "NM(rad/s)")
  pendulum:
    pivot_distance: 4.0           # l = |OA|, m (III.3.3)
    mass: 2.0                     # mu, kg, point mass at M (III.3.3)
    length: 0.5                   # h = |AM|, m, massless rod (III.3.3)
    viscous_friction: 0.8         # f_A, N m s/rad at A (III.3.3: f_O = f_A = 0.8)
  gravity: 9.81                   # g, m/s^2 [assumption]: the penducobot chapter states none;
                                  # 9.81 is the two-link chapter's (III.4.3.2)
  initial:                        # at rest, the start of runs P2/P3 (III.3.3)
    theta: -0.7853981633974483    # theta(0) = -45 deg, rad
    alpha: 4.71238898038469       # alpha(0) = theta + phi + 3 pi/2 = 3 pi/2 with phi(0) = 45 deg:
                                  # the pendulum hangs, an equilibrium (III.3.2.8)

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

law:
  rttg:                           # the thesis' penducobot settings (III.3.2.2)
    f_th: 4.475                   # N, signed thresholds +-4.475 N
    f_th_minus: 4.475
    eps_rise: 0.6                 # s
    eps_fall: 0.3                 # s
    V0: 0.25                      # m/s at P: omega0 = V0 / L = 0.05 rad/s (the thesis' 0.2 rad/s
                                  #   would be 1 m/s, over the ISO 10218 bound the RTTG enforces)

teleop:
  rate_hz: 100
