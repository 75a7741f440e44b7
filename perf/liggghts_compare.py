#!/usr/bin/env python3
"""silo against Debian's LIGGGHTS 3.8 on the same scene, for the same number of steps, in the
same run: particle-steps per second per core (one thread each).

The scenes start from one settled packing of the reference silo (N = 5000, W = 50 d, d = 1 mm,
mu = 0.5, e = 0.3, Y = 5e6 Pa, nu = 0.45, dt = 1e-5 s; planar: every centre at y = 0, no front
or back walls), made once by silo_run. Each engine then runs it as an explicit scene:
  bed        the outlet closed (a settled bed under gravity: every contact persistent)
  discharge  a D = 10 d outlet open in the flat bottom (no re-insertion: over the run about
             2 % of the particles leave)
silo reads a TOML scene with the particles listed; LIGGGHTS reads a data file and a deck
(perf/liggghts/*.in, written here; the bottom with its outlet is two STL strips). Both use the
same skin (0.1 d) and write nothing during the run.

The machines this runs on are shared, and their speed moves by up to a factor of two within
seconds. So each scene runs in rounds (--rounds, default 3): silo k times, LIGGGHTS once, silo
k times again, with k chosen from a first pair of runs (not counted) so that silo's runs in a
round last about as long as LIGGGHTS' one; the round's ratio is silo's particle-steps over its
total time against LIGGGHTS', and the table gives the median of the rounds' ratios with their
range, and each engine's best round (its least disturbed stretch of about the same length: the
machine's slow spells slow the two engines by different factors). silo's time is its
steps' time (from the first step to the end: the last frame and energy check included, the
start-up before the first step, with the first forces and frame, left out), LIGGGHTS' its loop
time; each leaves out its reading of the scene and its set-up. (Until 2026-12-24 silo's was its
whole run, start-up included: 1.5-2 % of these runs.)

    python3 perf/liggghts_compare.py [--build build] [--steps 4000] [--rounds 3] [--out runs/compare]
    python3 perf/liggghts_compare.py --model quasi2d [--packing FILE] --out runs/compare_q2d
    python3 perf/liggghts_compare.py --skin 0.1,0.2,0.3,0.4   (skins in d)

--model quasi2d runs the quasi-2D model (spheres between front and back walls 1.1 d apart,
centres in 3-D; LIGGGHTS: the same deck with two yplane walls). --packing starts from a settled
packing saved by `silo_run --save-packing` (of the model asked for) instead of settling anew.

Prints a Markdown table; docs/speed.md has the committed results.
"""
import argparse, csv, os, re, statistics, subprocess, sys, time

D_M = 1e-3
W_D, H_D, OUTLET_D, N = 50.0, 100.0, 10.0, 5000


def sh(cmd, **kw):
    return subprocess.run(cmd, shell=True, check=True, capture_output=True, text=True, **kw)


DEPTH_D = 1.1


def settled_packing(build, out, model, packing):
    """Positions and radii of a settled reference packing (silo_run, then the first averages
    frame right after opening), cached in out/packing.csv."""
    path = os.path.join(out, "packing.csv")
    if os.path.exists(path):
        return list(csv.DictReader(open(path)))
    os.makedirs(out, exist_ok=True)
    scene = os.path.join(out, "settle.toml")
    with open(scene, "w") as f:
        f.write(f"model = \"{model}\"\n[silo]\nwidth_d = {W_D}\nheight_d = {H_D}\noutlet_d = {OUTLET_D}\n"
                f"particles = {N}\n[protocol]\nwarmup_steps = 0\n[record]\n"
                "consecutive_frames = 0\naverage_frames = 1\n[output]\nprecision = \"lossless\"\n")
    start = f" --from-packing {packing}" if packing else ""
    sh(f"{build}/engine/silo_run {scene} --quiet --out {out}/settle{start}")
    sh(f"{build}/replay/silo_replay {out}/settle/traj.bin --export csv --recording averages "
       f"--out {out}/settle")
    rows = list(csv.DictReader(open(os.path.join(out, "settle", "traj.csv"))))
    # Radii from the trajectory header via the info text is awkward; the scene is monodisperse
    # by default (polydispersity 0): every radius is d/2.
    with open(path, "w") as f:
        f.write("id,x,y,z\n")
        for r in rows:
            f.write(f"{r['id']},{r['x']},{r.get('y', '0')},{r['z']}\n")
    return list(csv.DictReader(open(path)))


