"""``gaitfd batch``: many trials at once, one Dask task per trial (a LocalCluster of worker
processes on 127.0.0.1 by default, or a cluster by address), each trial's results folder as
``gaitfd simulate`` writes it, and one table of them all (``batch.csv``, ``batch.html``).

A trial that fails is reported in the table and the others carry on. Each finished trial leaves
``batch_row.json`` in its folder (written last, atomically): ``--resume`` reuses those and runs the
rest. A worker that dies mid-trial costs only that trial: the scheduler runs it again elsewhere.
"""

from __future__ import annotations

import csv
import io
import json
import os
import time
from pathlib import Path

from .errors import UserError
from .io.atomic import atomic_write_text

ROW_FILE = "batch_row.json"
ATTEMPTS_FILE = "batch_attempts.log"
COLUMNS = ("trial", "status", "window_start_s", "window_end_s", "cases", "case1_rmse_cm", "case2_rmse_cm",
           "case3_rmse_cm", "case1_vertical_grf_pct_bw", "case2_vertical_grf_pct_bw",
           "case3_vertical_grf_pct_bw", "wall_s", "message", "folder", "file")


def run_one(trial_file: str, out: str, cases: tuple[int, ...], step_ms: float, figures: bool = True) -> dict:
    """Run one trial into ``out`` (a Dask task; also callable directly) and return its table row.
    Never raises for a bad trial or a failed simulation: the row says what went wrong. Every start
    is logged in ``out/batch_attempts.log`` (a worker lost mid-trial shows as a second start)."""
    from . import api

    t0 = time.perf_counter()
    Path(out).mkdir(parents=True, exist_ok=True)
    with open(Path(out) / ATTEMPTS_FILE, "a") as log:
        log.write(f"start {time.strftime('%Y-%m-%dT%H:%M:%S')} pid {os.getpid()}\n")
    row = {"trial": Path(trial_file).stem, "file": str(trial_file), "folder": str(out), "status": "ok",
           "message": "", "cases": ",".join(map(str, cases))}
    try:
        run = api.run_trial(trial_file, cases=cases, out=out, step_ms=step_ms, force=True, figures=figures)
        s = run.summary
        row.update(trial=s.get("trial", row["trial"]), window_start_s=s["window"]["start_s"],
                   window_end_s=s["window"]["end_s"])
        failed = []
        for k, c in s["cases"].items():
            row[f"case{k}_rmse_cm"] = 100 * c["rmse_m"]
            row[f"case{k}_vertical_grf_pct_bw"] = c["grf_percent_bw"]["measured"]["vertical"]["both"]
            if not c["completed"]:
                failed.append(f"case {k} failed at {c['failure']['time_s']:.3f} s: {c['failure']['reason']}")
        if failed:
            row.update(status="simulation failed", message="; ".join(failed))
    except UserError as e:
        row.update(status="bad input", message=e.line())
    except Exception as e:  # a bug in one trial must not stop the batch; the row keeps its name
        row.update(status="error", message=f"{type(e).__name__}: {e}")
    row["wall_s"] = time.perf_counter() - t0
    atomic_write_text(Path(out) / ROW_FILE, json.dumps(row, indent=1) + "\n")
    return row


def _folders(trials: list[Path], out: Path) -> list[Path]:
    """One folder per trial, named after its file's folder and stem (unique within the batch)."""
    names, folders = set(), []
    for t in trials:
        base = t.stem if t.stem != "trial" else t.parent.name
        name, k = base, 2
        while name in names:
            name, k = f"{base}_{k}", k + 1
        names.add(name)
        folders.append(out / name)
    return folders


def _cell(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v)


