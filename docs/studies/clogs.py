#!/usr/bin/env python3
"""Clogging at a small outlet on the reference silo: D = 3 d, N = 5000, W = 50 d, H = 100 d.

One run per model from a settled packing (made once per model with --save-packing), the outlet
opened and the discharge run for a fixed simulated time without a recording; every clog the
protocol detects is taken from summary.json: its onset (the last exit), its detection (the
kinetic energy below protocol.clog_energy), the avalanche before it (the exits since the
opening or the previous arch removal) and the layers removed before the flow resumed.

    python3 docs/studies/clogs.py [--build build] [--outlet 3] [--seconds 5]
        [--models planar,quasi2d] [--out runs/clogs] [--json docs/studies/clogs.json]

A run whose summary.json exists is reused (--rerun runs it again); the JSON keeps the models
not run this time. Prints the results per model; docs/studies/README.md has the committed ones.
"""
import argparse, json, math, os, statistics, subprocess


def scene(model, outlet, steps):
    return (f'model = "{model}"\n[silo]\noutlet_d = {outlet}\n[protocol]\n'
            f'warmup_steps = {steps}\n[record]\nconsecutive_frames = 0\naverage_frames = 0\n')


def mean_err(xs):
    if len(xs) < 2:
        return (xs[0] if xs else math.nan), math.nan
    return statistics.mean(xs), statistics.stdev(xs) / math.sqrt(len(xs))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--outlet", type=float, default=3.0)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--models", default="planar,quasi2d")
    ap.add_argument("--out", default="runs/clogs")
    ap.add_argument("--json", default="docs/studies/clogs.json")
    ap.add_argument("--rerun", action="store_true", help="run again where a run's summary exists")
    a = ap.parse_args()
    silo = os.path.join(a.build, "engine", "silo_run")
    os.makedirs(a.out, exist_ok=True)
    steps = int(round(a.seconds / 1e-5))
    # The models not run now keep their earlier results.
    results = json.load(open(a.json)) if os.path.exists(a.json) else {}
    for model in a.models.split(","):
        toml = os.path.join(a.out, f"{model}.toml")
        with open(toml, "w") as f:
            f.write(scene(model, a.outlet, steps))
        packing = os.path.join(a.out, f"packing_{model}.bin")
        if not os.path.exists(packing):
            subprocess.run([silo, toml, "--quiet", "--save-packing", packing, "--out",
                            os.path.join(a.out, f"settle_{model}")], check=True, capture_output=True)
        run = os.path.join(a.out, f"{model}_D{a.outlet:g}_{a.seconds:g}s")
        if a.rerun or not os.path.exists(os.path.join(run, "summary.json")):
            subprocess.run([silo, toml, "--quiet", "--from-packing", packing, "--out", run],
                           check=True, capture_output=True)
        s = json.load(open(os.path.join(run, "summary.json")))
        clogs = s["clogs"]
        sizes = [c["avalanche_size"] for c in clogs]
        delays = [c["detection_time"] - c["time"] for c in clogs]
        m_size, e_size = mean_err(sizes)
        m_delay, e_delay = mean_err(delays)
        results[model] = dict(
            outlet_d=a.outlet, simulated_seconds=a.seconds, exits=s["exits"],
            clogs=len(clogs), unresolved=s["clog_unresolved"],
            avalanche_mean=m_size, avalanche_stderr=e_size,
            avalanche_median=statistics.median(sizes) if sizes else math.nan,
            detection_delay_mean_s=m_delay, detection_delay_stderr_s=e_delay,
            layers=[c["layers_removed"] for c in clogs], sizes=sizes,
            onsets=[c["time"] for c in clogs], detection_delays_s=delays,
            wall_seconds=s["wall_seconds"])
        r = results[model]
        print(f"{model}: D = {a.outlet:g} d, {a.seconds:g} s simulated, {r['exits']} exits, "
              f"{r['clogs']} clogs, unresolved: {r['unresolved']}")
        print(f"  avalanche size {m_size:.1f} +- {e_size:.1f} (median {r['avalanche_median']}), "
              f"onset to detection {m_delay:.3f} +- {e_delay:.3f} s, "
              f"layers removed per clog {sorted(set(r['layers']))}")
        print(f"  sizes: {sizes}")
    with open(a.json, "w") as f:
        json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