def silo_scene(rows, kind, steps, path, model, skin_d=0.1):
    w, a, b = W_D * D_M, 0.5 * (W_D - OUTLET_D) * D_M, 0.5 * (W_D + OUTLET_D) * D_M
    q2d = model == "quasi2d"
    with open(path, "w") as f:
        f.write(f"model = \"{model}\"\n" + (f"depth_d = {DEPTH_D}\n" if q2d else ""))
        f.write("[material]\ndensity = 2500.0\nyoungs_modulus = 5.0e6\npoisson_ratio = 0.45\n"
                "restitution = 0.3\nfriction = 0.5\n[time]\ndt = 1.0e-5\n"
                f"steps = {steps}\n[gravity]\ng = [0.0, -9.81]\n[output]\n"
                f"every_steps = {steps}\n[neighbour]\nskin = {skin_d * D_M}\nsort_every = 1000\n"
                "[checks]\ninitial_overlap_max = 0.05  # the settled bed is compressed by its weight\n")
        for r in rows:
            pos = f"[{r['x']}, {r['y']}, {r['z']}]" if q2d else f"[{r['x']}, {r['z']}]"
            f.write(f"[[particles]]\ndiameter = {D_M}\nposition = {pos}\n")
        f.write("[[walls]]\ntype = \"plane\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n")
        f.write(f"[[walls]]\ntype = \"plane\"\npoint = [{w}, 0.0]\nnormal = [-1.0, 0.0]\n")
        if kind == "bed":
            f.write("[[walls]]\ntype = \"plane\"\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]\n")
        else:
            f.write(f"[[walls]]\ntype = \"segment\"\nfrom = [0.0, 0.0]\nto = [{a}, 0.0]\n")
            f.write(f"[[walls]]\ntype = \"segment\"\nfrom = [{b}, 0.0]\nto = [{w}, 0.0]\n")


def liggghts_case(rows, kind, steps, dir_, model, skin_d=0.1):
    w, a, b = W_D * D_M, 0.5 * (W_D - OUTLET_D) * D_M, 0.5 * (W_D + OUTLET_D) * D_M
    zmax = max(float(r["z"]) for r in rows) + 2 * D_M
    with open(os.path.join(dir_, f"{kind}.data"), "w") as f:
        f.write(f"LIGGGHTS data file: settled reference packing ({kind})\n\n{len(rows)} atoms\n"
                f"1 atom types\n\n{-0.01 * w} {1.01 * w} xlo xhi\n{-D_M} {D_M} ylo yhi\n"
                f"{-30 * D_M} {zmax} zlo zhi\n\nAtoms\n\n")
        for k, r in enumerate(rows):
            f.write(f"{k + 1} 1 {D_M} 2500 {r['x']} {r['y'] if model == 'quasi2d' else 0} {r['z']}\n")
    if kind == "discharge":
        # The bottom: two strips z = 0, x in [0, a] and [b, W], y across the box.
        def strip(x0, x1):
            y0, y1 = -D_M, D_M
            tri = [((x0, y0, 0), (x1, y0, 0), (x1, y1, 0)), ((x0, y0, 0), (x1, y1, 0), (x0, y1, 0))]
            return "".join("facet normal 0 0 1\nouter loop\n" +
                           "".join(f"vertex {p[0]} {p[1]} {p[2]}\n" for p in t) +
                           "endloop\nendfacet\n" for t in tri)
        with open(os.path.join(dir_, "bottom.stl"), "w") as f:
            f.write("solid bottom\n" + strip(0.0, a) + strip(b, w) + "endsolid bottom\n")
    bottom = ("fix w2 all wall/gran model hertz tangential history primitive type 1 zplane 0.0\n"
              if kind == "bed" else
              "fix cad all mesh/surface file bottom.stl type 1\n"
              "fix w2 all wall/gran model hertz tangential history mesh n_meshes 1 meshes cad\n")
    half = 0.5 * DEPTH_D * D_M
    faces = (f"fix w3 all wall/gran model hertz tangential history primitive type 1 yplane {-half}\n"
             f"fix w4 all wall/gran model hertz tangential history primitive type 1 yplane {half}\n"
             if model == "quasi2d" else "")
    with open(os.path.join(dir_, f"{kind}.in"), "w") as f:
        f.write(f"""# written by perf/liggghts_compare.py: the settled reference packing, {kind}
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
read_data {kind}.data
neighbor {skin_d * D_M} bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 5.e6
fix m2 all property/global poissonsRatio peratomtype 0.45
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.3
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-05
fix w0 all wall/gran model hertz tangential history primitive type 1 xplane 0.0
fix w1 all wall/gran model hertz tangential history primitive type 1 xplane {w}
{bottom}{faces}fix grav all gravity 9.81 vector 0 0 -1
fix integr all nve/sphere
thermo {steps}
run {steps}
""")


def run_silo(build, scene, out):
    """One silo run: (particle-steps, the steps' seconds)."""
    r = sh(f"OMP_NUM_THREADS=1 {build}/engine/silo_run {scene} --out {out}")
    m = re.search(r"silo_run: (\d+) steps, \d+ frames -> .* of which the steps ([0-9.e+-]+) s",
                  r.stdout)
    particles = int(re.search(r", (\d+) particles,", r.stdout).group(1))
    return int(m.group(1)) * particles, float(m.group(2))


