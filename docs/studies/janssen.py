#!/usr/bin/env python3
"""Janssen effect: the time-averaged horizontal force of the side walls per 1 d height bin
during discharge, in a silo tall enough to see it (W = 50 d, H = 200 d, N = 10000, D = 10 d,
mu = 0.5), fitted with an exponential saturation and with the hydrostatic line.

    python3 docs/studies/janssen.py [--quick] [--out runs/janssen]

With depth h = z_top - z below the free surface (z_top fitted too):
    saturation:  F(h) = F_inf (1 - exp(-h / lambda))
    hydrostatic: F(h) = a h
over the bins from 10 d above the base (clear of the outlet's flow) to the top. The two are
compared by their residual sums of squares (an F-test for the one extra parameter).
Writes docs/studies/janssen.json. Takes about 10 minutes on one core.
"""
import argparse, json, math, os, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
from fitlib import fit  # noqa: E402

BIN = os.environ.get("SILO_BIN")  # a folder with silo_run (default: this checkout's build)
RUN = os.path.join(BIN, "silo_run") if BIN else os.path.join(ROOT, "build", "engine", "silo_run")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=os.path.join(ROOT, "runs", "janssen"))
    ap.add_argument("--reuse", action="store_true", help="analyse the run already in --out")
    a = ap.parse_args()
    n, h_d, frames = (3000, 80, 2000) if a.quick else (10000, 200, 10000)
    os.makedirs(a.out, exist_ok=True)
    scene = os.path.join(a.out, "scene.toml")
    with open(scene, "w") as f:
        f.write(f"""model = "planar"
[silo]
width_d = 50.0
height_d = {h_d}.0
outlet_d = 10.0
particles = {n}
[protocol]
warmup_steps = 50000
[record]
consecutive_frames = {frames}
stride_steps = 10
average_frames = 0
janssen_every_steps = 100
[output]
dir = "{a.out}"
""")
    if not a.reuse:
        r = subprocess.run([RUN, scene, "--quiet"], capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(r.stderr)
    with open(os.path.join(a.out, "summary.json")) as f:
        s = json.load(f)
    j = s["janssen"]
    z = j["z_d"]
    F = [0.5 * (l + rr) for l, rr in zip(j["left_N"], j["right_N"])]
    # The pile's surface: the highest bin with a wall force at all; fit from 10 d above the
    # base (clear of the outlet's flow) to 5 d below the surface (clear of the raining
    # re-inserted particles' impacts).
    top = max(i for i, v in enumerate(F) if v > 0)
    sel = [i for i in range(len(z)) if z[i] >= 10 and z[i] <= z[top] - 5]
    x = [z[i] for i in sel]
    y = [F[i] for i in sel]
    one = [1.0] * len(x)
    ztop0 = z[top] + 1
    # Start from the saturation seen low in the silo and a length of a silo width.
    sat, sat_err, rss_sat, dof_sat = fit(
        lambda zz, p: p[0] * (1 - math.exp(-max(p[2] - zz, 0) / p[1])), x, y, one,
        [sum(y[:20]) / 20, 50.0, ztop0])
    lin, lin_err, rss_lin, dof_lin = fit(lambda zz, p: p[0] * max(p[1] - zz, 0), x, y, one,
                                         [max(y) / ztop0, ztop0])
    # F-test: the saturation's extra parameter against the residual variance.
    fstat = (rss_lin - rss_sat) / (rss_sat / dof_sat)
    result = dict(command="python3 docs/studies/janssen.py" + (" --quick" if a.quick else ""),
                  scene=f"W = 50 d, H = {h_d} d, N = {n}, D = 10 d, mu = 0.5; samples every 100 "
                        f"steps over {frames * 10} steps of discharge",
                  samples=j["samples"], z_d=z, force_N=F,
                  fit_range_d=[x[0], x[-1]],
                  saturation=dict(F_inf=sat[0], F_inf_err=sat_err[0], lambda_d=sat[1],
                                  lambda_err=sat_err[1], z_top_d=sat[2], z_top_err=sat_err[2],
                                  rss=rss_sat, dof=dof_sat),
                  hydrostatic=dict(slope=lin[0], slope_err=lin_err[0], z_top_d=lin[1],
                                   z_top_err=lin_err[1], rss=rss_lin, dof=dof_lin),
                  f_statistic=fstat)
    path = os.path.join(HERE, "janssen-quick.json" if a.quick else "janssen.json")
    with open(path, "w") as f:
        json.dump(result, f, indent=1)
    print(f"saturation: F_inf = {sat[0]:.4g} +- {sat_err[0]:.2g} N, lambda = {sat[1]:.1f} +- "
          f"{sat_err[1]:.1f} d, RSS {rss_sat:.3g} ({dof_sat} dof)")
    print(f"hydrostatic: slope {lin[0]:.3g} N/d, RSS {rss_lin:.3g} ({dof_lin} dof); F = {fstat:.1f}")
    print("written", path)


if __name__ == "__main__":
    main()
