"""The mass check: the plates weigh the subject against the trial file's ``mass_kg``."""

from __future__ import annotations

import numpy as np

from ..errors import UserError
from ..model.segments import GRAVITY as G
from .prepare import PreparedForces


def mass_check(spec, forces: PreparedForces, window, notes: list[str], tolerance: float = 0.05,
               whole_steps=None) -> dict:
    """Mean total vertical plate force against the stated body weight, over ``whole_steps`` (s, s):
    the longest fully measured stretch between two heel strikes, over which the body's vertical
    momentum comes back, so the mean force is the weight. Without one (a single stance on one
    plate) the window's mean is reported and the stated mass kept. With no mass stated
    (``spec.mass_kg`` None) the plates' is the model's; without whole steps that is an error."""
    span = window if whole_steps is None else whole_steps
    sel = (forces.time >= span[0]) & (forces.time <= span[1])
    fy = sum(forces.column(f, "fy")[sel] for f in forces.feet)
    plate_kg = float(np.nanmean(fy) / G) if np.isfinite(fy).any() else float("nan")
    if spec.mass_kg is None:
        if whole_steps is None or not 20.0 <= plate_kg <= 300.0:
            raise UserError(f"{spec.path}: mass_kg", "missing, and the plates cannot weigh the subject "
                            + ("(no whole step is fully measured)" if whole_steps is None
                               else f"(they read {plate_kg:.1f} kg)"), "give the body mass in kg")
        notes.append(f"{spec.path.name}: no body mass given: the plates weigh the subject at {plate_kg:.1f} kg "
                     f"over {span[0]:.3f}–{span[1]:.3f} s, and the model takes it")
        return {"stated_kg": None, "plates_kg": round(plate_kg, 2), "difference_percent": None,
                "model_kg": round(plate_kg, 2), "span_s": [float(span[0]), float(span[1])]}
    diff = plate_kg / spec.mass_kg - 1.0
    out = {"stated_kg": spec.mass_kg, "plates_kg": round(plate_kg, 2), "difference_percent": round(100 * diff, 1),
           "model_kg": spec.mass_kg, "span_s": [float(span[0]), float(span[1])]}
    if whole_steps is None:
        out["note"] = "no whole step is fully measured: the plates' mean is not the weight; mass_kg kept"
    elif np.isfinite(diff) and abs(diff) > tolerance:
        out["model_kg"] = round(plate_kg, 2)
        notes.append(f"{spec.path.name}: mass_kg = {spec.mass_kg:g} kg but the plates weigh the subject at "
                     f"{plate_kg:.1f} kg over {span[0]:.3f}–{span[1]:.3f} s ({100 * diff:+.0f} %): the model "
                     "takes the plates' mass (check the stated mass)")
    return out
