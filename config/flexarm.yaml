# Single flexible link: hub motor, Euler-Bernoulli beam, payload at the tip (Saad 2003, thesis
# Polytechnique Montreal; docs/sources.md, flexarm; model lib/sim/models/flexarm.h).
# SI units. Values are TAB 7.1 ("Parametres pour le controle", chapters 7-8) unless marked
# [assumption] (not in the thesis). Only the model: section; the rest of the rig file is
# written elsewhere.
rig:
  name: flexarm
  model: flexarm                  # lib/sim/models/flexarm.h
  period_us: 1000

model:
  hub:
    inertia: 0.01                 # I_m, motor inertia at the hub, kg m^2 (TAB 7.1)
    friction: 0.05                # b_m, viscous friction, N m s/rad (TAB 7.1)
  beam:
    length: 1.1                   # L, m (TAB 7.1)
    mass_per_length: 0.624        # rho, kg/m (TAB 7.1)
    bending_stiffness: 12.85      # EI_z, N m^2 (TAB 7.1)
    damping: 0.001                # kappa_e, Kelvin-Voigt, s: B_ff = kappa_e K_ff (TAB 7.1, (3.18))
    thickness: 3.1e-3             # t, m [assumption] a 3.1 mm strip fits rho and EI (digest §1.4);
                                  #   scales the gauges' strain eps = (t/2) v''
  payload:
    mass: 0.31                    # M_c, kg (TAB 7.1)
    inertia: 0.0037               # I_c about its centre of mass, kg m^2 (TAB 7.1)
    offset: 0.0                   # r_c, centre of mass beyond the tip, m [assumption] not in
                                  #   TAB 7.1; r_c = 0 reproduces the thesis's numbers
  plane: horizontal               # g = 0 (chapter 7); vertical: g = 9.81, theta = 0 hangs down
  dynamics: nonlinear             # (3.20)-(3.22) with the full M(q); reduced = (8.1); linear = (7.1)
  shapes: cp                      # clamped-payload eigenfunctions, as in the chapter-7 control
                                  #   model; cs-c (splines on curvatures) is the thesis's
                                  #   modelling recommendation (then modes = elements + 1)
  mesh: uniform                   # cs-c only: uniform L/n, or nested (TAB 5.2)
  modes: 3                        # nu, flexible coordinates (§7.5: 3 clamped-payload modes);
                                  #   alpha_c = 0.8804 for this model (flexarm_alpha_critical)
  gauges: 4                       # strain gauges used [assumption] none in the thesis; the
                                  #   alpha law fits the modes to them: at least one per mode
  gauge1:
    position: 0.05                # x from the hub, m [assumption] near the root (max curvature)
  gauge2:
    position: 0.40                # x, m [assumption]
  gauge3:
    position: 0.75                # x, m [assumption]
  gauge4:
    position: 1.05                # x, m [assumption] near the tip (fit condition number 1.45)
  initial_angle: 0.0              # theta at t = 0, rad [assumption]

plant:
  watchdog_us: 5000
  max_force: 5.0                  # N, a RIG_FORCE on the tip beyond it is refused: 5 N bends the
                                  #   strip 0.17 m (F L^3 / 3 EI); 100 N made CVODE fail (issue 12)
  lockstep_resend_us: 100000
  duration_s: 0
  rtol: 1.0e-8
  atol: 1.0e-10

controller:
  law: alpha                      # lib/laws/alpha.h: the alpha-output passive law
  position:                       # (the cascade's gains: unused by this law, required by the file)
    kp: 10.0
    limit: 5.0
  speed:
    kp: 1.0
    limit: 10.0
  start_enabled: false

law:
  alpha:                          # flexarm.md section 5.1, target 14b
    alpha: 0.8                    # below alpha_c = 0.8804 (refused within margin of it)
    form: passive                 # C(s) = K s / (1 + tau_f s) on r - q_alpha
    K: 10.0
    tau_f: 0.02                   # s
    margin: 0.05

teleop:
  rate_hz: 100

can:                              # lib/rig/can_rig.h: hub drive in torque, the gauges on one amplifier
  interface: can0
  bitrate: 1000000                # SYNC + RPDO(4) + 2 TPDO(6) + gauges TPDO(8) a ms: 52 % worst case
  joint:
    hub:
      node: 1
      mode: cst                   # the alpha law commands hub torque (MODE_TORQUE -> 0x6071)
      counts_per_rev: 524288      # [assumption] 19-bit absolute encoder on the hub (direct drive)
      rated_torque: 30.0          # N m [assumption]; 0x6071/0x6077 in per mille: 30 mN m a count, up to
                                  #   32000 = 960 N m: the alpha law's pi/2 step asks K pi/2 / tau_f = 785 N m
      eds: eds/hilrig-drive.eds   # the drive's CiA 306 EDS (rig-candrive's: it boots in CSV, the master sets CST)
  gauges:
    node: 10
    counts_per_strain: 5.0e5      # [assumption] amplifier: 2 microstrain a count, +-0.065 (the linear
                                  #   model's pi/2 step bends the root gauge to 0.041)
    eds: eds/hilrig-gauges.eds    # the four-input amplifier's CiA 306 EDS
