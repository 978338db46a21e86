"""One call for a script: :func:`run_trial` runs the inverse stage and the chosen cases of a trial
(the same code path as ``gaitfd simulate``) and returns everything in memory, writing the results
folder too when asked."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from .inverse import InverseResult
from .simulate import CaseResult, Reference
from .subject import Subject


@dataclass(frozen=True)
class TrialRun:
    """The results of :func:`run_trial`: the subject (model and IK), the inverse stage, the tracked
    reference on the simulation grid, each case's result by number, the content of summary.json
    (per case ``rmse_m`` in m, ``joint_angle_rmse_deg``, GRF errors, …) and the folder written
    (None when none was asked for)."""

    subject: Subject
    inverse: InverseResult
    reference: Reference
    cases: dict[int, CaseResult]
    summary: dict
    out: Path | None = None

    def rmse_m(self, case: int) -> float:
        """The paper's Table 3 measure of one case (m)."""
        return float(self.summary["cases"][str(case)]["rmse_m"])


def _feet(feet, spec, subject):
    from .contact.foot import Feet, default_feet
    from .contact.feet_toml import read_feet_toml

    if isinstance(feet, Feet):
        return feet, "given"
    path = Path(feet) if feet is not None else spec.calibration_feet
    return (read_feet_toml(path), str(path)) if path else (default_feet(subject.model, ends=subject.sole_ends), "default")


def _weights(weights, spec):
    import numpy as np

    from .control.weights import read_weights_toml

    if weights is not None and not isinstance(weights, (str, os.PathLike)):
        return np.asarray(weights, float), "given"
    path = Path(weights) if weights is not None else spec.calibration_weights
    return (read_weights_toml(path), str(path)) if path else (None, "uniform")


def run_trial(path: str | os.PathLike | None = None, cases=(1, 2, 3), out: str | os.PathLike | None = None,
              *, feet=None, weights=None, step_ms: float = 1.0, case3_grf_weights=None,
              force: bool = False, quiet: bool = True, figures: bool = True) -> TrialRun:
    """Run a trial file (default: the shipped subject01 walk) through the inverse stage and the
    forward dynamic analysis of ``cases``; returns a :class:`TrialRun`.

    ``feet`` / ``weights``: a ``feet.toml`` / ``weights.toml`` path or the object itself; default
    the trial's ``[calibration]`` (else default soles / uniform weights). ``out``: also write the
    results folder exactly as ``gaitfd simulate --out`` does (``force`` to reuse a folder with
    files; ``figures=False`` skips the figures, report.html is still written). ``step_ms``:
    integration step (ms). Bad input raises :class:`gaitfd.errors.UserError`.
    """
    from . import pipeline
    from .errors import UserError
    from .inverse import run_inverse
    from .io.trial import default_trial_path, load_trial, load_trial_spec
    from .progress import Reporter
    from .results import prepare_out_dir
    from .subject import check_inputs, prepare_subject

    cases = sorted({int(c) for c in cases})
    if not cases or any(c not in (1, 2, 3) for c in cases):
        raise UserError("cases", f"{cases} is not a selection of 1, 2, 3", "e.g. cases=(1, 2)")
    out_path = prepare_out_dir(out, force) if out is not None else None
    trial = load_trial(load_trial_spec(Path(path) if path is not None else default_trial_path()))
    checked = check_inputs(trial)
    subject = prepare_subject(trial, checked)
    inv = run_inverse(subject)
    feet_obj, feet_src = _feet(feet, trial.spec, subject)
    w, w_src = _weights(weights, trial.spec)
    settings = {"cases": cases, "step_ms": step_ms, "feet": feet_src, "weights": w_src,
                "case3_grf_weights": list(case3_grf_weights or ()) or "derived",
                "gains": {"cp": 1e3, "cv": 2 * 1e3 ** 0.5, "kp": 1e3}, "trial_file": str(trial.spec.path)}
    rep = Reporter(quiet=quiet)
    ref, done, summary = pipeline.run_cases(rep, subject, inv, feet_obj, w, cases, step_ms,
                                            case3_grf_weights, settings)
    if out_path is not None:
        pipeline.write_results(out_path, subject, inv, feet_obj, w, ref, done, summary, figures=figures)
    return TrialRun(subject, inv, ref, done, summary, out_path)
