#!/usr/bin/env bash
# rig-modal on the shipped rigs, against independent references: the DC axis' poles against the
# roots of L J s^2 + R J s + k_e k_c (closed form); exo2's A~ and H~ at the seed's operating
# point against the seed's printed magnitudes (exo2.md: the first row's signs differ, computation
# wins); the penducobot's open-loop modes at -45 deg against the digest's derived values; --set
# changes the model it analyses.
source "$(dirname "$0")/common.bash"
w=$(workdir modal)
for rig in probe-r1 exo2 penducobot twolink; do
  "$bin/rig-modal" --config "$here/config/$rig.yaml" > "$w/$rig.json" || notok "rig-modal $rig runs"
done
"$bin/rig-modal" --config "$here/config/probe-r1.yaml" --set model.motor.inertia=7.2e-6 > "$w/light.json"
check "dcaxis poles = roots of L J s^2 + R J s + k^2 (1e-6), also with --set inertia" python3 - "$w" <<'PY'
import json, math, sys
w = sys.argv[1]
def roots(R, L, k, J):
    a, b, c = L * J, R * J, k * k
    d = math.sqrt(b * b - 4 * a * c)
    return sorted([(-b - d) / (2 * a), (-b + d) / (2 * a)])
ok = True
for f, J in (("probe-r1", 8.6e-6), ("light", 7.2e-6)):
    got = sorted(json.load(open(f"{w}/{f}.json"))["real_eigenvalues"])
    ref = roots(4.1, 0.18e-3, 1.6e-2, J)
    print(f"# {f}: poles {got} vs {ref}")
    ok &= len(got) == 2 and all(abs(g - r) <= 1e-6 * abs(r) for g, r in zip(got, ref))
sys.exit(not ok)
PY
check "exo2: |A~| and |H~(z_F)| at q0 = (0.6, 0.7), F0 = (0, -5) round to the seed's print" python3 - "$w/exo2.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
at, ht = d["A_tilde"], [row[1] for row in d["H_tilde"]]
seed_at, seed_ht = [[-18.4, -33], [4, -56.5]], [-3.9, -45.4]
digits = [[1, 0], [0, 1]]   # decimals the seed prints
ok = all(round(abs(at[i][j]), digits[i][j]) == abs(seed_at[i][j]) for i in range(2) for j in range(2))
ok &= round(abs(ht[0]), 1) == 3.9 and round(abs(ht[1]), 1) == 45.4
# departure from the document, said here: the model gives the first row positive
ok &= at[0][0] > 0 and at[0][1] > 0 and ht[0] > 0
print(f"# A~ = {at}, H~(z_F) = {ht}")
sys.exit(not ok)
PY
check "penducobot at -45 deg: 1.3982 rad/s (zeta 0.00273) and 4.8091 rad/s (zeta 0.2035)" python3 - "$w/penducobot.json" <<'PY'
import json, math, sys
d = json.load(open(sys.argv[1]))
w = [2 * math.pi * f for f in d["frequencies_hz"]]
z = d["damping_ratios"]
print(f"# rad/s {w}, zeta {z}")
sys.exit(not (len(w) == 2 and abs(w[0] - 1.3982) < 1e-3 and abs(w[1] - 4.8091) < 1e-3
              and abs(z[0] - 0.00273) < 2e-5 and abs(z[1] - 0.2035) < 2e-4))
PY
"$bin/rig-modal" --config "$here/config/exo2.yaml" --set model.nothing=1 > /dev/null 2> "$w/err.txt"; rc=$?
check "rig-modal: a bad --set exits 2 naming the key" bash -c "test $rc = 2 && grep -q 'model.nothing = 1: unknown key' '$w/err.txt'"
finish
