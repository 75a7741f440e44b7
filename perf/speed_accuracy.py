#!/usr/bin/env python3
"""Speed against accuracy: the study behind docs/speed-vs-accuracy.md.

For each method choice of the quick reference silo (D = 6 d, N = 5000, mu = 0.5) it measures
the cost and the error against the finest setting, with errors from independent seeds:

  * time step: head-on collisions against the contact ODE (restitution over 16 contact
    phases, perf/stability_scan), and the silo's flow rate, packing fraction and Gamma* in
    the D x D window, against the finest dt, at a fixed simulated time (the step counts of
    the protocol are scaled with dt, the consecutive frames stay 1e-5 s apart);
  * recording stride for collisions: Gamma* of every k-th frame of the same stride-1
    trajectories (paired differences, so the seed noise cancels), and the bytes per
    simulated second of a recording made at that stride;
  * neighbour skin and sort interval: cost only; the state they produce is compared
    bitwise with the default's (they do not change a bit, and the study checks it).

Precision has one path (double) and the quasi-2D model does not exist yet: nothing to chart.

  perf/speed_accuracy.py --quick   (about 16 minutes on 2 cores: 965 s measured)
  perf/speed_accuracy.py --full    (about 2 hours on 2 cores, estimated from the quick
                                    study's costs: longer recordings, 6 seeds,
                                    dt down to 1e-6 s)
Options: --build DIR (default build), --out DIR (default runs/speed_accuracy[_quick]),
--docs DIR (where the table, the JSON and the chart go; default docs/speed-vs-accuracy).
The runs are sequential: the cost columns are wall-clock times on an otherwise idle machine.
"""
import argparse
import filecmp
import json
import math
import os
import shutil
import subprocess
import sys
import time

DEFAULT = {"dt": 1e-5, "stride": 1, "skin_d": 0.4, "sort_every": 1000}  # silo scenes


def sh(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr}")
    return r.stdout


def mean_err(values, errors=None):
    """Mean over seeds and its error: the seed scatter, or the runs' own errors if larger."""
    n = len(values)
    m = sum(values) / n
    scatter = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1) / n) if n > 1 else 0.0
    own = math.sqrt(sum(e * e for e in errors)) / n if errors else 0.0
    return m, max(scatter, own)


