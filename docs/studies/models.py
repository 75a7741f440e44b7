#!/usr/bin/env python3
"""The reference silo in the planar and the quasi-2D model, side by side (issue: the quasi-2D
model). One settled packing per model (the quick reference scene: W = 50 d, H = 100 d,
N = 5000, mu = 0.5, e = 0.3, dt = 1e-5 s, seed 1; quasi-2D depth 1.1 d), then every outlet
from it with the quick protocol (20000 warm-up steps, 2000 consecutive frames, 100 averages
frames every 1000 steps). Reported per model and outlet: the flow rate (summary.json, block
error), the packing fraction phi and the collision frequency Gamma* in the D x D window
(silo_replay, block errors), and the cost: wall seconds per simulated second of discharge
(warm-up + recording phases; threads as given).

    python3 docs/studies/models.py [--outlets 5 6 8 10] [--out runs/models] [--threads 2]
    python3 docs/studies/models.py --replot        # the table again from models.json

Writes docs/studies/models.json and docs/studies/models.md. About 25 minutes on 2 cores.
"""
import argparse, json, os, subprocess, sys, time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
BIN = os.environ.get("SILO_BIN")
RUN = os.path.join(BIN, "silo_run") if BIN else os.path.join(ROOT, "build", "engine", "silo_run")
REPLAY = (os.path.join(BIN, "silo_replay") if BIN
          else os.path.join(ROOT, "build", "replay", "silo_replay"))
MODELS = ["planar", "quasi2d"]


def sh(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr[-2000:]}")
    return r.stdout


def packing(a, model):
    path = os.path.join(a.out, f"packing_{model}.bin")
    out = os.path.join(a.out, f"settle_{model}")
    if os.path.exists(path):
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
        ph = {p["name"]: p for p in s["phases"]}
        return path, {"fill_steps": ph["fill"]["steps"], "settle_steps": ph["settle"]["steps"],
                      "wall_s": s["wall_seconds"]}
    scene = os.path.join(a.out, "settle.toml")
    with open(scene, "w") as f:
        f.write("[silo]\n[protocol]\nwarmup_steps = 0\n[record]\nconsecutive_frames = 0\n"
                "average_frames = 0\n")
    t0 = time.time()
    sh([RUN, scene, "--model", model, "--quiet", "--threads", str(a.threads), "--out", out,
        "--save-packing", path])
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    ph = {p["name"]: p for p in s["phases"]}
    return path, {"fill_steps": ph["fill"]["steps"], "settle_steps": ph["settle"]["steps"],
                  "wall_s": time.time() - t0}


def run(a, model, outlet, pack):
    out = os.path.join(a.out, f"{model}_D{outlet}")
    if not os.path.exists(os.path.join(out, "summary.json")):
        scene = os.path.join(a.out, "run.toml")
        with open(scene, "w") as f:
            f.write("[silo]\n")
        sh([RUN, scene, "--model", model, "--outlet", str(outlet), "--from-packing", pack,
            "--quiet", "--threads", str(a.threads), "--out", out])
    if a.sim_only:
        return None
    if not os.path.exists(os.path.join(out, "replay", "replay.json")):
        sh([REPLAY, os.path.join(out, "traj.bin"), "--no-plots", "--out",
            os.path.join(out, "replay")])
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    with open(os.path.join(out, "replay", "replay.json")) as f:
        r = json.load(f)
    ph = {p["name"]: p for p in s["phases"]}
    flow_phases = [p for n, p in ph.items() if n in ("warmup", "record_consecutive",
                                                     "record_averages")]
    steps = sum(p["steps"] for p in flow_phases)
    wall = sum(p["wall_seconds"] for p in flow_phases)
    return {"model": model, "outlet_d": outlet,
            "flow": s["flow_rate"]["particles_per_second"], "flow_err": s["flow_rate"]["stderr"],
            "clogs": len(s["clogs"]),
            "phi": r["packing_fraction"]["mean"], "phi_err": r["packing_fraction"]["stderr"],
            "gamma_star": r["collisions"]["gamma_star_per_s_d2"],
            "gamma_star_err": r["collisions"]["gamma_star_per_s_d2_stderr"],
            "wall_per_sim_s": wall / (steps * 1e-5), "threads": s["threads"],
            "particle_steps_per_s": steps * 5000 / wall}


