#!/usr/bin/env python3
"""Beverloo and exit-velocity study on the reference silo (W = 50 d, H = 100 d, N = 5000,
mu = 0.5): six outlets from 5 d to 15 d, three independent seeds (each with its own fill and
settling), flow rate from summary.json and the exit velocity V_c (mean v_z of the particles
whose centres lie within |x - W/2| < d/2, |z| < d/2, over the consecutive recording).

    python3 docs/studies/beverloo.py [--model quasi2d|planar] [--quick] [--jobs 2] [--out DIR]

--model (default quasi2d, the silo scenes' default: spheres between front and back walls 1.1 d
apart) picks the model; the results go to beverloo-quasi2d.json or beverloo.json (planar).

Fits (weighted by the seed-to-seed standard error of each outlet):
    Q = C (D - k d)^n    (free n, and n = 3/2)           [particles/s, D in d]
    V_c = sqrt(gamma g D)                                 [D in m]
    V_c = sqrt(gamma g (D - k d))                         (the same with an edge correction)
Writes docs/studies/beverloo.json and prints a table. Takes about 30 minutes on 2 cores.
"""
import argparse, concurrent.futures as cf, csv, io, json, math, os, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
from fitlib import fit  # noqa: E402

# SILO_BIN names a folder holding silo_run and silo_replay (default: this checkout's build).
BIN = os.environ.get("SILO_BIN")
RUN = os.path.join(BIN, "silo_run") if BIN else os.path.join(ROOT, "build", "engine", "silo_run")
REPLAY = (os.path.join(BIN, "silo_replay") if BIN
          else os.path.join(ROOT, "build", "replay", "silo_replay"))
OUTLETS = [5, 7, 9, 11, 13, 15]
SEEDS = [1, 2, 3]
D = 1e-3
W = 50


def scene(out, warmup, frames, stride, model):
    return f"""model = "{model}"
[silo]
width_d = 50.0
height_d = 100.0
particles = 5000
[protocol]
warmup_steps = {warmup}
[record]
consecutive_frames = {frames}
stride_steps = {stride}
window_d = 15.0
average_frames = 0
[output]
dir = "{out}"
"""


def sh(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr[-2000:]}")
    return r.stdout


def exit_velocity(traj):
    """Mean v_z in the exit box over the consecutive frames, and its error from 20 blocks."""
    text = sh([REPLAY, traj, "--export", "csv", "--recording", "consecutive"])
    per_frame = {}
    for row in csv.DictReader(io.StringIO(text)):
        x, z = float(row["x"]), float(row["z"])
        if abs(x - 0.5 * W * D) < 0.5 * D and abs(z) < 0.5 * D:
            per_frame.setdefault(int(row["step"]), []).append(-float(row["vz"]))
    steps = sorted(per_frame)
    vals = [sum(per_frame[s]) / len(per_frame[s]) for s in steps]
    if len(vals) < 40:
        return float("nan"), float("nan")
    nb = 20
    blocks = [vals[i * len(vals) // nb:(i + 1) * len(vals) // nb] for i in range(nb)]
    means = [sum(b) / len(b) for b in blocks]
    m = sum(vals) / len(vals)
    var = sum((b - m) ** 2 for b in means) / (nb - 1)
    return m, math.sqrt(var / nb)


def one(args, seed, outlet, packing):
    out = os.path.join(args.out, f"D{outlet}_s{seed}")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "scene.toml"), "w") as f:
        f.write(scene(out, args.warmup, args.frames, args.stride, args.model))
    sh([RUN, os.path.join(out, "scene.toml"), "--quiet", "--from-packing", packing,
        "--outlet", str(outlet), "--seed", str(seed)])
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    vc, vc_err = exit_velocity(os.path.join(out, "traj.bin"))
    return dict(outlet_d=outlet, seed=seed, flow=s["flow_rate"]["particles_per_second"],
                flow_err=s["flow_rate"]["stderr"], clogs=len(s["clogs"]), vc=vc, vc_err=vc_err,
                flowing_seconds=s["flow_rate"]["flowing_seconds"])


def packing(args, seed):
    out = os.path.join(args.out, f"pack_s{seed}")
    os.makedirs(out, exist_ok=True)
    pack = os.path.join(out, "packing.bin")
    if not os.path.exists(pack):
        with open(os.path.join(out, "scene.toml"), "w") as f:
            f.write(scene(out, 0, 0, 1, args.model))
        sh([RUN, os.path.join(out, "scene.toml"), "--quiet", "--seed", str(seed),
            "--save-packing", pack])
    return pack


