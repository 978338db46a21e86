"""The mass check: the plates weigh the subject against the trial file's ``mass_kg``; where no
whole step is measured, the body's own dynamics weigh it (:func:`weigh_by_dynamics`)."""

from __future__ import annotations

import numpy as np

from ..errors import UserError
from ..model.segments import GRAVITY as G
from .prepare import PreparedForces

#: a stated mass this far (fraction) off the dynamics' weighing is replaced by it (no whole step
#: measured; the dynamics weigh the corpus and benchmarks/extra trials within 6 % of the plates)
DYNAMICS_TOLERANCE = 0.10


def mass_check(spec, forces: PreparedForces, window, notes: list[str], tolerance: float = 0.05,
               whole_steps=None) -> dict:
    """Mean total vertical plate force against the stated body weight, over ``whole_steps`` (s, s):
    the longest fully measured stretch between two heel strikes, over which the body's vertical
    momentum comes back, so the mean force is the weight. Without one (a single stance on one
    plate) the window's mean is reported and the stated mass kept. With no mass stated
    (``spec.mass_kg`` None) the plates' is the model's; without whole steps ``model_kg`` is None:
    the caller weighs the subject by its dynamics over the (fully measured) window."""
    span = window if whole_steps is None else whole_steps
    sel = (forces.time >= span[0]) & (forces.time <= span[1])
    fy = sum(forces.column(f, "fy")[sel] for f in forces.feet)
    plate_kg = float(np.nanmean(fy) / G) if np.isfinite(fy).any() else float("nan")
    if spec.mass_kg is None:
        if whole_steps is None:
            return {"stated_kg": None, "plates_kg": None, "difference_percent": None, "model_kg": None,
                    "span_s": [float(span[0]), float(span[1])], "whole_steps": False,
                    "note": "no whole step is fully measured"}
        if not 20.0 <= plate_kg <= 300.0:
            raise UserError(f"{spec.path}: mass_kg", f"missing, and the plates cannot weigh the subject "
                            f"(they read {plate_kg:.1f} kg)", "give the body mass in kg")
        notes.append(f"{spec.path.name}: no body mass given: the plates weigh the subject at {plate_kg:.1f} kg "
                     f"over {span[0]:.3f}–{span[1]:.3f} s, and the model takes it")
        return {"stated_kg": None, "plates_kg": round(plate_kg, 2), "difference_percent": None,
                "model_kg": round(plate_kg, 2), "span_s": [float(span[0]), float(span[1])], "whole_steps": True}
    diff = plate_kg / spec.mass_kg - 1.0
    out = {"stated_kg": spec.mass_kg, "plates_kg": round(plate_kg, 2), "difference_percent": round(100 * diff, 1),
           "model_kg": spec.mass_kg, "span_s": [float(span[0]), float(span[1])],
           "whole_steps": whole_steps is not None}
    if whole_steps is None:
        out["note"] = "no whole step is fully measured: the plates' mean is not the weight; mass_kg kept"
    elif np.isfinite(diff) and abs(diff) > tolerance:
        out["model_kg"] = round(plate_kg, 2)
        notes.append(f"{spec.path.name}: mass_kg = {spec.mass_kg:g} kg but the plates weigh the subject at "
                     f"{plate_kg:.1f} kg over {span[0]:.3f}–{span[1]:.3f} s ({100 * diff:+.0f} %): the model "
                     "takes the plates' mass (check the stated mass)")
    return out


def weigh_by_dynamics(t, com_y, t_force, fy, span, cutoff_hz: float) -> tuple[float, float]:
    """Body mass (kg) and the fit's RMS residual (% of that body weight) from Newton's law on the
    vertical, F_y(t) = m (g + ÿ_com(t)), in least squares over ``span`` (s, s), where every foot
    on the ground is measured: ``com_y`` (n,) m the centre of mass's height at times ``t`` (s;
    from the low-passed coordinates: it does not depend on the mass), ``fy`` the total vertical
    ground reaction (N) at ``t_force`` (s), low-passed here at the kinematics' ``cutoff_hz``."""
    from .signal import lowpass

    t, t_force = np.asarray(t, float), np.asarray(t_force, float)
    rate = 1.0 / float(np.median(np.diff(t_force)))
    f = np.nan_to_num(np.asarray(fy, float))
    if cutoff_hz < rate / 2:
        f = lowpass(f, rate, cutoff_hz)
    acc = np.gradient(np.gradient(np.asarray(com_y, float), t), t)
    sel = (t >= span[0]) & (t <= span[1]) & np.isfinite(acc)
    if sel.sum() < 3:
        return float("nan"), float("nan")
    g_eff, f_t = G + acc[sel], np.interp(t[sel], t_force, f)
    m = float(np.dot(f_t, g_eff) / np.dot(g_eff, g_eff))
    return m, float(100 * np.sqrt(np.mean((f_t - m * g_eff) ** 2)) / (m * G))


def dynamics_check(report: dict, kg: float, residual_percent_bw: float, spec, window, notes: list[str],
                   tolerance: float = DYNAMICS_TOLERANCE) -> dict:
    """The mass check's ``report`` with the dynamics' weighing (:func:`weigh_by_dynamics`, ``kg``)
    beside the plates'; where no whole step is measured it decides the model's mass: the dynamics'
    when none is stated, or when the stated one is more than ``tolerance`` off it (a warning in
    ``notes`` either way)."""
    out = {**report, "dynamics_kg": round(kg, 2), "dynamics_residual_percent_bw": round(residual_percent_bw, 1)}
    if report.get("whole_steps", True):
        return out
    stated = report.get("stated_kg")
    plausible = 20.0 <= kg <= 300.0
    how = (f"F = m (g + a) of the centre of mass over the window {window[0]:.3f}–{window[1]:.3f} s weighs the "
           f"subject at {kg:.1f} kg (residual {residual_percent_bw:.1f} % BW)")
    if stated is None:
        if not plausible:
            raise UserError(f"{spec.path}: mass_kg", f"missing; no whole step is fully measured and the "
                            f"body's dynamics over the window weigh {kg:.1f} kg", "give the body mass in kg")
        notes.append(f"{spec.path.name}: no body mass given and no whole step measured: {how}, and the model takes it")
        return {**out, "model_kg": round(kg, 2)}
    if plausible and abs(kg / stated - 1.0) > tolerance:
        notes.append(f"{spec.path.name}: mass_kg = {stated:g} kg but {how} ({100 * (kg / stated - 1):+.0f} %): "
                     "the model takes that mass (check the stated mass)")
        return {**out, "model_kg": round(kg, 2),
                "note": "no whole step is fully measured: the dynamics' weighing replaces mass_kg"}
    return out
