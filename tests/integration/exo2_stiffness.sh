#!/usr/bin/env bash
# The exo2 stiffness law (computed torque, Kp and Kv designed from the model's linearisation) on
# the nonlinear plant, real processes in lockstep, against an independent computation from the
# seed's printed equations (below, in Python: its own A(q), Q(q), linearisation and design):
#  (a) from q0 = (0.6, 0.7) under F0 = (0, -5) N, a -1 N step of Z_F at 1 s: the static joint
#      deflections give |dZ_F/dgamma|, |dZ_F/ddelta| within 5 % of 500 N/rad, and each response's
#      overshoot gives xi = 0.7 +- 0.05;
#  (b) from zero initial conditions under X_F = 50 N, Z_F = -50 N, reaching q0: the arm settles at
#      the equilibrium the design predicts, torques stay inside 200 N m; the peak torque and the
#      time above the continuous 50 N m are reported.
source "$(dirname "$0")/common.bash"
w=$(workdir exo2_stiffness)
url=$(bus_url 7720)
run() {   # run NAME DURATION ARGS...
  local name=$1 duration=$2; shift 2
  bash "$here/scripts/launch.sh" exo2 --lockstep --out "$w/$name" --lcm-url "$url" --duration "$duration" \
       --set controller.start_enabled=true "$@" || notok "$name: the run completes"
  "$bin/rig-logcsv" "$w/$name/states.lcm" RIG_STATE > "$w/$name.csv"
  "$bin/rig-logcsv" "$w/$name/log.lcm" RIG_STATUS > "$w/$name-status.csv"
}
run step 4 --no-teleop --set plant.scenario=scenarios/exo2-force-step.csv
run push 6 --set plant.scenario=scenarios/exo2-push.csv --set teleop.script=scenarios/exo2-reach-q0.csv \
    --set model.initial.gamma=0 --set model.initial.delta=0

cat > "$w/seed.py" <<'PY'
# The seed's model (exo2.md "Equations"), written out independently of lib/sim/models/exo2.c.
import math
l1, m1, lam1, B1 = 0.350, 2.3, 0.050, 2.3e-2
l2, m2, lam2, B2 = 0.270, 0.3, 0.135, 1.8e-3
def A(q):
    c = math.cos(q[1])
    a11 = B1 + B2 + m1 * lam1**2 + m2 * l1**2 + m2 * lam2**2 + 2 * m2 * l1 * lam2 * c
    a12 = B2 + m2 * lam2**2 + m2 * l1 * lam2 * c
    return [[a11, a12], [a12, B2 + m2 * lam2**2]]
def Q(q):
    g, gd = q[0], q[0] + q[1]
    return [[-(l1 * math.cos(g) + l2 * math.cos(gd)), l1 * math.sin(g) + l2 * math.sin(gd)],
            [-l2 * math.cos(gd), l2 * math.sin(gd)]]
def solve(a, b):
    d = a[0][0] * a[1][1] - a[0][1] * a[1][0]
    return [(b[0] * a[1][1] - a[0][1] * b[1]) / d, (a[0][0] * b[1] - a[1][0] * b[0]) / d]
def N(q, f):   # seed Q5: qdd = U + N, N = -A^-1 Q F
    qm = Q(q)
    return [-v for v in solve(A(q), [qm[0][0] * f[0] + qm[0][1] * f[1], qm[1][0] * f[0] + qm[1][1] * f[1]])]
def jac(fn, x, h=1e-6):
    cols = []
    for j in range(2):
        xp, xm = list(x), list(x)
        xp[j] += h; xm[j] -= h
        fp, fm = fn(xp), fn(xm)
        cols.append([(fp[i] - fm[i]) / (2 * h) for i in range(2)])
    return [[cols[j][i] for j in range(2)] for i in range(2)]
q0, f0, K, xi = [0.6, 0.7], [0.0, -5.0], [500.0, 500.0], 0.7
At = jac(lambda q: N(q, f0), q0)
Ht = jac(lambda f: N(q0, f), f0)
w2 = [K[i] * abs(Ht[i][1]) for i in range(2)]
Kp = [[At[i][j] + (w2[i] if i == j else 0) for j in range(2)] for i in range(2)]
U0 = [-v for v in N(q0, f0)]
def equilibrium(f):   # U0 + Kp (q0 - q) + N(q, f) = 0, by Newton
    g = lambda q: [U0[i] + Kp[i][0] * (q0[0] - q[0]) + Kp[i][1] * (q0[1] - q[1]) + N(q, f)[i] for i in range(2)]
    q = list(q0)
    for _ in range(50):
        step = solve(jac(g, q), g(q))
        q = [q[i] - step[i] for i in range(2)]
    return q
PY
check "(a) stiffness within 5 % of 500 N/rad, xi from overshoot 0.7 +- 0.05 (both joints)" python3 - "$w" <<'PY'
import csv, math, sys
rows = list(csv.DictReader(open(f"{sys.argv[1]}/step.csv")))
def mean(t0, t1, k):
    v = [float(r[k]) for r in rows if t0 <= int(r["utime"]) * 1e-6 < t1]
    return sum(v) / len(v)
ok = True
for k in ("gamma", "delta"):
    before, after = mean(0.8, 1.0, k + ".position"), mean(3.5, 4.0, k + ".position")
    d = after - before
    peak = max((float(r[k + ".position"]) - before for r in rows if int(r["utime"]) >= 1000000), key=lambda v: v / d)
    os_ = (peak - d) / d
    xi = -math.log(os_) / math.sqrt(math.pi ** 2 + math.log(os_) ** 2) if os_ > 0 else float("inf")
    stiff = 1 / abs(d)   # a -1 N step: |dZ_F/dq| = 1 / |dq|
    print(f"# {k}: static deflection {d:+.6f} rad -> {stiff:.1f} N/rad; overshoot {os_ * 100:.2f} % -> xi {xi:.3f}")
    ok &= abs(stiff - 500) <= 25 and abs(xi - 0.7) <= 0.05
sys.exit(not ok)
PY
check "(b) settles at the predicted equilibrium (1e-4 rad), |torque| <= 200 N m" python3 - "$w" <<'PY'
import csv, sys
w = sys.argv[1]
exec(open(f"{w}/seed.py").read())
rows = list(csv.DictReader(open(f"{w}/push.csv")))
status = list(csv.DictReader(open(f"{w}/push-status.csv")))
pred = equilibrium([50.0, -50.0])
final = [float(rows[-1]["gamma.position"]), float(rows[-1]["delta.position"])]
peak = max(max(abs(float(r["gamma.applied"])), abs(float(r["delta.applied"]))) for r in rows)
print(f"# equilibrium predicted {pred}, reached {final}")
print(f"# peak torque {peak:.1f} N m")
print(f"# controller ({status[-1]['law']}): peak torque {float(status[-1]['peak_torque']):.1f} N m, "
      f"{float(status[-1]['time_above_continuous_s']):.3f} s above the continuous 50 N m")
sys.exit(not (all(abs(final[i] - pred[i]) < 1e-4 for i in range(2)) and peak <= 200 + 1e-9))
PY
finish
