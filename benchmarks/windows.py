"""`make windows`: do the case-2 weights generalise, and does case 2 stay upright untuned?

    python benchmarks/windows.py [--out out/windows] [--skip-tuning] [--skip-corpus] [--corpus-run]
                                 [--shared DIR]

Everything goes through the real CLI (`gaitfd run`, `gaitfd simulate --cases 2`), one process at a
time. On the shipped trial, case 2 is scored on four windows (right cycle, 0.618–2.450 s, left
cycle, 1.0–2.4 s starting in single support) with:

- the shipped calibration (what `gaitfd run --seed 0` writes on the trial: feet and weights tuned
  on the right cycle and on the longest measured window 0.618–2.459 s, so they have seen every
  window scored here);
- uniform weights (all 1) and the shipped feet;
- the feet and weights of `gaitfd run` on the right cycle only and on the left cycle only. `run`
  tunes on the trial's window *and* the longest measured window (which, on this trial, holds every
  other window), so for a held-out score the run sees a copy of the data cut short
  (markers and forces up to 2.10 s, resp. from 1.05 s): its only measured cycle is then the one
  it is told to tune on. The scores are on the full, uncut trial.

On each corpus trial (`benchmarks/corpus/*.toml`), case 2 with uniform weights and the default
feet; with `--corpus-run`, also `gaitfd run --cases 2` of the trial (tuned feet and weights) and
case 2 with uniform weights on that run's feet.

Prints a Markdown table and writes it to OUT/windows.md, with OUT/windows.json. A results folder
that already holds a summary.json is reused (delete it, or the whole OUT, to re-measure).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from corpus import HERE, _data_present, _fmt, _trials

REPO = HERE.parent
DATA = REPO / "src" / "gaitfd" / "data" / "subject01_walk"
COORDS = ("x", "y", "trunk", "r_hip", "r_knee", "r_ankle", "l_hip", "l_knee", "l_ankle", "neck",
          "r_shoulder", "r_elbow", "l_shoulder", "l_elbow")

#: name -> (start_s, end_s) on the shipped trial ("auto": the first complete right cycle)
WINDOWS = {
    "right cycle (auto)": ("auto", "auto"),
    "0.618–2.450 s": (0.618, 2.450),
    "left cycle 1.245–2.459 s": (1.245, 2.459),
    "1.0–2.4 s (single support)": (1.0, 2.4),
}
#: tuning runs: name -> (window, data kept (t_lo, t_hi) s)
TUNING = {
    "right cycle only": ((0.6182, 1.8522), (0.0, 2.10)),
    "left cycle only": ((1.2452, 2.4588), (1.05, 9.9)),
}


def _num(v) -> str:
    return f'"{v}"' if isinstance(v, str) else repr(v)


def _trial_toml(name: str, window, markers: Path, forces: Path, reference: bool) -> str:
    """A trial file for subject01 with absolute paths (the shipped trial's other settings)."""
    ref = (f'[reference]\nik = "{DATA / "ik_reference.mot"}"\nid = "{DATA / "id_reference.sto"}"\n'
           if reference else "")
    return (f'name = "{name}"\nmass_kg = 72.6\nsex = "male"\n'
            f'[markers]\nfile = "{markers}"\nstatic = "{DATA / "subject01_static.trc"}"\nmap = "opensim-gait"\n'
            f'[forces]\nfile = "{forces}"\nexternal_loads = "{DATA / "subject01_walk_grf.xml"}"\n'
            f'[treadmill]\nspeed_mps = "auto"\n'
            f'[window]\nstart_s = {_num(window[0])}\nend_s = {_num(window[1])}\n'
            f'[filter]\nlowpass_hz = 6.0\n{ref}')


def _cut_trc(src: Path, dst: Path, t_lo: float, t_hi: float) -> None:
    """The frames of a TRC file with t_lo <= time <= t_hi (NumFrames updated)."""
    lines = src.read_text().splitlines()
    head, body = lines[:5], [ln for ln in lines[5:] if ln.strip()]
    keep = [ln for ln in body if t_lo - 1e-9 <= float(ln.split("\t")[1]) <= t_hi + 1e-9]
    names, values = head[1].split("\t"), head[2].split("\t")
    for key in ("NumFrames", "OrigNumFrames"):
        values[names.index(key)] = str(len(keep))
    head[2] = "\t".join(values)
    dst.write_text("\n".join(head + [""] + keep) + "\n")


def _cut_mot(src: Path, dst: Path, t_lo: float, t_hi: float) -> None:
    """The rows of a .mot file with t_lo <= time <= t_hi (nRows updated)."""
    lines = src.read_text().splitlines()
    end = next(i for i, ln in enumerate(lines) if ln.strip().lower() == "endheader")
    head, cols, body = lines[:end + 1], lines[end + 1], lines[end + 2:]
    keep = [ln for ln in body if ln.strip() and t_lo - 1e-9 <= float(ln.split()[0]) <= t_hi + 1e-9]
    head = [f"nRows={len(keep)}" if ln.startswith("nRows=") else ln for ln in head]
    dst.write_text("\n".join(head + [cols] + keep) + "\n")


def _uniform_weights(path: Path) -> Path:
    path.write_text("# uniform case-2 weights (benchmarks/windows.py)\n[weights]\n"
                    + "".join(f"{k} = 1.0\n" for k in COORDS))
    return path


def _gaitfd(args: list[str], out: Path, log_root: Path) -> tuple[int, float]:
    """One `gaitfd` command (niced) into OUT, unless OUT already holds a summary.json."""
    if (out / "summary.json").is_file():
        return -1, 0.0
    cmd = ["nice", "-n", "10", sys.executable, "-m", "gaitfd.cli", *args, "--out", str(out),
           "--force", "--quiet"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    (log_root / f"{out.name}.log").write_text(" ".join(cmd) + "\n" + proc.stdout + proc.stderr)
    print(f"{out.name}: exit {proc.returncode} in {wall:.0f} s", file=sys.stderr)
    return proc.returncode, wall


def _case2(out: Path) -> dict:
    """Case 2's outcome from a results folder's summary.json."""
    f = out / "summary.json"
    if not f.is_file():
        return {"missing": True}
    s = json.loads(f.read_text())
    c = s.get("cases", {}).get("2", {})
    w = s["window"]
    return {"window_s": [round(w["start_s"], 4), round(w["end_s"], 4)], "completed": c.get("completed"),
            "lost": c.get("lost"), "failure": c.get("failure"), "rmse_m": c.get("rmse_m"),
            "vgrf_percent_bw": c.get("vertical_force_rmse_percent_bw"),
            "peak_ratio": c.get("peak_vertical_force_ratio"), "simulated_s": c.get("simulated_s")}


def _done(r: dict) -> str:
    if r.get("missing"):
        return "no result"
    if r.get("lost"):
        f = r.get("failure") or {}
        return f"LOST at {f.get('time_s', float('nan')):.2f} s ({f.get('reason', '?')})"
    return {True: "completed", False: "not completed"}.get(r.get("completed"), "—")


def _table(rows: list[dict]) -> str:
    head = ("| trial | tuned on | scored on | feet | weights | case 2 | RMSE (cm) | "
            "vertical GRF RMSE r / l (% BW) | peak vertical force r / l (× measured) |")
    lines = [head, "|" + "|".join(["---"] * 9) + "|"]
    for r in rows:
        v, pk = r.get("vgrf_percent_bw") or {}, r.get("peak_ratio") or {}
        win = r.get("window_s")
        scored = r["scored"] + (f" ({win[0]:.3f}–{win[1]:.3f})" if win and "auto" in r["scored"] else "")
        lines.append("| " + " | ".join([
            r["trial"], r["tuned_on"], scored, r["feet"], r["weights"], _done(r), _fmt(r.get("rmse_m"), 100),
            f"{_fmt(v.get('r'), 1, 1)} / {_fmt(v.get('l'), 1, 1)}" if v else "—",
            f"{_fmt(pk.get('r'))} / {_fmt(pk.get('l'))}" if pk else "—"]) + " |")
    return "\n".join(lines)


def _shipped(out_root: Path, tuning: bool) -> list[dict]:
    trials, logs = out_root / "trials", out_root / "logs"
    trials.mkdir(parents=True, exist_ok=True)
    logs.mkdir(exist_ok=True)
    uniform = _uniform_weights(out_root / "uniform_weights.toml")
    marker_file, force_file = DATA / "subject01_walk.trc", DATA / "subject01_walk_grf.mot"
    windows = {}
    for i, (name, win) in enumerate(WINDOWS.items()):
        p = trials / f"subject01_w{i + 1}.toml"
        p.write_text(_trial_toml(f"subject01_w{i + 1}", win, marker_file, force_file, reference=True))
        windows[name] = p
    # weight sets: dir label -> (tuned on, feet file, feet name, weights file, weights name)
    shipped_feet = DATA / "feet.toml"
    sets = {"shipped": ("right cycle + 0.618–2.459 s (shipped)", shipped_feet, "shipped",
                        DATA / "weights.toml", "shipped (tuned)"),
            "uniform": ("— (all 1)", shipped_feet, "shipped", uniform, "uniform")}
    if tuning:
        for j, (name, (win, (t_lo, t_hi))) in enumerate(TUNING.items()):
            stem = f"subject01_tune{j + 1}"
            _cut_trc(marker_file, trials / f"{stem}.trc", t_lo, t_hi)
            _cut_mot(force_file, trials / f"{stem}_grf.mot", t_lo, t_hi)
            p = trials / f"{stem}.toml"
            p.write_text(_trial_toml(stem, win, trials / f"{stem}.trc", trials / f"{stem}_grf.mot", False))
            run = out_root / f"run_{stem}"
            _gaitfd(["run", str(p), "--cases", "2", "--seed", "0"], run, logs)
            if (run / "weights.toml").is_file() and (run / "feet.toml").is_file():
                sets[f"run{j + 1}"] = (f"{name} (data {t_lo:g}–{min(t_hi, 2.5):g} s)", run / "feet.toml",
                                       f"run on {name}", run / "weights.toml", f"run on {name} (tuned)")
                if j == 0:
                    sets["uniform_run1"] = ("— (all 1)", run / "feet.toml", f"run on {name}", uniform, "uniform")
    rows = []
    for label, (tuned_on, feet, feet_name, weights, weights_name) in sets.items():
        for k, (wname, trial) in enumerate(windows.items()):
            out = out_root / f"sim_{label}_w{k + 1}"
            _gaitfd(["simulate", str(trial), "--cases", "2", "--feet", str(feet), "--weights", str(weights)],
                    out, logs)
            rows.append({"trial": "subject01", "tuned_on": tuned_on, "scored": wname, "feet": feet_name,
                         "weights": weights_name, "results": str(out), **_case2(out)})
    return rows


def _corpus(out_root: Path, run: bool, shared: Path) -> list[dict]:
    logs, trials = out_root / "logs", out_root / "trials"
    logs.mkdir(parents=True, exist_ok=True)
    trials.mkdir(exist_ok=True)
    uniform = _uniform_weights(out_root / "uniform_weights.toml")
    rows = []
    for name, src in _trials():
        if src is None:
            continue
        trial = trials / src.name  # the corpus file with its ../shared paths made absolute
        trial.write_text(src.read_text().replace('"../../../shared/', f'"{shared.resolve()}/'))
        if not _data_present(trial):
            rows.append({"trial": name, "tuned_on": "—", "scored": "auto", "feet": "—", "weights": "—",
                         "missing": True})
            continue
        out = out_root / f"corpus_{name}_uniform_default_feet"
        _gaitfd(["simulate", str(trial), "--cases", "2", "--weights", str(uniform)], out, logs)
        rows.append({"trial": name, "tuned_on": "—", "scored": "auto", "feet": "default", "weights": "uniform",
                     "results": str(out), **_case2(out)})
        if not run:
            continue
        rdir = out_root / f"corpus_{name}_run"
        _gaitfd(["run", str(trial), "--cases", "2", "--seed", "0"], rdir, logs)
        rows.append({"trial": name, "tuned_on": "auto (run)", "scored": "auto", "feet": "run", "weights": "run (tuned)",
                     "results": str(rdir), **_case2(rdir)})
        if (rdir / "feet.toml").is_file():
            out = out_root / f"corpus_{name}_uniform_run_feet"
            _gaitfd(["simulate", str(trial), "--cases", "2", "--feet", str(rdir / "feet.toml"),
                     "--weights", str(uniform)], out, logs)
            rows.append({"trial": name, "tuned_on": "—", "scored": "auto", "feet": "run", "weights": "uniform",
                         "results": str(out), **_case2(out)})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(REPO / "out" / "windows"))
    ap.add_argument("--skip-tuning", action="store_true", help="no `gaitfd run` on the shipped trial")
    ap.add_argument("--skip-corpus", action="store_true", help="the shipped trial only")
    ap.add_argument("--corpus-run", action="store_true", help="also `gaitfd run` each corpus trial")
    ap.add_argument("--shared", default=str(REPO.parent / "shared"),
                    help="the folder the corpus files' ../shared paths mean (default: ../shared beside the repo)")
    args = ap.parse_args(argv)
    out_root = Path(args.out).resolve()
    out_root.mkdir(parents=True, exist_ok=True)
    rows = _shipped(out_root, not args.skip_tuning)
    if not args.skip_corpus:
        rows += _corpus(out_root, args.corpus_run, Path(args.shared))
    table = _table(rows)
    (out_root / "windows.md").write_text(table + "\n")
    (out_root / "windows.json").write_text(json.dumps(rows, indent=1, default=str))
    print(table)
    return 0 if all(r.get("completed") for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