class Study:
    def __init__(self, a):
        self.a = a
        self.run_exe = os.path.join(a.build, "engine", "silo_run")
        self.replay_exe = os.path.join(a.build, "replay", "silo_replay")
        os.makedirs(a.out, exist_ok=True)
        q = a.quick
        self.seeds = [1, 2, 3] if q else [1, 2, 3, 4, 5, 6]
        self.dts = [2e-5, 1.5e-5, 1e-5, 5e-6, 2e-6] if q else [2e-5, 1.5e-5, 1e-5, 5e-6, 2e-6, 1e-6]
        self.warmup_s = 0.1
        self.consecutive = 2000 if q else 10000  # frames 1e-5 s apart
        self.averages = 100 if q else 300  # frames 0.01 s apart
        self.strides = [1, 2, 5, 10, 20, 50]
        self.skins = [0.02, 0.05, 0.1, 0.2, 0.4, 0.6, 0.8]
        self.sorts = [0, 100, 1000, 10000]
        self.rounds = 3 if q else 5
        if a.smoke:  # the pipeline itself, in a minute (not a result)
            self.seeds, self.dts, self.consecutive, self.averages = [1, 2], [2e-5, 1e-5], 200, 5
            self.strides, self.skins, self.sorts = [1, 2], [0.1, 0.2], [1000]
            self.rounds = 2
            self.warmup_s = 0.01
        self.results = {"mode": "smoke" if a.smoke else "quick" if q else "full", "default": DEFAULT}

    def scene(self, name, dt=1e-5, warmup_s=None, consecutive=None, averages=None, stride=None,
              neighbour=""):
        """A quick-reference silo scene at this dt, the simulated durations fixed: the warm-up,
        the consecutive frames 1e-5 s apart (stride 1 at 1e-5 s), the average frames 0.01 s
        apart."""
        warmup_s = self.warmup_s if warmup_s is None else warmup_s
        consecutive = self.consecutive if consecutive is None else consecutive
        averages = self.averages if averages is None else averages
        stride = stride or max(1, round(1e-5 / dt))
        text = f"""model = "planar"
[silo]
outlet_d = 6.0
[time]
dt = {dt!r}
[protocol]
warmup_steps = {round(warmup_s / dt)}
log_every_steps = {round(5e-3 / dt)}
[record]
consecutive_frames = {consecutive}
stride_steps = {stride}
average_frames = {averages}
average_every_steps = {round(0.01 / dt)}
janssen_every_steps = {round(1e-3 / dt)}
{neighbour}
"""
        path = os.path.join(self.a.out, name + ".toml")
        with open(path, "w") as f:
            f.write(text)
        return path

    def silo(self, scene, out, *args, may_fail=False):
        """Runs silo_run; returns (summary, wall seconds), or (None, the failure's message)
        when a run that may fail stops on a numerical failure (exit 3)."""
        shutil.rmtree(out, ignore_errors=True)
        t0 = time.time()
        cmd = [self.run_exe, scene, "--quiet", "--out", out, *args]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode == 3 and may_fail:
            return None, r.stderr.strip().splitlines()[-1]
        if r.returncode != 0:
            sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr}")
        wall = time.time() - t0
        with open(os.path.join(out, "summary.json")) as f:
            return json.load(f), wall

    def packing(self):
        pack = os.path.join(self.a.out, "packing.bin")
        if not os.path.exists(pack):
            s = self.scene("packing", warmup_s=0, consecutive=0, averages=0)
            self.silo(s, os.path.join(self.a.out, "packing"), "--save-packing", pack)
        return pack

    # -- time step ---------------------------------------------------------------------------
    def collisions(self):
        out = sh([os.path.join(self.a.build, "perf", "stability_scan"), "16"])
        path = os.path.join(self.a.docs, "collisions.csv")
        with open(path, "w") as f:
            f.write(out)
        rows = [dict(zip(out.splitlines()[0].split(","), l.split(","))) for l in out.splitlines()[1:]]
        self.results["collisions"] = rows
        return rows

    def time_steps(self, pack):
        runs = {}
        for dt in self.dts:
            for seed in self.seeds:
                name = f"dt{dt:g}_s{seed}"
                out = os.path.join(self.a.out, name)
                summ, wall = self.silo(self.scene("dt", dt), out, "--from-packing", pack,
                                       "--seed", str(seed), may_fail=True)
                if summ is None:
                    runs[name] = {"dt": dt, "seed": seed, "failed": wall}
                    print(f"  dt {dt:g} seed {seed}: stopped: {wall}", flush=True)
                    continue
                rep = os.path.join(out, "replay")
                sh([self.replay_exe, os.path.join(out, "traj.bin"), "--no-plots", "--out", rep])
                with open(os.path.join(rep, "replay.json")) as f:
                    r = json.load(f)
                ph = {p["name"]: p for p in summ["phases"]}
                steps = sum(ph[k]["steps"] for k in ("warmup", "record_consecutive", "record_averages"))
                secs = sum(ph[k]["wall_seconds"] for k in ("warmup", "record_consecutive", "record_averages"))
                runs[name] = {
                    "dt": dt, "seed": seed,
                    "flow": summ["flow_rate"]["particles_per_second"],
                    "flow_err": summ["flow_rate"]["stderr"],
                    "phi": r["packing_fraction"]["mean"], "phi_err": r["packing_fraction"]["stderr"],
                    "gamma_star": r["collisions"]["gamma_star_per_s_d2"],
                    "gamma_star_err": r["collisions"]["gamma_star_per_s_d2_stderr"],
                    "wall_per_sim_s": secs / (steps * dt),
                    "particle_steps_per_s": steps * 5000 / secs,
                    "bytes_per_sim_s": os.path.getsize(os.path.join(out, "traj.bin")) / (steps * dt),
                    "energy_worst": summ["checks"]["energy_worst"],
                }
                print(f"  dt {dt:g} seed {seed}: flow {runs[name]['flow']:.1f}, "
                      f"Gamma* {runs[name]['gamma_star']:.1f}, {secs:.1f} s", flush=True)
                shutil.rmtree(rep)
        self.results["dt_runs"] = runs
        table = []
        self.results["dt_failed"] = {}
        for dt in self.dts:
            rs = [r for r in runs.values() if r["dt"] == dt and "failed" not in r]
            failed = [r["failed"] for r in runs.values() if r["dt"] == dt and "failed" in r]
            if failed:
                self.results["dt_failed"][f"{dt:g}"] = failed
            if len(rs) < 2:
                continue
            row = {"dt": dt, "failed_runs": len(failed)}
            for key in ("flow", "phi", "gamma_star"):
                row[key], row[key + "_err"] = mean_err([r[key] for r in rs], [r[key + "_err"] for r in rs])
            row["wall_per_sim_s"] = min(r["wall_per_sim_s"] for r in rs)
            row["particle_steps_per_s"] = max(r["particle_steps_per_s"] for r in rs)
            row["energy_worst"] = max(r["energy_worst"] for r in rs)
            table.append(row)
        ref = table[-1]
        for row in table:
            for key in ("flow", "phi", "gamma_star"):
                d = row[key] - ref[key]
                s = math.hypot(row[key + "_err"], ref[key + "_err"]) if row is not ref else row[key + "_err"]
                row[key + "_bias"] = d / ref[key]
                row[key + "_bias_err"] = s / ref[key]
        self.results["dt_table"] = table
        return table

    # -- recording stride --------------------------------------------------------------------
    def strides_study(self, pack):
        base = [os.path.join(self.a.out, f"dt{1e-5:g}_s{s}", "traj.bin") for s in self.seeds]
        per = {k: [] for k in self.strides}
        for traj in base:
            g1 = None
            for k in self.strides:
                rep = os.path.join(self.a.out, "stride_replay")
                sh([self.replay_exe, traj, "--subsample", str(k), "--allow-coarse-stride",
                    "--no-plots", "--out", rep])
                with open(os.path.join(rep, "replay.json")) as f:
                    g = json.load(f)["collisions"]["gamma_star_per_s_d2"]
                shutil.rmtree(rep)
                g1 = g if k == 1 else g1
                per[k].append(g / g1 - 1)
        table = []
        for k in self.strides:
            # The bytes of a consecutive recording at this stride, measured: 200 frames.
            s = self.scene(f"stride{k}", warmup_s=0, consecutive=200, averages=0, stride=k)
            out = os.path.join(self.a.out, f"stride{k}")
            self.silo(s, out, "--from-packing", pack)
            size = os.path.getsize(os.path.join(out, "traj.bin"))
            m, e = mean_err(per[k])
            table.append({"stride": k, "gamma_star_bias": m, "gamma_star_bias_err": e,
                          "bytes_per_sim_s": size / (200 * k * 1e-5)})
            shutil.rmtree(out)
        self.results["stride_table"] = table
        return table

    # -- neighbour structure -----------------------------------------------------------------
    def neighbours(self, pack):
        """Cost of each skin and sort interval: every setting once per round, the rounds
        interleaved so that the machine's drifts hit them alike; the median of the rounds."""
        settings = [("skin_d", v) for v in self.skins] + [("sort_every", v) for v in self.sorts]
        rates = {k: [] for k in settings}
        csvs = {}
        for rnd in range(self.rounds):
            for key, v in settings:
                skin = v if key == "skin_d" else DEFAULT["skin_d"]
                sort = v if key == "sort_every" else DEFAULT["sort_every"]
                s = self.scene(f"nb_{key}_{v}", warmup_s=0.2, consecutive=0, averages=1,
                               neighbour=f"[neighbour]\nskin = {skin * 1e-3!r}\nsort_every = {sort}")
                out = os.path.join(self.a.out, f"nb_{key}_{v}")
                summ, _ = self.silo(s, out, "--from-packing", pack)
                rates[(key, v)].append(
                    {p["name"]: p for p in summ["phases"]}["warmup"]["particle_steps_per_second"])
                if rnd == 0:
                    csvs[(key, v)] = sh([self.replay_exe, os.path.join(out, "traj.bin"), "--export",
                                         "csv", "--recording", "averages"])
                shutil.rmtree(out)
        ref = csvs[("skin_d", DEFAULT["skin_d"])]
        table = []
        for key, v in settings:
            r = sorted(rates[(key, v)])
            table.append({"parameter": key, "value": v, "particle_steps_per_s": r[len(r) // 2],
                          "rounds": r, "rounds_in_order": rates[(key, v)],
                          "bitwise_equal_to_default": csvs[(key, v)] == ref})
        self.results["neighbour_table"] = table
        return table

    # -- the chart ---------------------------------------------------------------------------
    def pareto(self, points):
        """points: list of (cost, [error bounds...]); the indices on the front: no other point
        is cheaper with every error bound at most as large."""
        front = []
        for i, (ci, ei) in enumerate(points):
            dominated = any(cj < ci and all(a <= b for a, b in zip(ej, ei))
                            for j, (cj, ej) in enumerate(points) if j != i)
            if not dominated:
                front.append(i)
        return front

    def report(self, coll, dts, strides, nbs):
        docs = self.a.docs
        with open(os.path.join(docs, "results.json"), "w") as f:
            json.dump(self.results, f, indent=1)

        def bound(b, e):  # the largest bias the data allow (3 sigma): noise never counts as
            return abs(b) + 3 * e  # a bias, nor as an accuracy the data do not show

        def shown(b, e):  # a bias beyond 3 sigma is marked
            return f"{100 * b:+.2f} +- {100 * e:.2f} %" + (" (*)" if abs(b) > 3 * e else "")

        # e_eff error of the fastest pair impact (3 m/s) at each dt of the silo axis.
        eerr = {float(r["dt"]): float(r["e_rms_error"]) for r in coll
                if r["kind"] == "pair" and float(r["v"]) == 3.0}
        pts = [(r["wall_per_sim_s"], [eerr.get(r["dt"], 0.0)] +
                [bound(r[k + "_bias"], r[k + "_bias_err"]) for k in ("flow", "phi", "gamma_star")])
               for r in dts]
        for i in self.pareto(pts):
            dts[i]["pareto"] = True
        spts = [(r["bytes_per_sim_s"], [bound(r["gamma_star_bias"], r["gamma_star_bias_err"])]) for r in strides]
        for i in self.pareto(spts):
            strides[i]["pareto"] = True
        for key in ("skin_d", "sort_every"):
            rows = [r for r in nbs if r["parameter"] == key]
            fastest = max(r["particle_steps_per_s"] for r in rows)
            for r in rows:
                r["pareto"] = r["bitwise_equal_to_default"] and r["particle_steps_per_s"] == fastest
        with open(os.path.join(docs, "results.json"), "w") as f:
            json.dump(self.results, f, indent=1)

        md = []
        md.append("| dt (s) | wall s per simulated s | particle-steps/s | e_eff error at 3 m/s (rms) | "
                  "flow rate bias | phi bias | Gamma* bias | energy rise (worst / allowance) | front |")
        md.append("|---|---|---|---|---|---|---|---|---|")
        for r in dts:
            md.append(f"| {r['dt']:g}{' (default)' if r['dt'] == DEFAULT['dt'] else ''} | "
                      f"{r['wall_per_sim_s']:.1f} | {r['particle_steps_per_s']:.3g} | "
                      f"{100 * eerr.get(r['dt'], float('nan')):.1f} % | "
                      + " | ".join(shown(r[k + "_bias"], r[k + "_bias_err"])
                                   for k in ("flow", "phi", "gamma_star"))
                      + f" | {r['energy_worst']:.3g} | {'yes' if r.get('pareto') else 'no'} |")
        for dt, msgs in self.results.get("dt_failed", {}).items():
            md.append(f"\ndt = {dt} s: {len(msgs)} of {len(self.seeds)} runs stopped by the run-time "
                      f"checks; the first: `{msgs[0]}`")
        md.append("")
        md.append("| stride (steps) | bytes per simulated s (consecutive recording) | Gamma* bias (paired) | front |")
        md.append("|---|---|---|---|")
        for r in strides:
            md.append(f"| {r['stride']}{' (default)' if r['stride'] == DEFAULT['stride'] else ''} | "
                      f"{r['bytes_per_sim_s']:.3g} | {shown(r['gamma_star_bias'], r['gamma_star_bias_err'])} | "
                      f"{'yes' if r.get('pareto') else 'no'} |")
        md.append("")
        md.append(f"| parameter | value | particle-steps/s (median of {self.rounds} interleaved rounds) | "
                  "rounds | state bitwise equal to the default's | front |")
        md.append("|---|---|---|---|---|---|")
        for r in nbs:
            dflt = r["value"] == DEFAULT[r["parameter"]]
            md.append(f"| {r['parameter']} | {r['value']}{' (default)' if dflt else ''} | "
                      f"{r['particle_steps_per_s']:.3g} | {', '.join(f'{x:.3g}' for x in r['rounds'])} | "
                      f"{'yes' if r['bitwise_equal_to_default'] else 'NO'} | "
                      f"{'yes' if r['pareto'] else 'no'} |")
        with open(os.path.join(docs, "tables.md"), "w") as f:
            f.write("\n".join(md) + "\n")

        # Data files and the chart.
        with open(os.path.join(docs, "dt.dat"), "w") as f:
            f.write("# dt wall_per_sim_s e_err flow_bias flow_err phi_bias phi_err gs_bias gs_err pareto\n")
            for r in dts:
                f.write(f"{r['dt']} {r['wall_per_sim_s']} {eerr.get(r['dt'], 0)} "
                        + " ".join(f"{100 * r[k + '_bias']} {100 * r[k + '_bias_err']}"
                                   for k in ("flow", "phi", "gamma_star"))
                        + f" {1 if r.get('pareto') else 0}\n")
        with open(os.path.join(docs, "stride.dat"), "w") as f:
            f.write("# stride bytes_per_sim_s gs_bias gs_err pareto\n")
            for r in strides:
                f.write(f"{r['stride']} {r['bytes_per_sim_s']} {100 * r['gamma_star_bias']} "
                        f"{100 * r['gamma_star_bias_err']} {1 if r.get('pareto') else 0}\n")
        with open(os.path.join(docs, "collisions_pair3.dat"), "w") as f:
            for r in coll:
                if r["kind"] == "pair" and float(r["v"]) == 3.0:
                    f.write(f"{r['dt']} {1 / float(r['dt'])} {100 * float(r['e_rms_error'])}\n")
        gp = f"""set terminal svg size 1100,820 dynamic noenhanced font "sans,11"
set output "{os.path.join(docs, 'chart.svg')}"
set multiplot layout 2,2 title "Speed against accuracy: the quick reference silo (D = 6 d, N = 5000, planar), {self.results['mode']} study"
set grid
set key top right
set title "Time step: head-on pair collisions at 3 m/s (16 phases)"
set logscale xy
set xlabel "cost: steps per simulated second (1/dt)"
set ylabel "restitution error against the contact ODE (rms, %)"
set arrow 1 from first 1/5.05e-5, graph 0 to first 1/5.05e-5, graph 1 nohead dt 2 lc "red"
set label 1 "refused above" at first 1/5.05e-5, graph 0.92 right offset -0.5,0 tc "red"
plot "{docs}/collisions_pair3.dat" u 2:3 w lp pt 7 t "restitution error", \
     "{docs}/collisions_pair3.dat" u (abs($1-1e-5)<1e-12?$2:1/0):3 w p pt 6 ps 3 lw 2 t "default dt = 1e-5 s"
unset arrow 1
unset label 1
unset logscale y
set title "Time step: silo observables against the finest dt (3 seeds)"
set xlabel "cost: wall seconds per simulated second (2 threads)"
set ylabel "bias (%), error bars 1 sigma"
plot "{docs}/dt.dat" u ($2*0.97):4:5 w yerrorbars pt 7 t "flow rate", \
     "{docs}/dt.dat" u 2:6:7 w yerrorbars pt 5 t "phi", \
     "{docs}/dt.dat" u ($2*1.03):8:9 w yerrorbars pt 9 t "Gamma*", \
     "{docs}/dt.dat" u 2:(-16):(sprintf("%g s%s", $1, $10==1 ? " (front)" : "")) w labels rotate by 90 left notitle, \
     "{docs}/dt.dat" u (abs($1-1e-5)<1e-12?$2:1/0):(0) w p pt 6 ps 3 lw 2 t "default"
set title "Recording stride: Gamma* of every k-th frame, paired with stride 1"
set xlabel "cost: bytes of consecutive recording per simulated second"
set ylabel "Gamma* bias (%), error bars 1 sigma"
set arrow 2 from graph 0, first -5 to graph 1, first -5 nohead dt 2 lc "red"
set label 2 "-5 %" at graph 0.02, first -5 offset 0,0.7 tc "red"
plot "{docs}/stride.dat" u 2:3:4 w yerrorbars pt 7 t "Gamma*", \
     "" u 2:3:(sprintf("%d", $1)) w labels offset 1.2,0.9 notitle, \
     "" u ($1==1?$2:1/0):3 w p pt 6 ps 3 lw 2 t "default"
unset arrow 2
unset label 2
unset logscale x
set title "Neighbour skin and sort interval: cost only (every state bitwise equal)"
set xlabel ""
set ylabel "particle-steps per second (median of rounds)"
set yrange [0:*]
set style data histogram
set style fill solid 0.6
set xtics rotate by -30
plot "{docs}/neighbour.dat" u 2:xtic(1) t "particle-steps/s"
unset multiplot
"""
        with open(os.path.join(docs, "neighbour.dat"), "w") as f:
            for r in nbs:
                label = (f"skin {r['value']} d") if r["parameter"] == "skin_d" else f"sort every {r['value']}"
                f.write(f"\"{label}\" {r['particle_steps_per_s']}\n")
        with open(os.path.join(docs, "chart.gp"), "w") as f:
            f.write(gp)
        subprocess.run(["gnuplot", os.path.join(docs, "chart.gp")], check=True)
        print("\n".join(md))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--quick", action="store_true")
    g.add_argument("--full", action="store_true")
    g.add_argument("--smoke", action="store_true", help="a one-minute run of the pipeline")
    p.add_argument("--build", default="build")
    p.add_argument("--out")
    p.add_argument("--docs", default="docs/speed-vs-accuracy")
    p.add_argument("--neighbours-only", type=int, metavar="ROUNDS",
                   help="only the neighbour axis, skins 0.1 to 0.8 d and sort intervals "
                   "1000, 10000, in this many interleaved rounds, into neighbours.md")
    p.add_argument("--replot", action="store_true",
                   help="redraw the tables and the chart from the docs folder's results.json")
    a = p.parse_args()
    a.quick = a.quick or a.smoke
    a.out = a.out or ("runs/speed_accuracy_quick" if a.quick else "runs/speed_accuracy")
    os.makedirs(a.docs, exist_ok=True)
    st = Study(a)
    if a.neighbours_only:
        st.skins, st.sorts, st.rounds = [0.1, 0.2, 0.4, 0.6, 0.8], [1000, 10000], a.neighbours_only
        rows = st.neighbours(st.packing())
        base = {r["parameter"]: r for r in rows if r["value"] == DEFAULT[r["parameter"]]}
        lines = [f"| parameter | value | median particle-steps/s ({st.rounds} rounds) | rounds | "
                 "faster than the default in rounds | bitwise equal |", "|---|---|---|---|---|---|"]
        for r in rows:
            b = base[r["parameter"]]["rounds_in_order"]
            wins = sum(x > y for x, y in zip(r["rounds_in_order"], b))
            lines.append(f"| {r['parameter']} | {r['value']} | {r['particle_steps_per_s']:.3g} | "
                         f"{', '.join(f'{x:.3g}' for x in r['rounds_in_order'])} | {wins} of {st.rounds} | "
                         f"{'yes' if r['bitwise_equal_to_default'] else 'NO'} |")
        with open(os.path.join(a.docs, "neighbours.md"), "w") as f:
            f.write("\n".join(lines) + "\n")
        print("\n".join(lines))
        return
    if a.replot:
        with open(os.path.join(a.docs, "results.json")) as f:
            st.results = json.load(f)
        r = st.results
        st.report(r["collisions"], r["dt_table"], r["stride_table"], r["neighbour_table"])
        return
    t0 = time.time()
    print("collisions ...", flush=True)
    coll = st.collisions()
    print("packing ...", flush=True)
    pack = st.packing()
    print("time steps ...", flush=True)
    dts = st.time_steps(pack)
    print("strides ...", flush=True)
    strides = st.strides_study(pack)
    print("neighbour structure ...", flush=True)
    nbs = st.neighbours(pack)
    st.results["wall_seconds"] = time.time() - t0
    st.report(coll, dts, strides, nbs)
    print(f"done in {time.time() - t0:.0f} s; {a.docs}/tables.md, {a.docs}/chart.svg")


if __name__ == "__main__":
    main()
