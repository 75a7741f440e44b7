#!/usr/bin/env python3
"""silo against Debian's LIGGGHTS 3.8 on the physics of a discharge, not only its speed: the
same settled packing (perf/liggghts_compare.py's scenes: N = 5000, W = 50 d, D = 10 d, mu = 0.5,
e = 0.3, dt = 1e-5 s, skin 0.1 d; no re-insertion) runs for 0.4 s in both engines, which
report every 100 steps. Compared: the flow rate (particles whose centre has gone below the
bottom, z < 0, against time, over 0.05-0.4 s after the opening, with an error from 10 blocks)
and the exit velocity V_c (the mean -v_z of the centres with |x - W/2| < d/2 and |z| < d/2,
over the same frames, with the error of its blocks), and the packing fraction phi in the D x D
window above the outlet ([W/2 - D/2, W/2 + D/2] x [0, D], as silo_replay's): the area of the
union of the (projected) discs in the window over D^2, integrated on 2000 horizontal lines,
each line's covered length exact (the union of the discs' chords), the same code for both
engines' frames. One engine's trajectory is not the
other's (the flow is chaotic and summation orders differ in the last bit), so the comparison
is statistical: the difference in units of its combined error.

    python3 perf/liggghts_flow.py [--model planar|quasi2d] [--packing FILE] [--out DIR]
                                  [--steps 40000] [--every 100] [--outlet 10]

Prints a Markdown table; docs/models.md has the committed results.
"""
import argparse, math, os, re, subprocess, sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import liggghts_compare as lc  # noqa: E402

T0 = 0.05  # s: the start-up after the opening, left out


def sh(cmd, **kw):
    return subprocess.run(cmd, shell=True, check=True, capture_output=True, text=True, **kw)


def silo_frames(build, traj):
    """(time, [(x, z, vz)]) per frame, from the CSV export."""
    text = sh(f"{build}/replay/silo_replay {traj} --export csv").stdout.splitlines()
    head = text[0].split(",")
    it, ix, iz, ivz = (head.index(k) for k in ("time", "x", "z", "vz"))
    frames = {}
    for line in text[1:]:
        f = line.split(",")
        frames.setdefault(float(f[it]), []).append((float(f[ix]), float(f[iz]), float(f[ivz])))
    return sorted(frames.items())


def liggghts_frames(dump, dt):
    frames, lines, i = [], open(dump).read().splitlines(), 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            step = int(lines[i + 1])
            n = int(lines[i + 3])
            cols = lines[i + 8].split()[2:]
            ix, iz, ivz = cols.index("x"), cols.index("z"), cols.index("vz")
            rows = [lines[i + 9 + k].split() for k in range(n)]
            frames.append((step * dt, [(float(r[ix]), float(r[iz]), float(r[ivz])) for r in rows]))
            i += 9 + n
        else:
            i += 1
    return frames