def run_liggghts(kind, deck_dir):
    """One LIGGGHTS run: (particle-steps, loop seconds)."""
    r = sh(f"liggghts -in {kind}.in -log none -echo none", cwd=deck_dir)
    m = re.search(r"Loop time of ([0-9.e+-]+) on 1 procs for (\d+) steps with (\d+) atoms", r.stdout)
    return int(m.group(2)) * int(m.group(3)), float(m.group(1))


def rounds(build, scene, out, kind, deck_dir, n):
    """n rounds of silo k times, LIGGGHTS once, silo k times: per round (silo rate, LIGGGHTS
    rate), k from a first pair of runs that is not counted."""
    _, ts = run_silo(build, scene, out)
    _, tl = run_liggghts(kind, deck_dir)
    k = max(1, round(tl / (2 * ts)))
    res = []
    for _ in range(n):
        runs = [run_silo(build, scene, out) for _ in range(k)]
        lig = run_liggghts(kind, deck_dir)
        runs += [run_silo(build, scene, out) for _ in range(k)]
        silo_rate = sum(p for p, _ in runs) / sum(t for _, t in runs)
        res.append((silo_rate, lig[0] / lig[1]))
    return res, k


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--steps", type=int, default=4000)
    ap.add_argument("--out", default="runs/compare")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--model", default="planar", choices=["planar", "quasi2d"])
    ap.add_argument("--packing", default="")
    ap.add_argument("--skin", default="0.1",
                    help="neighbour skins in d, comma-separated: each engine runs at each, and "
                         "the table adds each one's fastest (silo's trajectory does not depend "
                         "on the skin)")
    args = ap.parse_args()
    if args.rounds < 1:
        sys.exit(f"liggghts_compare.py: --rounds is {args.rounds}; it must be at least 1")
    skins = [float(v) for v in args.skin.split(",")]
    rows = settled_packing(args.build, args.out, args.model, args.packing)
    deck_dir = os.path.join(os.path.dirname(os.path.abspath(__file__)), "liggghts",
                            "" if args.model == "planar" else "quasi2d")
    os.makedirs(deck_dir, exist_ok=True)
    print(f"{len(rows)} particles, {args.steps} steps, one thread each, model {args.model}\n")
    print(f"{args.rounds} rounds; rates: the median of the rounds (their range)\n")
    print("| scene | skin (d) | silo (particle-steps/s) | LIGGGHTS 3.8 (particle-steps/s) | "
          "ratio, median | ratio per round | silo runs per side |")
    print("|---|---|---|---|---|---|---|")
    for kind in ("bed", "discharge"):
        best = [None, None]  # (rate, skin) of silo and of LIGGGHTS
        for skin in skins:
            scene = os.path.join(args.out, f"{kind}.toml")
            silo_scene(rows, kind, args.steps, scene, args.model, skin)
            liggghts_case(rows, kind, args.steps, deck_dir, args.model, skin)
            res, k = rounds(args.build, scene, f"{args.out}/{kind}.bin", kind, deck_dir, args.rounds)
            silo_rate = statistics.median(r[0] for r in res)
            lig_rate = statistics.median(r[1] for r in res)
            ratios = [s_ / l_ for s_, l_ in res]
            print(f"| {kind} | {skin:g} | {silo_rate:.3g} ({min(r[0] for r in res):.3g}-"
                  f"{max(r[0] for r in res):.3g}) | {lig_rate:.3g} ({min(r[1] for r in res):.3g}-"
                  f"{max(r[1] for r in res):.3g}) | {statistics.median(ratios):.2f} | "
                  f"{', '.join(f'{x:.2f}' for x in ratios)} | {k} |")
            bs, bl = max(r[0] for r in res), max(r[1] for r in res)
            print(f"| {kind}, each at its best round | {skin:g} | {bs:.3g} | {bl:.3g} | "
                  f"{bs / bl:.2f} | | |")
            for j, rate in enumerate((silo_rate, lig_rate)):
                if best[j] is None or rate > best[j][0]:
                    best[j] = (rate, skin)
        if len(skins) > 1:
            (sr, ss), (lr, ls) = best
            print(f"| {kind}, each at its fastest | {ss:g} and {ls:g} | {sr:.3g} | {lr:.3g} | "
                  f"{sr / lr:.2f} | | |")
        if skins[-1] != 0.1:  # the committed scene and deck keep a skin of 0.1 d
            silo_scene(rows, kind, args.steps, os.path.join(args.out, f"{kind}.toml"), args.model)
            liggghts_case(rows, kind, args.steps, deck_dir, args.model)
    for f in ("bed.data", "discharge.data"):
        os.remove(os.path.join(deck_dir, f))  # regenerated from the packing on every run


if __name__ == "__main__":
    main()
