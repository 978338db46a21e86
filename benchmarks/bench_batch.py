"""Throughput of ``gaitfd batch`` (trials per minute, the whole command: cluster start, every trial,
the tables) on 1 and on 2 local worker processes, and their ratio (target >= 1.8x on 2 cores).

Trials: the shipped subject01 walk, one complete gait cycle each (small trial files written to a
temporary folder that point at the shipped data and its calibration), cases 1 and 2, each with its
figures and report as a real batch draws them (--no-figures: without). A batch has a fixed cost
that does not shrink with workers (the command's imports, the cluster's start, each worker's
imports and compiled-code load: printed as the one-trial batch time): with trials this short the
ratio measures that cost as much as the parallel work, so the default batch is long enough for the
work to dominate, as it does for real trials (``gaitfd run`` with calibration takes about a minute
each). The machine's load average is printed too: other processes on the cores lower the ratio,
so compare runs on an otherwise idle machine.

    python benchmarks/bench_batch.py [--trials 8] [--no-figures]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from gaitfd.io.trial import default_trial_path

WINDOWS = [(0.618, 1.852), (0.62, 1.85), (0.63, 1.85), (0.62, 1.84)]  # right cycles: cases 1 and 2 complete


def trial_files(folder: Path, n: int) -> list[Path]:
    d = default_trial_path().parent
    paths = []
    for k in range(n):
        t0, t1 = WINDOWS[k % len(WINDOWS)]
        p = folder / f"walk_{k}.toml"
        p.write_text(f'name = "walk_{k}"\nmass_kg = 72.6\n[markers]\nfile = "{d / "subject01_walk.trc"}"\n'
                     f'static = "{d / "subject01_static.trc"}"\nmap = "opensim-gait"\n[forces]\n'
                     f'file = "{d / "subject01_walk_grf.mot"}"\nexternal_loads = "{d / "subject01_walk_grf.xml"}"\n'
                     f"[window]\nstart_s = {t0}\nend_s = {t1}\n[calibration]\n"
                     f'feet = "{d / "feet.toml"}"\nweights = "{d / "weights.toml"}"\n')
        paths.append(p)
    return paths


def run(trials: list[Path], out: Path, workers: int, figures: bool) -> float:
    cmd = [sys.executable, "-m", "gaitfd.cli", "batch", *map(str, trials), "--out", str(out),
           "--workers", str(workers), "--cases", "1,2", "--quiet"] + ([] if figures else ["--no-figures"])
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        table = (out / "batch.csv").read_text() if (out / "batch.csv").exists() else ""
        raise SystemExit(f"batch failed ({p.returncode}):\n{table}{p.stderr.strip()[-2000:]}")
    return wall


BURN = "import time\nt = time.perf_counter()\ns = 0\nfor i in range(15_000_000):\n    s += i * i\n"


def machine_ceiling(rounds: int = 3) -> float:
    """The machine's own 2-process ceiling: wall time of 2·rounds independent pure-Python loops run
    one at a time over the same run two at a time. On a host that gives a VM's vCPUs less than a
    core each this is well below 2, and no batch can beat it."""
    def wall(parallel: int) -> float:
        t0 = time.perf_counter()
        for _ in range(2 * rounds // parallel):
            procs = [subprocess.Popen([sys.executable, "-c", BURN]) for _ in range(parallel)]
            for p in procs:
                p.wait()
        return time.perf_counter() - t0
    return wall(1) / wall(2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--no-figures", action="store_true", help="no per-trial figures")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        trials = trial_files(tmp, a.trials)
        run(trials[:1], tmp / "warm", 1, False)  # numba's on-disk cache and the OS file cache, once
        fixed = run(trials[:1], tmp / "one", 1, False)
        load0 = os.getloadavg()[0]
        walls = {w: run(trials, tmp / f"w{w}", w, not a.no_figures) for w in (1, 2)}
        load1 = os.getloadavg()[0]
    ceiling = machine_ceiling()
    for w, s in walls.items():
        print(f"batch of {a.trials} trials on {w} worker(s): {s:6.1f} s  ({60 * a.trials / s:5.2f} trials/min)")
    print(f"one-trial batch (the fixed cost + one trial): {fixed:.1f} s")
    ratio = walls[1] / walls[2]
    print(f"throughput ratio 2 workers / 1 worker: {ratio:.2f}x (target >= 1.8x); "
          f"{os.cpu_count()} cores, load average {load0:.1f} before, {load1:.1f} after")
    print(f"this machine's ceiling (two independent pure-Python processes vs one): {ceiling:.2f}x; "
          f"the batch reaches {100 * (ratio - 1) / max(ceiling - 1, 1e-9):.0f} % of the speed-up the machine allows")


if __name__ == "__main__":
    main()