def blocks(values, nb=10):
    n = len(values)
    means = [sum(values[k * n // nb:(k + 1) * n // nb]) / max(1, (k + 1) * n // nb - k * n // nb)
             for k in range(nb)]
    m = sum(means) / nb
    return m, math.sqrt(sum((b - m) ** 2 for b in means) / (nb - 1) / nb)


LINES = 2000  # horizontal lines for phi: the midpoint rule's error is far below phi's own


def window_phi(rows, outlet_d):
    """Area fraction of the window covered by the union of the discs of radius d/2 centred at
    the rows' (x, z) (the planar discs, or the quasi-2-D spheres' projected cross-sections)."""
    d, w, side = lc.D_M, lc.W_D * lc.D_M, outlet_d * lc.D_M
    r, x0, x1 = 0.5 * d, 0.5 * (w - side), 0.5 * (w + side)
    near = [(x, z) for (x, z, _) in rows if x0 - r < x < x1 + r and -r < z < side + r]
    h, covered = side / LINES, 0.0
    for k in range(LINES):
        zl = (k + 0.5) * h
        chords = []
        for x, z in near:
            dz = zl - z
            if abs(dz) < r:
                c = math.sqrt(r * r - dz * dz)
                a, b = max(x - c, x0), min(x + c, x1)
                if a < b:
                    chords.append((a, b))
        chords.sort()
        end = x0
        for a, b in chords:  # the union's length along the line
            if b > end:
                covered += b - max(a, end)
                end = b
    return covered * h / (side * side)


def observables(frames, n_total, outlet_d):
    d, w = lc.D_M, lc.W_D * lc.D_M
    t = [f[0] for f in frames if f[0] >= T0]
    exited = [n_total - sum(1 for (x, z, vz) in f[1] if z >= 0.0) for f in frames if f[0] >= T0]
    rates = [(exited[k + 1] - exited[k]) / (t[k + 1] - t[k]) for k in range(len(t) - 1)]
    vc = []
    for time, rows in frames:
        if time < T0:
            continue
        sel = [-vz for (x, z, vz) in rows if abs(x - 0.5 * w) < 0.5 * d and abs(z) < 0.5 * d]
        if sel:
            vc.append(sum(sel) / len(sel))
    phi = [window_phi(rows, outlet_d) for time, rows in frames if time >= T0]
    return blocks(rates), blocks(vc), exited[-1] - exited[0], blocks(phi)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--steps", type=int, default=40000)
    ap.add_argument("--every", type=int, default=100, help="steps between frames")
    ap.add_argument("--out", default="runs/compare_flow")
    ap.add_argument("--model", default="planar", choices=["planar", "quasi2d"])
    ap.add_argument("--packing", default="")
    ap.add_argument("--outlet", type=float, default=lc.OUTLET_D, help="D / d")
    a = ap.parse_args()
    lc.OUTLET_D = a.outlet  # the scenes' outlet (the packing does not depend on it)
    rows = lc.settled_packing(a.build, a.out, a.model, a.packing)
    n = len(rows)
    deck_dir = os.path.join(a.out, "liggghts")
    os.makedirs(deck_dir, exist_ok=True)
    scene = os.path.join(a.out, "discharge.toml")
    lc.silo_scene(rows, "discharge", a.steps, scene, a.model)
    text = open(scene).read().replace(f"every_steps = {a.steps}", f"every_steps = {a.every}")
    open(scene, "w").write(text)
    sh(f"{a.build}/engine/silo_run {scene} --quiet --out {a.out}/discharge.bin")
    silo = observables(silo_frames(a.build, f"{a.out}/discharge.bin"), n, a.outlet)
    lc.liggghts_case(rows, "discharge", a.steps, deck_dir, a.model)
    deck = os.path.join(deck_dir, "discharge.in")
    text = open(deck).read()
    # Particles that fall out of the box are deleted (and counted as exited), not an error.
    text = text.replace(f"thermo {a.steps}\n", f"thermo {a.steps}\nthermo_modify lost ignore\n"
                        f"dump d all custom {a.every} flow.dump id x z vz\n")
    open(deck, "w").write(text)
    sh("liggghts -in discharge.in -log none -echo none", cwd=deck_dir)
    lig = observables(liggghts_frames(os.path.join(deck_dir, "flow.dump"), 1e-5), n, a.outlet)
    print(f"model {a.model}, {n} particles, D = {lc.OUTLET_D:g} d, {a.steps} steps, "
          f"observed {T0}-{a.steps * 1e-5:g} s\n")
    print("| quantity | silo | LIGGGHTS 3.8 | difference / error |")
    print("|---|---|---|---|")
    for name, k in (("flow rate (1/s)", 0), ("V_c (m/s)", 1), ("phi in the D x D window", 3)):
        (ms, es), (ml, el) = silo[k], lig[k]
        print(f"| {name} | {ms:.4g} ± {es:.2g} | {ml:.4g} ± {el:.2g} | "
              f"{(ms - ml) / math.hypot(es, el):+.1f} |")
    print(f"| exits counted | {silo[2]} | {lig[2]} | |")


if __name__ == "__main__":
    main()
