#!/usr/bin/env python3
"""Speed-up from 1 to 2 (or more) threads on the reference silo in steady discharge.

The warm-up phase of a run from a settled packing (discharge with re-insertion, D = 10 d,
W = 50 d for 5000 particles, 100 d for 10000), timed by silo_run itself (summary.json,
particle-steps per second of the warm-up). Each round runs every thread count once, in turn,
so that a change in the machine's load falls on all of them alike; the speed-up is reported
per round and as the median over the rounds, and with each count at its fastest run.

    python3 perf/thread_scaling.py [--build build] [--model planar|quasi2d]
        [--particles 5000] [--steps 10000] [--rounds 5] [--threads 1,2] [--out runs/threads]

The packing is settled once per model and size (out/packing_MODEL_N.bin; the quasi-2D one
takes a few minutes). docs/speed.md has the committed results.

    python3 perf/thread_scaling.py --in-process [--model ...] [--particles ...] [--rounds 3]

times the counts against the first in one process instead (perf/config_ab with threads=N on
each side, blocks of 100 steps in turn, so that the machine's swings, which last seconds and
fall unevenly on whole runs, fall on both counts alike; the two must end in the same bits), on
the explicit scenes of perf/liggghts_compare.py made from the same packing (a bed, and a
discharge without re-insertion, 4000 steps each, skin 0.1 d, or --skin S in d: the reference
silo's own is 0.4 d): the speed-up per run as the median over its pairs of blocks, and as
the ratio of each count's fastest block (config_ab's second reading, the least disturbed).
"""
import argparse, json, os, re, statistics, subprocess, sys


def scene(model, n, steps):
    width = 50.0 * n / 5000
    return (f'model = "{model}"\n[silo]\nwidth_d = {width}\nheight_d = 100.0\noutlet_d = 10.0\n'
            f'particles = {n}\n[protocol]\nwarmup_steps = {steps}\n[record]\n'
            'consecutive_frames = 0\naverage_frames = 0\n')


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--model", default="planar", choices=["planar", "quasi2d"])
    ap.add_argument("--particles", type=int, default=5000)
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--out", default="runs/threads")
    ap.add_argument("--in-process", action="store_true")
    ap.add_argument("--skin", type=float, default=0.1,
                    help="with --in-process: the decks' neighbour skin in d (the LIGGGHTS "
                         "comparison's 0.1 d by default; the reference silo's own is 0.4 d)")
    a = ap.parse_args()
    threads = [int(t) for t in a.threads.split(",")]
    os.makedirs(a.out, exist_ok=True)
    tag = f"{a.model}_{a.particles}"
    toml = os.path.join(a.out, f"{tag}.toml")
    with open(toml, "w") as f:
        f.write(scene(a.model, a.particles, a.steps))
    silo = os.path.join(a.build, "engine", "silo_run")
    packing = os.path.join(a.out, f"packing_{tag}.bin")
    if not os.path.exists(packing):
        subprocess.run([silo, toml, "--quiet", "--save-packing", packing, "--out",
                        os.path.join(a.out, f"settle_{tag}")], check=True, capture_output=True)
    if a.in_process:
        return in_process(a, threads, tag, packing)
    rates = {t: [] for t in threads}
    for _ in range(a.rounds):
        for t in threads:
            run = os.path.join(a.out, f"{tag}_t{t}")
            subprocess.run([silo, toml, "--quiet", "--from-packing", packing, "--out", run],
                           check=True, capture_output=True, env=dict(os.environ, OMP_NUM_THREADS=str(t)))
            s = json.load(open(os.path.join(run, "summary.json")))
            rates[t].append(next(p for p in s["phases"] if p["name"] == "warmup")
                            ["particle_steps_per_second"])
    base = threads[0]
    print(f"{a.model}, {a.particles} particles, {a.steps} steps of discharge, {a.rounds} rounds")
    print()
    print("| threads | particle-steps/s (median) | speed-up per round | speed-up (median) |")
    print("|---|---|---|---|")
    for t in threads:
        ratios = [r / b for r, b in zip(rates[t], rates[base])]
        print(f"| {t} | {statistics.median(rates[t]):.3g} | "
              f"{', '.join(f'{r:.2f}' for r in ratios)} | {statistics.median(ratios):.2f} |")
    # Each thread count at its fastest run: the machine's slow spells, which come and go from
    # one run to the next, slow the counts unevenly; the fastest runs are the least disturbed.
    print()
    print("each at its fastest run: " + ", ".join(
        f"{t} threads {max(rates[t]):.3g} ({max(rates[t]) / max(rates[base]):.2f})" for t in threads))


def in_process(a, threads, tag, packing):
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import liggghts_compare as lc
    lc.W_D, lc.N = 50.0 * a.particles / 5000, a.particles  # the silo of scene() above
    out = os.path.join(a.out, f"decks_{tag}")
    rows = lc.settled_packing(a.build, out, a.model, packing)
    ab = os.path.join(a.build, "perf", "config_ab")
    base = threads[0]
    print(f"{a.model}, {a.particles} particles, skin {a.skin:g} d, in one process (config_ab), "
          f"{a.rounds} runs each")
    print()
    print("| scene | threads | speed-up per run (median of its pairs of blocks) | median | "
          "each count at its fastest block, per run | median |")
    print("|---|---|---|---|---|---|")
    for kind in ("bed", "discharge"):
        deck = os.path.join(out, f"{kind}.toml" if a.skin == 0.1 else f"{kind}_skin{a.skin:g}.toml")
        lc.silo_scene(rows, kind, 4000, deck, a.model, a.skin)
        for t in threads[1:]:
            ups, fast = [], []
            for _ in range(a.rounds):
                r = subprocess.run([ab, deck, "--a", f"threads={base}", "--b", f"threads={t}",
                                    "--steps", "4000"], capture_output=True, text=True)
                if r.returncode != 0:
                    sys.exit(f"thread_scaling.py: config_ab failed on {deck}:\n{r.stdout}{r.stderr}")
                ups.append(1.0 / float(re.search(r"per pair of blocks median ([0-9.]+)",
                                                 r.stdout).group(1)))
                fast.append(1.0 / float(re.search(r"fastest blocks: .* b/a ([0-9.]+)",
                                                  r.stdout).group(1)))
            print(f"| {kind} | {base} to {t} | {', '.join(f'{u:.2f}' for u in ups)} | "
                  f"{statistics.median(ups):.2f} | {', '.join(f'{u:.2f}' for u in fast)} | "
                  f"{statistics.median(fast):.2f} |")


if __name__ == "__main__":
    main()
