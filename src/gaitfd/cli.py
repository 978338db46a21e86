"""The ``gaitfd`` command line: one subcommand per stage, plus ``run`` for the whole pipeline.

Exit codes: 0 ok; 2 bad input or usage (one line naming the file or key); 3 a simulation failed
(partial results written) or an evaluation was lost (a Dask scheduler or every worker stopped
answering: the line says how to --resume); 130 interrupted; 1 anything else (a bug: please report it).
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import warnings

from . import __version__
from .errors import EvaluationLost, SimulationFailed, UserError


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


def _cases(text: str) -> list[int]:
    try:
        cases = sorted({int(c) for c in text.split(",") if c.strip()})
    except ValueError:
        raise argparse.ArgumentTypeError(f"--cases {text!r}: give case numbers like 1,2,3") from None
    if not cases or any(c not in (1, 2, 3) for c in cases):
        raise argparse.ArgumentTypeError(f"--cases {text!r}: cases are 1, 2 and 3")
    return cases


def _sim_args(p, files=True):
    p.add_argument("--cases", type=_cases, default=[1, 2, 3], help="cases to run, e.g. 1,2,3 (default all)")
    if files:
        p.add_argument("--feet", metavar="FILE", help="feet.toml (default: the trial's [calibration] feet)")
        p.add_argument("--weights", metavar="FILE", help="weights.toml for case 2 (default: the trial's)")
    p.add_argument("--step-ms", type=float, default=1.0, help="integration step in ms (default 1)")
    p.add_argument("--case1-outputs", choices=("joints", "pivots"), default="joints",
                   help="case 1's 11 outputs: the joint angles (default, the paper) or the coordinates "
                        "with the largest pivots of P = M^-1 B, re-chosen along the motion with hysteresis")
    if files:
        p.add_argument("--case3-weights", metavar="FILE",
                       help="case 3's 20 row weights ([case3], from 'gaitfd tune-weights --case 3'; "
                            "default: the trial's weights file if it has [case3], else derived)")
    p.add_argument("--case3-grf-weights", type=_grf_weights, default=None, metavar="N,T,M",
                   help="case 3's weights of the normal force, tangential force and moment rows, or 'paper' "
                        "for the paper's literal 1e-3,1e-2,1e-2 (default: derived from the rows' "
                        "magnitudes on the trial, see gaitfd.control.row_weights)")
    for name, default, what in (("trunk-deg", 15.0, "trunk angle off its reference by more than this (deg)"),
                                ("base-m", 0.15, "hip position off its reference by more than this (m)"),
                                ("force-bw", 3.0, "a foot's normal force above this (body weights)")):
        p.add_argument(f"--lost-{name}", type=_limit, default=default, metavar="X",
                       help=f"a case has lost the motion (stops, exit 3) with its {what}; default {default:g}, 'none': off")


def _positive_float(text: str, also: str = "") -> float:
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (v > 0 and v < math.inf):
        raise argparse.ArgumentTypeError(f"{text!r}: give a number > 0{also}")
    return v


def _limit(text: str):
    return None if text.strip().lower() == "none" else _positive_float(text, " or 'none'")


def _grf_weights(text: str):
    from .simulate import PAPER_GRF_WEIGHTS

    if text.strip().lower() == "paper":
        return PAPER_GRF_WEIGHTS
    if text.strip().lower() == "derived":
        return None
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give three numbers N,T,M, 'paper' or 'derived'") from None
    if len(v) != 3 or any(not (x >= 0) for x in v):
        raise argparse.ArgumentTypeError(f"{text!r}: give three numbers >= 0, or 'paper'")
    return v


def _int_at_least(minimum: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} must be at least {minimum}")
        return v
    return parse


_positive_int = _int_at_least(1)
_seed = _int_at_least(0)


def _opt_args(p, budgets=True):
    if budgets:
        p.add_argument("--generations", type=_positive_int, help="generations (default: the optimiser's budget)")
        p.add_argument("--popsize", type=_positive_int, help="population size (default: the optimiser's)")
    p.add_argument("--seed", type=_seed, default=0, help="random seed (default 0): same seed, same result")
    p.add_argument("--workers", type=_positive_int, default=None, help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", metavar="ADDR", help="a Dask scheduler address (tcp://host:port) to evaluate populations on")
    p.add_argument("--resume", action="store_true", help="continue from the checkpoint in --out")


def _feet_method(p):
    p.add_argument("--method", dest="feet_method", choices=("loop", "paper"), default="loop",
                   help="feet: 'paper' the paper's GA along the captured motion only; 'loop' (default) "
                        "then CMA-ES on simulated case-2 runs against the plates (soles, k_h, a_h, mu)")
    p.add_argument("--friction", choices=("viscous", "stick-slip"), default="viscous",
                   help="the feet's friction law: 'viscous' (default) the paper's; 'stick-slip' an elastic "
                        "bristle that holds a stance foot without creep (stiction_m 1 mm, see README)")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="gaitfd", description="Underactuated control-based forward dynamics of captured gait.")
    ap.add_argument("--version", action="version", version=f"gaitfd {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("inverse", help="IK, inverse dynamics and motion-consistent ground reactions")
    _trial_arg(p)
    _common(p)

    p = sub.add_parser("simulate", help="forward dynamic analysis: cases 1-3 (CTC + contact)")
    _trial_arg(p)
    _common(p)
    _sim_args(p)

    p = sub.add_parser("calibrate-feet", help="fit the soles: along the captured motion (GA), then in the loop (CMA-ES)")
    _trial_arg(p)
    _common(p)
    _opt_args(p)
    _feet_method(p)
    p.add_argument("--weights", metavar="FILE",
                   help="--method loop: the case-2 weights simulated (default: the trial's, else uniform)")

    p = sub.add_parser("tune-weights", help="tune the case-2 (or case-3) output weights (CMA-ES)")
    _trial_arg(p)
    _common(p)
    _opt_args(p)
    p.add_argument("--feet", metavar="FILE", help="feet.toml (default: the trial's [calibration] feet)")
    p.add_argument("--case", type=int, choices=(2, 3), default=2,
                   help="2: the 14 case-2 weights (default); 3: case 3's 20 weights (tracking and reactions)")
    p.add_argument("--weights", metavar="FILE",
                   help="case 3 only: the case-2 weights to start from and compare with (default: the trial's)")

    p = sub.add_parser("run", help="the whole pipeline: inverse, feet, weights, cases 1-3, report")
    _trial_arg(p)
    _common(p)
    _opt_args(p, budgets=False)
    p.add_argument("--budget", type=_positive_float, default=1.0, metavar="X",
                   help="every calibration's generations × X (at least 2 each; default 1): below 1 a "
                        "quicker, less converged run, e.g. 0.25 for a first look")
    _sim_args(p, files=False)
    _feet_method(p)

    p = sub.add_parser("report", help="rebuild figures and report.html from a results folder")
    p.add_argument("dir", metavar="DIR", help="a results folder written by simulate or run")
    _common(p, out=False)

    p = sub.add_parser("batch", help="many trials at once (one Dask task per trial): batch.csv, batch.html")
    p.add_argument("trials", nargs="+", metavar="TRIAL", help="trial files (TOML)")
    _common(p)
    _sim_args(p, files=False)
    p.add_argument("--workers", type=_positive_int, default=None, help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", metavar="ADDR", help="a Dask scheduler address (tcp://host:port) instead of local workers")
    p.add_argument("--resume", action="store_true", help="keep the trials already finished in --out, run the rest")
    p.add_argument("--no-figures", action="store_true", help="no per-trial figures (tables, summary.json, report.html still)")

    p = sub.add_parser("export-opensim", help="write an OpenSim model (.osim) and motions (.mot) of a results folder")
    p.add_argument("dir", metavar="DIR", help="a results folder written by simulate or run (writes DIR/opensim/)")
    _common(p, out=False)

    p = sub.add_parser("model", help="print the subject model's segment table")
    _trial_arg(p)
    _common(p, out=False)
    p.add_argument("--write", metavar="FILE", help="also write the model to a TOML file")
    return ap


def _pipeline(name, module="pipeline"):
    def run(args, rep):  # imported on use: `gaitfd --help` and usage errors stay fast
        import importlib

        return getattr(importlib.import_module(f"gaitfd.{module}"), name)(args, rep)
    return run


COMMANDS = {"inverse": _pipeline("cmd_inverse"), "simulate": _pipeline("cmd_simulate"),
            "report": _pipeline("cmd_report"), "model": _pipeline("cmd_model"),
            "calibrate-feet": _pipeline("cmd_calibrate_feet"), "tune-weights": _pipeline("cmd_tune_weights"),
            "run": _pipeline("cmd_run"), "export-opensim": _pipeline("cmd_export_opensim", "opensim_export"),
            "batch": _pipeline("cmd_batch", "batch")}


_sigint_seen = False


def _on_sigint(signum, frame):
    """SIGINT → KeyboardInterrupt (as Python's default), remembering that it came: a library may
    turn the KeyboardInterrupt into another error (an import interrupted in C code gives
    ``ImportError: initialization failed``, a class body ``RuntimeError: Error calling
    __set_name__``), and that is still an interruption, not a bug."""
    global _sigint_seen
    _sigint_seen = True
    raise KeyboardInterrupt


def _unraisable(hook_args, _default=sys.unraisablehook):
    """A KeyboardInterrupt raised where Python can only print it ("Exception ignored in" a weakref
    callback such as the import lock's, or a __del__) is delivered again 10 ms later, to the main
    code, instead of being printed and lost."""
    if isinstance(hook_args.exc_value, KeyboardInterrupt) and hasattr(signal, "setitimer"):
        try:
            signal.signal(signal.SIGALRM, _on_sigint)
            signal.setitimer(signal.ITIMER_REAL, 0.01)
            return
        except ValueError:  # not the main thread
            pass
    _default(hook_args)


def _interrupted(argv) -> int:
    sys.stderr.write("gaitfd: interrupted (files already written are complete; nothing is half-written)\n")
    if argv is None:
        # run as the command: exit now with the documented code. A plain return can end as a
        # death by SIGINT (exit -2) when the interrupt went through code run by PyRun_* during an
        # import (CPython then re-raises SIGINT at exit). Files are written atomically and the
        # temporary ones were removed while unwinding: nothing is left to clean up.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(130)
    return 130


def main(argv=None) -> int:
    global _sigint_seen
    _sigint_seen = False
    # Ctrl-C / SIGINT always interrupts cleanly, also when started in the background by a shell
    # that set SIGINT to "ignore" (a `kill -INT` would otherwise be lost).
    try:
        previous = signal.signal(signal.SIGINT, _on_sigint)
    except ValueError:  # not the main thread (called as a library): leave signals alone
        previous = None
    if argv is None:  # run as the command (a library caller keeps its own hooks)
        sys.unraisablehook = _unraisable
    debug = False
    try:
        args = build_parser().parse_args(argv)
        from .progress import Reporter

        rep = Reporter(quiet=getattr(args, "quiet", False))
        debug = getattr(args, "debug", False)
        if not debug:
            warnings.simplefilter("default")
            # Python's own resource hygiene (e.g. a file an import had open when SIGINT came): not the user's
            warnings.simplefilter("ignore", ResourceWarning)
            warnings.showwarning = lambda msg, *a, **k: rep.info(f"gaitfd: warning: {msg}")
        return COMMANDS[args.command](args, rep)
    except KeyboardInterrupt:
        return _interrupted(argv)
    except (UserError, EvaluationLost) as e:
        if _sigint_seen:
            return _interrupted(argv)
        if debug:
            raise
        sys.stderr.write(f"gaitfd: error: {e.line()}\n")
        return 3 if isinstance(e, EvaluationLost) else 2
    except SimulationFailed as e:
        if _sigint_seen:
            return _interrupted(argv)
        if debug:
            raise
        sys.stderr.write(f"gaitfd: simulation failed at t = {e.time_s:.3f} s: {e.reason} (partial results written)\n")
        return 3
    except Exception as e:  # a bug
        if _sigint_seen:  # a KeyboardInterrupt that a library turned into another error
            return _interrupted(argv)
        if debug:
            raise
        sys.stderr.write(f"gaitfd: internal error: {type(e).__name__}: {e} (run with --debug for the traceback; please report it)\n")
        return 1
    finally:
        if argv is None:  # run as the command: its work is over (or its one line printed), and a
            # Ctrl-C during the interpreter's shutdown must not kill it silently or print a traceback
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            if hasattr(signal, "setitimer"):  # nor a re-delivery still pending (_unraisable)
                signal.setitimer(signal.ITIMER_REAL, 0)
        elif previous is not None:
            signal.signal(signal.SIGINT, previous)


if __name__ == "__main__":
    sys.exit(main())