def mean_err(vals):
    m = sum(vals) / len(vals)
    if len(vals) < 2:
        return m, float("nan")
    s = math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1))
    return m, s / math.sqrt(len(vals))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="shorter runs, for a smoke test")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="")
    ap.add_argument("--model", default="quasi2d", choices=["planar", "quasi2d"])
    args = ap.parse_args()
    if not args.out:
        args.out = os.path.join(ROOT, "runs", "beverloo" if args.model == "planar"
                                else "beverloo_quasi2d")
    args.warmup, args.frames, args.stride = (10000, 2000, 10) if args.quick else (30000, 8000, 10)
    with cf.ThreadPoolExecutor(args.jobs) as ex:
        packs = dict(zip(SEEDS, ex.map(lambda s: packing(args, s), SEEDS)))
        jobs = [ex.submit(one, args, s, o, packs[s]) for o in OUTLETS for s in SEEDS]
        runs = [j.result() for j in jobs]
    table = []
    for o in OUTLETS:
        rs = [r for r in runs if r["outlet_d"] == o]
        q, qe = mean_err([r["flow"] for r in rs])
        v, ve = mean_err([r["vc"] for r in rs])
        table.append(dict(outlet_d=o, flow=q, flow_err=qe, vc=v, vc_err=ve,
                          clogs=sum(r["clogs"] for r in rs)))
    x = [t["outlet_d"] for t in table]
    q = [t["flow"] for t in table]
    qe = [t["flow_err"] for t in table]
    free, free_err, chi2f, doff = fit(lambda d, p: p[0] * max(d - p[1], 1e-9) ** p[2], x, q, qe,
                                      [30.0, 1.5, 1.5])
    fixed, fixed_err, chi2x, dofx = fit(lambda d, p: p[0] * max(d - p[1], 1e-9) ** 1.5, x, q, qe,
                                        [30.0, 1.5])
    g = 9.81
    vx = [t["outlet_d"] * D for t in table]
    vc, vce = [t["vc"] for t in table], [t["vc_err"] for t in table]
    gam, gam_err, chi2g, dofg = fit(lambda dm, p: math.sqrt(p[0] * g * dm), vx, vc, vce, [1.0])
    # The same with the Beverloo-like correction for the outlet's edges: V_c^2 = gamma g (D - k d).
    gk, gk_err, chi2k, dofk = fit(lambda dm, p: math.sqrt(p[0] * g * max(dm - p[1] * D, 1e-9)),
                                  vx, vc, vce, [1.0, 1.0])
    result = dict(
        command=f"python3 docs/studies/beverloo.py --model {args.model}" +
                (" --quick" if args.quick else ""),
        model=args.model,
        scene="W = 50 d, H = 100 d, N = 5000, d = 1 mm, mu = 0.5, e = 0.3, dt = 1e-5 s; warm-up "
              f"{args.warmup} steps, {args.frames} consecutive frames at stride {args.stride}",
        seeds=SEEDS, runs=runs, table=table,
        beverloo_free=dict(C=free[0], C_err=free_err[0], k=free[1], k_err=free_err[1],
                           n=free[2], n_err=free_err[2], chi2=chi2f, dof=doff),
        beverloo_three_halves=dict(C=fixed[0], C_err=fixed_err[0], k=fixed[1], k_err=fixed_err[1],
                                   chi2=chi2x, dof=dofx),
        exit_velocity=dict(gamma=gam[0], gamma_err=gam_err[0], chi2=chi2g, dof=dofg),
        exit_velocity_corrected=dict(gamma=gk[0], gamma_err=gk_err[0], k=gk[1], k_err=gk_err[1],
                                     chi2=chi2k, dof=dofk))
    name = "beverloo" + ("-quasi2d" if args.model == "quasi2d" else "")
    path = os.path.join(HERE, name + ("-quick.json" if args.quick else ".json"))
    with open(path, "w") as f:
        json.dump(result, f, indent=1)
    print(f"{'D/d':>4} {'Q [1/s]':>10} {'+-':>7} {'V_c [m/s]':>10} {'+-':>7} {'clogs':>5}")
    for t in table:
        print(f"{t['outlet_d']:>4} {t['flow']:>10.1f} {t['flow_err']:>7.1f} {t['vc']:>10.4f} "
              f"{t['vc_err']:>7.4f} {t['clogs']:>5}")
    print(f"free fit: C = {free[0]:.2f} +- {free_err[0]:.2f}, k = {free[1]:.2f} +- {free_err[1]:.2f},"
          f" n = {free[2]:.3f} +- {free_err[2]:.3f} (chi2/dof {chi2f:.2f}/{doff})")
    print(f"n = 3/2: C = {fixed[0]:.2f} +- {fixed_err[0]:.2f}, k = {fixed[1]:.2f} +- {fixed_err[1]:.2f}"
          f" (chi2/dof {chi2x:.2f}/{dofx})")
    print(f"V_c = sqrt(gamma g D): gamma = {gam[0]:.3f} +- {gam_err[0]:.3f} (chi2/dof {chi2g:.2f}/{dofg})")
    print(f"V_c = sqrt(gamma g (D - k d)): gamma = {gk[0]:.3f} +- {gk_err[0]:.3f}, k = {gk[1]:.2f} +- "
          f"{gk_err[1]:.2f} (chi2/dof {chi2k:.2f}/{dofk})")
    print("written", path)


if __name__ == "__main__":
    main()
