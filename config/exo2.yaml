# Two-axis rehabilitation exoskeleton (seed 000_5bad0bc21c36caa1, Centrale-Supelec PSI 2010;
# docs/sources.md, exo2). SI units. Values marked [assumption] are not in the seed.
# Sign conventions (lib/sim/models/exo2.h): q = (gamma, delta); the seed's equations put gravity
# along +z of R0 (the arm hangs at q = 0); F = (X_F, Z_F) is the patient force at the tip B.
rig:
  name: exo2
  model: exo2                     # lib/sim/models/exo2.h
  period_us: 1000

model:
  arm:                            # body 1, motors included
    length: 0.350                 # l1 = OA, m
    mass: 2.3                     # m1, kg
    center_of_mass: 0.050         # lambda1: OG1 = lambda1 z1, m
    inertia:                      # I(G1, 1) in (x1, y1, z1), kg m^2
      x: 2.4e-2                   # A1 (out of plane, not used by the planar model)
      y: 2.3e-2                   # B1 (about the joint axis y)
      z: 2.1e-3                   # D1 (not used by the planar model)
  forearm:                        # body 2
    length: 0.270                 # l2 = AB, m
    mass: 0.3                     # m2, kg
    center_of_mass: 0.135         # lambda2: AG2 = lambda2 z2, m
    inertia:                      # I(G2, 2) in (x2, y2, z2), kg m^2
      x: 1.8e-3                   # A2 (not used by the planar model)
      y: 1.8e-3                   # B2 (about the joint axis y)
      z: 4.3e-5                   # D2 (not used by the planar model)
  gravity: 9.81                   # g, m/s^2
  actuator:                       # seed requirements, joint torque
    transient_torque: 200.0       # 4 x 50 N m, transient maximum: the saturation
    continuous_torque: 50.0       # steady-state maximum: monitored (aux outputs), not clamped
  operating_force:                # F0 of the seed's linearisation (Q6): what rig-modal reports
    x_f: 0.0                      # X_F0, N
    z_f: -5.0                     # Z_F0, N
  initial:                        # [assumption] the seed's operating point q0, also the start
    gamma: 0.6                    # gamma_0, rad    of its force-step test case (a)
    delta: 0.7                    # delta_0, rad

plant:
  watchdog_us: 5000
  lockstep_resend_us: 100000
  duration_s: 0
  rtol: 1.0e-8
  atol: 1.0e-10
  scenario: scenarios/exo2-force-step.csv   # the seed's case (a): Z_F step of -1 N at t0 = 1 s

controller:
  law: stiffness                  # lib/laws/stiffness.h: computed torque + designed stiffness
  position:                       # (the cascade's gains: unused by this law, required by the file)
    kp: 10.0
    limit: 5.0
  speed:
    kp: 10.0
    limit: 200.0
  start_enabled: false

law:
  stiffness:                      # seed requirement 1.2: |dZ_F/dgamma| = K1, |dZ_F/ddelta| = K2
    k1: 500.0                     # N/rad
    k2: 500.0                     # N/rad
    damping: 0.7                  # xi of both responses (seed Q9)
    gamma0: 0.6                   # the operating point q0 of the seed's Q6, rad: the reference
    delta0: 0.7                   # while no target is in effect

teleop:
  rate_hz: 100
