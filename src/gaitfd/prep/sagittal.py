"""Projection of 3-D trial data onto the sagittal (x–y) plane.

Frame: OpenSim ground, x forward, y up, z to the subject's right (right-handed), so a sagittal
moment is the z component of a 3-D moment; positive mz turns +x towards +y (counter-clockwise
seen from the subject's right side, looking along −z).
"""

from __future__ import annotations

import numpy as np

from gaitfd.errors import UserError
from gaitfd.io.data import FootWrench, ForceData, MarkerData, check_one_level
from gaitfd.prep.events import contact_intervals

#: column order of a sagittal wrench
WRENCH_COLUMNS = ("fx", "fy", "px", "mz")


def project_markers(md: MarkerData) -> np.ndarray:
    """Sagittal marker positions: (n, nm, 2) array of x, y in m (z dropped; NaN kept)."""
    return np.array(md.xyz[:, :, :2], dtype=float, copy=True)


def sagittal_wrench(fw: FootWrench, ground_y: float) -> np.ndarray:
    """Sagittal ground reaction on one foot: (n, 4) columns fx, fy (N), px (m), mz (N·m).

    ``px`` is the x of the point of application, taken on the ground line y = ``ground_y``; ``mz``
    is the sagittal moment about C = (px, ground_y, pz). With the 3-D free moment T about the
    point P, M_C = T + (P − C) × F and P − C = (0, d, 0), d = py − ground_y, whose z component is

        mz = Tz − d·Fx

    (the x and y components, d·Fz and 0, are out of plane). When the point lies on the ground
    (d = 0, as in the OpenSim example data) mz is just Tz.
    """
    force = np.asarray(fw.force, dtype=float)
    point = np.asarray(fw.point, dtype=float)
    torque = np.asarray(fw.torque, dtype=float)
    d = point[:, 1] - float(ground_y)
    mz = torque[:, 2] - d * force[:, 0]
    return np.column_stack([force[:, 0], force[:, 1], point[:, 0], mz])


def ground_level(forces: ForceData, on_N: float = 20.0) -> float:
    """Height of the ground (m): median point-of-application y over the stance samples (fy ≥
    ``on_N``) of all feet (of all plates, before they are handed to the feet)."""
    ys = []
    for fw in (forces.feet.values() if forces.feet else forces.plates):
        fy = np.asarray(fw.force, dtype=float)[:, 1]
        py = np.asarray(fw.point, dtype=float)[:, 1]
        stance = np.isfinite(py) & (np.nan_to_num(fy, nan=-np.inf) >= on_N)
        ys.append(py[stance])
    ys = np.concatenate(ys) if ys else np.empty(0)
    if ys.size == 0:
        raise UserError(
            forces.source or "forces",
            f"no sample with a vertical force of at least {on_N:g} N on any foot",
            "check the force columns and their units (N)",
        )
    return float(np.median(ys))


def check_level_ground(forces: ForceData, on_N: float = 20.0, min_s: float = 0.05) -> None:
    """Refuse a trial whose loads act at different heights: each plate's (or, without plates, each
    foot's stance's) median point-of-application y over its contacts (``contact_intervals``, at
    least ``min_s`` s) must lie within ``LEVEL_TOL_M`` of the others'."""
    side = {"r": "right foot", "l": "left foot"}
    named = ([(f"force platform {k}", fw) for k, fw in enumerate(forces.plates)] if forces.plates
             else [(side.get(f, f), fw) for f, fw in forces.feet.items()])
    t = np.asarray(forces.time, dtype=float)
    heights = {}
    for name, fw in named:
        py = np.asarray(fw.point, dtype=float)[:, 1]
        for c in contact_intervals(t, np.asarray(fw.force, dtype=float)[:, 1], on_N, min_duration_s=min_s):
            y = py[(t >= c.start) & (t <= c.end)]
            label = name if forces.plates else f"{name} at {c.start:.2f} s"
            heights.setdefault(label, []).append(float(np.nanmedian(y)))
    check_one_level({k: float(np.median(v)) for k, v in heights.items()}, forces.source or "forces")
