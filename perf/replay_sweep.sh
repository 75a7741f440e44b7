#!/usr/bin/env bash
# silo_replay over the Beverloo study's 18 runs (docs/studies/beverloo.py makes them in
# runs/beverloo: D = 5 ... 15 d, three seeds) into runs/sweep, and the Markdown tables of
# docs/replay.md ("A sweep"): per outlet, the fits, and the seed scatter against block errors.
#   perf/replay_sweep.sh [BUILD_DIR]
set -euo pipefail
build=${1:-build}
ls runs/beverloo/D*/traj.bin > /dev/null || { echo "run docs/studies/beverloo.py first" >&2; exit 2; }
start=$(date +%s.%N)
"$build/replay/silo_replay" runs/beverloo/D*/traj.bin --out runs/sweep > /dev/null 2>&1
echo "($(python3 -c "print(round($(date +%s.%N) - $start, 1))") s for the sweep, plots included)"
python3 - <<'PY'
import csv, json, math, statistics as st
rows = list(csv.DictReader(open("runs/sweep/sweep_by_outlet.csv")))
print("| D (d) | runs | flow rate (1/s) | φ | Γ* (1/(s d²)) | V_c (m/s) | T_L* (s d²) |")
print("|---|---|---|---|---|---|---|")
for r in sorted(rows, key=lambda r: float(r["outlet_d"])):
    f = lambda k, p: f"{float(r[k]):.{p}f} ± {float(r[k + '_seed_stderr']):.{p}f}"
    print(f"| {float(r['outlet_d']):.0f} | {r['runs']} | {f('flow_rate', 0)} | {f('phi', 4)} | "
          f"{f('gamma_star', 1)} | {f('vc_m_s', 4)} | {f('tl_star', 4)} |")
print()
j = json.load(open("runs/sweep/sweep.json"))["friction_0.5"]
pe = lambda d, k, p=3: f"{d[k]:.{p}g} ± {d[k + '_stderr']:.2g}"
chi = lambda d: f"{d['chi2']:.1f}/{d['dof']:.0f}"
print("| fit | parameters | χ²/dof |\n|---|---|---|")
f = j["phi_of_D"]
print(f"| φ(D) = a (1 + b e^(−D/c)) | a = {pe(f, 'a')}, b = {pe(f, 'b')}, c = {pe(f, 'c')} d | {chi(f)} |")
f = j["gamma_star_of_D"]
print(f"| Γ*(D), same form | a = {pe(f, 'a', 4)}, b = {pe(f, 'b')}, c = {pe(f, 'c')} d | {chi(f)} |")
f = j["gamma_star_of_vc"]
print(f"| Γ*(V_c), same form | a = {pe(f, 'a', 4)}, b = {pe(f, 'b')}, c = {pe(f, 'c')} m/s | {chi(f)} |")
f = j["vc_of_D"]
print(f"| V_c = √(γ g D) | γ = {pe(f, 'gamma')} | {chi(f)} |")
f = j["beverloo_n_3_2"]
print(f"| Q = C (D − k)^(3/2) | C = {pe(f, 'C', 4)} s⁻¹, k = {pe(f, 'k')} | {chi(f)} |")
f = j["beverloo_free_n"]
print(f"| Q = C (D − k)^n | C = {pe(f, 'C', 4)}, k = {pe(f, 'k')}, n = {pe(f, 'n')} | {chi(f)} |")
print()
runs = list(csv.DictReader(open("runs/sweep/sweep.csv")))
by = {}
for r in runs:
    by.setdefault(float(r["outlet_d"]), []).append(r)
parts = []
for q, qe, name in [("flow_rate", "flow_rate_stderr", "flow rate"), ("phi", "phi_stderr", "φ"),
                    ("gamma_star", "gamma_star_stderr", "Γ*"), ("vc_m_s", "vc_stderr", "V_c"),
                    ("tl", "tl_stderr", "T_L"), ("tl_star", "tl_star_stderr", "T_L*")]:
    rat = [st.stdev([float(r[q]) for r in by[D]]) / st.mean([float(r[qe]) for r in by[D]])
           for D in by]
    parts.append(f"{name} {math.sqrt(sum(x * x for x in rat) / len(rat)):.2f}")
print("Seed scatter / block error (rms over outlets): " + ", ".join(parts))
PY