def write_tables(out: Path, rows: list[dict]) -> None:
    """batch.csv (every column, plain numbers) and batch.html (self-contained, units in the header)."""
    from .analysis.report_format import e, qty, table

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in COLUMNS])
    atomic_write_text(out / "batch.csv", buf.getvalue())
    head = ["trial", "status", "window", "case 1 RMSE", "case 2 RMSE", "case 3 RMSE", "vertical GRF (case 2)",
            "wall time", "message"]
    body = []
    for r in rows:
        win = (f"{r['window_start_s']:.3f}–{r['window_end_s']:.3f} s" if r.get("window_start_s") is not None
               else "—")
        body.append([r["trial"], r["status"], win] + [qty(r.get(f"case{k}_rmse_cm"), "cm") for k in (1, 2, 3)]
                    + [qty(r.get("case2_vertical_grf_pct_bw"), "% BW"), qty(r.get("wall_s"), "s"), r.get("message", "")])
    ok = sum(r["status"] == "ok" for r in rows)
    html = ('<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>gaitfd batch</title><style>'
            "body{font-family:Helvetica,Arial,sans-serif;margin:1.5em;color:#222}table{border-collapse:collapse}"
            "th,td{border:1px solid #d6d6d6;padding:.25em .6em}th{background:#f2f2f2;text-align:left}"
            "td.num{text-align:right;white-space:nowrap}tr.fail td{background:#fdecea}</style></head><body>"
            f"<h1>gaitfd batch</h1><p>{ok} of {len(rows)} trials ok · tracking RMSE: the paper's Table 3 "
            "measure; vertical GRF: RMSE vs the measured force, both feet, % body weight. Each trial's "
            f"report.html is in its folder.</p>{table(head, body, row_classes=['' if r['status'] == 'ok' else 'fail' for r in rows])}"
            f"<p>{e(str(out))}</p></body></html>\n")
    atomic_write_text(out / "batch.html", html)


def _client(workers: int | None, scheduler: str | None):
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError) as e:
            raise UserError(f"--scheduler {scheduler}", f"cannot connect ({e})",
                            "start a scheduler there or omit --scheduler") from None
    import dask

    n = workers or os.cpu_count() or 1
    # the workers' statistical profiler samples the task's stack every 10 ms, which costs a
    # Python-heavy trial (IK, figures) time; nobody reads it here
    with dask.config.set({"distributed.worker.profile.enabled": False}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None)
    return Client(cluster), cluster


def cmd_batch(args, rep) -> int:
    import logging

    from .results import prepare_out_dir

    logging.getLogger("distributed").setLevel(logging.ERROR)  # a lost worker is reported per trial

    trials = [Path(t) for t in args.trials]
    for t in trials:
        if not t.is_file():
            raise UserError(str(t), "not found", "give trial files (TOML)")
    out = Path(args.out)
    if not (args.resume and out.is_dir()):
        prepare_out_dir(out, args.force)
    out.mkdir(exist_ok=True)
    folders = _folders(trials, out)
    rows: dict[int, dict] = {}
    todo = []
    for i, (t, d) in enumerate(zip(trials, folders)):
        done = d / ROW_FILE
        row = json.loads(done.read_text()) if args.resume and done.is_file() else None
        if row is not None and row.get("status") == "ok" and row.get("file") == str(t):
            rows[i] = row
        else:
            todo.append(i)
    if len(rows):
        rep.info(f"--resume: {len(rows)} finished trial(s) kept, {len(todo)} to run")
    t0 = time.perf_counter()
    if todo:
        from dask.distributed import as_completed

        client, cluster = _client(args.workers, args.scheduler)
        try:
            futures = {client.submit(run_one, str(trials[i]), str(folders[i]), tuple(args.cases), args.step_ms,
                                     not args.no_figures, key=f"gaitfd-trial-{i}-{folders[i].name}", pure=False, retries=1): i
                       for i in todo}
            with rep.bar(f"batch: {len(todo)} trials", len(todo), "trials") as update:
                for n, fut in enumerate(as_completed(futures), start=1):
                    i = futures[fut]
                    rows[i] = fut.result()
                    update(n)
                    r = rows[i]
                    rep.info(f"  {r['trial']}: {r['status']}" + (f" ({r['message']})" if r["message"] else "")
                             + f", {r['wall_s']:.1f} s")
                    write_tables(out, [rows[k] for k in sorted(rows)])
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    ordered = [rows[k] for k in sorted(rows)]
    write_tables(out, ordered)
    bad = [r for r in ordered if r["status"] != "ok"]
    rep.info(f"batch: {len(ordered) - len(bad)} of {len(ordered)} trials ok in {time.perf_counter() - t0:.1f} s; "
             f"{out}/batch.html")
    return 0 if not bad else 3