def cost(a, packs, rounds=3, outlet=8, steps=30000):
    scene = os.path.join(a.out, "cost.toml")
    with open(scene, "w") as f:
        f.write(f"[silo]\n[protocol]\nwarmup_steps = {steps}\n[record]\nconsecutive_frames = 0\n"
                "average_frames = 0\n")
    times = {m: [] for m in MODELS}
    for _ in range(rounds):
        for m in MODELS:
            out = os.path.join(a.out, f"cost_{m}")
            subprocess.run(["rm", "-rf", out], check=True)
            sh([RUN, scene, "--model", m, "--from-packing", packs[m], "--outlet", str(outlet),
                "--quiet", "--threads", str(a.threads), "--out", out])
            with open(os.path.join(out, "summary.json")) as f:
                ph = {p["name"]: p for p in json.load(f)["phases"]}["warmup"]
            times[m].append(ph["wall_seconds"] / (ph["steps"] * 1e-5))
    res = {"outlet_d": outlet, "steps": steps, "rounds": rounds, "threads": a.threads}
    for m in MODELS:
        t = sorted(times[m])
        res[m] = {"wall_per_sim_s": t[len(t) // 2], "all": times[m],
                  "particle_steps_per_s": 5000 / 1e-5 / t[len(t) // 2]}
    return res


def table(res):
    L = ["| D / d | model | flow rate (1/s) | phi | Gamma* (1/(s d^2)) | clogs |",
         "|---|---|---|---|---|---|"]
    for r in sorted(res["runs"], key=lambda r: (r["outlet_d"], r["model"])):
        L.append(f"| {r['outlet_d']} | {r['model']} | {r['flow']:.0f} ± {r['flow_err']:.0f} | "
                 f"{r['phi']:.4f} ± {r['phi_err']:.4f} | {r['gamma_star']:.1f} ± {r['gamma_star_err']:.1f} | "
                 f"{r['clogs']} |")
    L.append("")
    L.append("| D / d | planar / quasi2d flow rate | difference in units of its error |")
    L.append("|---|---|---|")
    by = {(r["model"], r["outlet_d"]): r for r in res["runs"]}
    for D in sorted({r["outlet_d"] for r in res["runs"]}):
        if ("planar", D) in by and ("quasi2d", D) in by:
            p, q = by[("planar", D)], by[("quasi2d", D)]
            err = (p["flow_err"] ** 2 + q["flow_err"] ** 2) ** 0.5
            L.append(f"| {D} | {p['flow'] / q['flow']:.3f} | {(p['flow'] - q['flow']) / err:.1f} |")
    c = res.get("cost")
    if c:
        L.append("")
        L.append(f"Cost of discharge (D = {c['outlet_d']} d, {c['steps']} steps without recording, "
                 f"{c['threads']} threads, median of {c['rounds']} interleaved rounds):")
        L.append("")
        L.append("| model | wall s per simulated s | particle-steps/s | all rounds (wall s per simulated s) |")
        L.append("|---|---|---|---|")
        for m in MODELS:
            L.append(f"| {m} | {c[m]['wall_per_sim_s']:.1f} | {c[m]['particle_steps_per_s']:.3g} | "
                     + ", ".join(f"{t:.1f}" for t in c[m]["all"]) + " |")
        L.append(f"| quasi2d / planar | {c['quasi2d']['wall_per_sim_s'] / c['planar']['wall_per_sim_s']:.2f} | | |")
    L.append("")
    for m, info in res.get("packings", {}).items():
        if info:
            L.append(f"* {m} packing: fill {info['fill_steps']} steps, settle {info['settle_steps']} "
                     f"steps, {info['wall_s']:.0f} s wall")
    return "\n".join(L) + "\n"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--outlets", type=int, nargs="+", default=[5, 6, 8, 10])
    ap.add_argument("--out", default=os.path.join(ROOT, "runs", "models"))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--replot", action="store_true")
    ap.add_argument("--sim-only", action="store_true", help="run the simulations, no replay")
    ap.add_argument("--cost", action="store_true", help="only the interleaved cost rounds")
    a = ap.parse_args()
    js = os.path.join(HERE, "models.json")
    if a.replot or a.cost:
        with open(js) as f:
            res = json.load(f)
        if a.cost:
            packs = {m: os.path.join(a.out, f"packing_{m}.bin") for m in MODELS}
            res["cost"] = cost(a, packs)
            with open(js, "w") as f:
                json.dump(res, f, indent=1)
    else:
        os.makedirs(a.out, exist_ok=True)
        old = {}
        if os.path.exists(js):
            with open(js) as f:
                old = json.load(f)
        res = {"runs": [], "packings": {}, "cost": old.get("cost")}
        packs = {}
        for m in MODELS:
            packs[m], res["packings"][m] = packing(a, m)
            print(m, "packing", res["packings"][m], flush=True)
        for D in a.outlets:
            for m in MODELS:
                r = run(a, m, D, packs[m])
                if r is None:
                    continue
                res["runs"].append(r)
                print(json.dumps(r), flush=True)
                with open(js, "w") as f:
                    json.dump(res, f, indent=1)
    if a.sim_only:
        return
    with open(os.path.join(HERE, "models.md"), "w") as f:
        f.write(table(res))
    print(table(res))


if __name__ == "__main__":
    main()
