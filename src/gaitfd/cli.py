"""The ``gaitfd`` command line: one subcommand per stage, plus ``run`` for the whole pipeline.

Exit codes: 0 ok; 2 bad input or usage (one line naming the file or key); 3 a simulation failed
(partial results written); 130 interrupted; 1 anything else (a bug: please report it).
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
import warnings
from pathlib import Path

from . import __version__
from .errors import SimulationFailed, UserError


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # usage errors: one line, exit 2
        sys.stderr.write(f"gaitfd: error: {message} (see 'gaitfd {self.prog.split()[-1]} --help')\n"
                         if " " in self.prog else f"gaitfd: error: {message} (see 'gaitfd --help')\n")
        raise SystemExit(2)


def _trial_arg(p):
    p.add_argument("trial", nargs="?", default=None,
                   help="trial file (TOML); default: the trial shipped with gaitfd (subject01_walk)")


def _common(p, out=True):
    if out:
        p.add_argument("--out", required=True, metavar="DIR", help="results folder (created)")
        p.add_argument("--force", action="store_true", help="write into an existing results folder")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    p.add_argument("--quiet", action="store_true", help="no progress output")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="gaitfd", description="Underactuated control-based forward dynamics of captured gait.")
    ap.add_argument("--version", action="version", version=f"gaitfd {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("inverse", help="IK, inverse dynamics and motion-consistent ground reactions")
    _trial_arg(p)
    _common(p)

    p = sub.add_parser("model", help="print the subject model's segment table")
    _trial_arg(p)
    _common(p, out=False)
    p.add_argument("--write", metavar="FILE", help="also write the model to a TOML file")
    return ap


def _load(trial_arg):
    from .io.trial import default_trial_path, load_trial, load_trial_spec

    path = Path(trial_arg) if trial_arg else default_trial_path()
    return load_trial(load_trial_spec(path))


def _subject(args, rep):
    from .subject import prepare_subject

    with rep.stage("loading the trial"):
        trial = _load(args.trial)
    with rep.stage("model and inverse kinematics"):
        subject = prepare_subject(trial)
    return subject


def cmd_model(args, rep) -> int:
    from .model.io import format_model_table, write_model_toml

    subject = _subject(args, rep)
    print(format_model_table(subject.model))
    if args.write:
        write_model_toml(args.write, subject.model)
        rep.info(f"model written to {args.write}")
    return 0


def cmd_inverse(args, rep) -> int:
    from . import outputs
    from .inverse import run_inverse

    out = outputs.prepare_out_dir(args.out, args.force)
    subject = _subject(args, rep)
    with rep.stage("inverse dynamics and consistent ground reactions"):
        inv = run_inverse(subject)
    summary = outputs.inverse_summary(subject, inv)
    with rep.stage("writing results"):
        outputs.make_out_dir(out)
        from .model.io import write_model_toml

        outputs.write_ik(out / "ik.sto", subject)
        outputs.write_id(out / "id.sto", inv, subject.model)
        outputs.write_grf(out / "grf.sto", inv)
        write_model_toml(out / "model.toml", subject.model)
        outputs.inverse_figures(out, subject, inv)
        outputs.write_json(out / "summary.json", summary)
    _print_inverse_summary(rep, summary, out)
    return 0


def _print_inverse_summary(rep, s, out):
    ik, idd = s["ik"], s["inverse_dynamics"]
    lines = [
        f"trial {s['trial']}: window {s['window']['start_s']:.3f}–{s['window']['end_s']:.3f} s, "
        f"belt speed {s['belt_speed_mps']:.3f} m/s",
        f"IK: mean marker RMSE {100 * ik['mean_marker_rmse_m']:.2f} cm, landmarks {100 * ik['mean_landmark_rmse_m']:.2f} cm",
        "ID residuals (RMS, measured forces): "
        f"x {idd['residual_rms']['x_force_N']:.1f} N, y {idd['residual_rms']['y_force_N']:.1f} N, "
        f"trunk {idd['residual_rms']['trunk_moment_Nm']:.1f} N·m; after correction "
        f"max {max(idd['residual_after_correction_max_abs'].values()):.1e}",
        "peak moments (N·m): " + ", ".join(f"{k} {v:.0f}" for k, v in idd["joint_moment_peak_Nm"].items()
                                         if k[2:] in ("hip", "knee", "ankle")),
    ]
    ref = s.get("reference", {})
    if ref.get("id_vs_reference_window"):
        lines.append("vs OpenSim ID (r): " + ", ".join(f"{k} {v['r']:.2f}" for k, v in ref["id_vs_reference_window"].items()))
    lines.append(f"results in {out}/")
    for line in lines:
        rep.info(line)


COMMANDS = {"inverse": cmd_inverse, "model": cmd_model}


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from .progress import Reporter

    rep = Reporter(quiet=getattr(args, "quiet", False))
    debug = getattr(args, "debug", False)
    if not debug:
        warnings.simplefilter("default")
        warnings.showwarning = lambda msg, *a, **k: rep.info(f"gaitfd: warning: {msg}")
    try:
        return COMMANDS[args.command](args, rep)
    except UserError as e:
        if debug:
            raise
        sys.stderr.write(f"gaitfd: error: {e.line()}\n")
        return 2
    except SimulationFailed as e:
        if debug:
            raise
        sys.stderr.write(f"gaitfd: simulation failed at t = {e.time_s:.3f} s: {e.reason} (partial results written)\n")
        return 3
    except KeyboardInterrupt:
        sys.stderr.write("gaitfd: interrupted (files already written are complete; nothing is half-written)\n")
        return 130
    except Exception as e:  # a bug
        if debug:
            raise
        sys.stderr.write(f"gaitfd: internal error: {type(e).__name__}: {e} (run with --debug for the traceback; please report it)\n")
        return 1


if __name__ == "__main__":
    sys.exit(main())
