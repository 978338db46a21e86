"""`make corpus`: `gaitfd run` on the shipped trial and on every trial file of benchmarks/corpus/
(minimal trial files into ../shared/data, written from the README alone), then one table.

    python benchmarks/corpus.py [--out out/corpus] [--only NAME ...] [--cases 1,2,3]
                                [--friction viscous|stick-slip] [--seed N] [--extra]

``--extra``: the trial files of benchmarks/extra/ instead (more labs' C3D walks, not in
../shared: benchmarks/extra/README.md says where to get them).

Prints the table (Markdown) and writes it to OUT/corpus.md, with OUT/corpus.json. A trial whose
data folder is absent (no ../shared beside the repo) is listed as "data absent".
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent


def _trials(extra: bool = False) -> list[tuple[str, Path | None]]:
    if extra:
        return [(p.stem, p) for p in sorted((HERE / "extra").glob("*.toml"))]
    out: list[tuple[str, Path | None]] = [("subject01_walk (shipped)", None)]
    out += [(p.stem, p) for p in sorted((HERE / "corpus").glob("*.toml"))]
    return out


def _data_present(trial: Path) -> bool:
    import tomllib

    doc = tomllib.loads(trial.read_text())
    return (trial.parent / doc["markers"]["file"]).resolve().is_file()


def _fmt(v, scale=1.0, digits=2):
    return "—" if v is None else f"{v * scale:.{digits}f}"


def _row(name: str, out: Path, code: int, wall: float) -> dict:
    row = {"trial": name, "exit": code, "wall_s": round(wall, 1)}
    summary = out / "summary.json"
    if not summary.is_file():
        return row
    s = json.loads(summary.read_text())
    inputs = s.get("inputs", {})
    row["window"] = f"{s['window']['start_s']:.3f}–{s['window']['end_s']:.3f}"
    row["window_reason"] = inputs.get("window", {}).get("reason", "")
    row["plates"] = ", ".join(f"{p['plate']}→{p['foot']}" for p in inputs.get("plates", [])) or "given"
    row["mass"] = inputs.get("mass_check", {})
    idd = s.get("inverse_dynamics", {})
    bw = s.get("body_mass_kg", 1.0) * 9.81
    row["id_residual_percent_bw"] = 100 * idd.get("residual_force_rms_N", float("nan")) / bw
    ct = s.get("contact_timing", {})
    row["timing_ms"] = 1000 * ct["max_abs_error_s"] if "max_abs_error_s" in ct else None
    row["timing_holds"] = ct.get("holds")
    row["captured_slip_m"] = ct.get("captured_stance_slip_m")
    row["cases"] = {}
    for k, c in sorted(s.get("cases", {}).items()):
        row["cases"][k] = {"completed": c.get("completed"), "lost": c.get("lost"), "rmse_m": c.get("rmse_m"),
                           "vgrf_percent_bw": c.get("vertical_force_rmse_percent_bw"),
                           "hgrf_percent_bw": c.get("grf_percent_bw", {}).get("measured", {})
                           .get("horizontal", {}).get("both"),
                           "peak_ratio": c.get("peak_vertical_force_ratio"), "slip_m": c.get("stance_slip_m"),
                           "start_ratio": c.get("start_peak_vertical_force_ratio"),
                           "landing_ratio": {f: max((e["ratio"] for e in v), default=None) for f, v in
                                             (c.get("landing_peak_vertical_force_ratio") or {}).items()},
                           "failure": c.get("failure"),
                           "timing_ms": 1000 * c["contact_timing"]["max_abs_error_s"] if "contact_timing" in c else None,
                           "timing_holds": c.get("contact_timing", {}).get("holds")}
    return row


def _table(rows: list[dict]) -> str:
    head = ("| trial | exit | window (s) | plates → feet | ID residual % BW | replayed contact timing (ms) | "
            "captured stance slip r / l (mm) | case | "
            "completed | RMSE (cm) | vertical GRF RMSE r / l (% BW) | horizontal GRF RMSE (% BW) | "
            "peak force ratio r / l | first 50 ms peak ratio r / l | landings' worst first 50 ms r / l | "
            "stance slip r / l (mm) | "
            "simulated contact timing (ms) | wall (s) |")
    lines = [head, "|" + "|".join(["---"] * 18) + "|"]
    for r in rows:
        cases = r.get("cases") or {"—": {}}
        cs = r.get("captured_slip_m") or {}
        for i, (k, c) in enumerate(cases.items()):
            v = c.get("vgrf_percent_bw") or {}
            pk, sl, st = c.get("peak_ratio") or {}, c.get("slip_m") or {}, c.get("start_ratio") or {}
            ld = c.get("landing_ratio") or {}
            first = i == 0
            done = {True: "yes", False: "no"}.get(c.get("completed"), "—")
            if c.get("lost"):
                done = f"lost at {c['failure']['time_s']:.2f} s"
            lines.append("| " + " | ".join([
                r["trial"] if first else "", str(r["exit"]) if first else "",
                r.get("window", "—") if first else "", r.get("plates", "—") if first else "",
                _fmt(r.get("id_residual_percent_bw"), 1, 1) if first else "",
                _timing(r.get("timing_ms"), r.get("timing_holds")) if first else "",
                (f"{_fmt(cs.get('r'), 1000, 0)} / {_fmt(cs.get('l'), 1000, 0)}" if cs else "—") if first else "",
                k, done, _fmt(c.get("rmse_m"), 100),
                f"{_fmt(v.get('r'), 1, 1)} / {_fmt(v.get('l'), 1, 1)}" if v else "—",
                _fmt(c.get("hgrf_percent_bw"), 1, 1),
                f"{_fmt(pk.get('r'), 1)} / {_fmt(pk.get('l'), 1)}" if pk else "—",
                f"{_fmt(st.get('r'), 1)} / {_fmt(st.get('l'), 1)}" if st else "—",
                f"{_fmt(ld.get('r'), 1)} / {_fmt(ld.get('l'), 1)}" if ld else "—",
                f"{_fmt(sl.get('r'), 1000, 0)} / {_fmt(sl.get('l'), 1000, 0)}" if sl else "—",
                _timing(c.get("timing_ms"), c.get("timing_holds")),
                f"{r['wall_s']:.0f}" if first else ""]) + " |")
    return "\n".join(lines) + ("\n\nContact timing: the worst heel strike or toe-off against the plates; "
                               "* the feet do not meet the ground when the plates say (an event beyond "
                               "±20 ms, or contact the plates do not have).")


def _timing(ms, holds) -> str:
    return "—" if ms is None else _fmt(ms, 1, 0) + ("" if holds or holds is None else "*")


def run_trial(name: str, trial: Path | None, out_root: Path, args, key: str | None = None) -> dict:
    """`gaitfd run` of one trial file (None: the shipped trial) into OUT/<key> (default: the name's
    first word), its log beside it; returns its table row. ``args``: cases, seed, friction (or None),
    budget (optional)."""
    out = out_root / (key or name.split(" ")[0])
    cmd = [str(Path(sys.executable).parent / "gaitfd"), "run", *([str(trial)] if trial else []),
           "--out", str(out), "--force", "--cases", args.cases, "--quiet", "--seed", str(args.seed),
           *(["--friction", args.friction] if args.friction else []),
           *(["--budget", str(args.budget)] if getattr(args, "budget", None) else [])]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    (out_root / f"{out.name}.log").write_text(proc.stdout + proc.stderr)
    print(f"{name}: exit {proc.returncode} in {wall:.0f} s", file=sys.stderr)
    return _row(name, out, proc.returncode, wall)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(REPO / "out" / "corpus"))
    ap.add_argument("--only", nargs="*", default=None, help="trial names (file stems) to run")
    ap.add_argument("--cases", default="1,2,3")
    ap.add_argument("--friction", choices=("viscous", "stick-slip"), default=None,
                    help="passed to `gaitfd run` (default: its own)")
    ap.add_argument("--seed", type=int, default=0, help="passed to `gaitfd run`")
    ap.add_argument("--extra", action="store_true", help="the trials of benchmarks/extra/ instead")
    ap.add_argument("--budget", type=float, default=None,
                    help="passed to `gaitfd run` (e.g. 0.25 to screen a change quickly; default: its own)")
    args = ap.parse_args(argv)
    out_root = Path(args.out)
    out_root.mkdir(parents=True, exist_ok=True)
    rows = []
    for name, trial in _trials(args.extra):
        if args.only and name.split(" ")[0] not in args.only:
            continue
        if trial is not None and not _data_present(trial):
            rows.append({"trial": name, "exit": "data absent", "wall_s": 0.0})
            continue
        rows.append(run_trial(name, trial, out_root, args))
    table = _table(rows)
    (out_root / "corpus.md").write_text(table + "\n")
    (out_root / "corpus.json").write_text(json.dumps(rows, indent=1, default=str))
    print(table)
    return 0 if all(r["exit"] in (0, "data absent") for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
