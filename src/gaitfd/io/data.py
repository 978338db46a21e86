"""In-memory trial data, as the readers return it (SI units, OpenSim ground frame: x forward,
y up, z to the subject's right)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from gaitfd.errors import UserError


def marker_labels(names, where, duplicates_ok: bool = False) -> list[str]:
    """Marker labels without a subject prefix (Vicon Nexus writes ``Subject:LASI``).

    Labels with one common ``prefix:`` lose it; unprefixed labels (unlabelled ``*12`` markers) stay.
    Several subjects' prefixes are an error naming ``where``, as are duplicate labels (also after
    the prefix is dropped) unless ``duplicates_ok`` (see :func:`drop_duplicate_markers`).
    """
    names = [str(n).strip() for n in names]
    prefixes = sorted({n.rsplit(":", 1)[0] for n in names if ":" in n})
    if len(prefixes) > 1:
        raise UserError(where, f"the marker labels carry {len(prefixes)} subject prefixes "
                               f"({', '.join(p + ':' for p in prefixes[:4])}): gaitfd reads one subject",
                        "export the trial with one subject's markers")
    out = [n.rsplit(":", 1)[1] if ":" in n else n for n in names]
    dup = sorted({n for n in out if n and out.count(n) > 1})
    if dup and not duplicates_ok:
        why = " once the subject prefix is dropped" if prefixes else ""
        raise UserError(where, f"duplicate marker labels{why}: {', '.join(dup)}")
    return out


def drop_duplicate_markers(names: list[str], xyz: np.ndarray, where, descriptions=None):
    """(names, xyz, notes) with one trajectory per label: of the points sharing a label (old Vicon
    files label the medial knee and ankle markers like the lateral ones, told apart only by
    POINT:DESCRIPTIONS), the first of those captured in the most frames. ``xyz`` (n, nm, 3), NaN
    or (0, 0, 0) where missing; ``notes`` (label, message) per label, naming the points dropped."""
    groups: dict[str, list[int]] = {}
    for i, n in enumerate(names):
        groups.setdefault(n, []).append(i)
    desc = [str(d).strip() for d in descriptions] if descriptions is not None else []
    keep, notes = [], []
    for n, same in groups.items():
        if len(same) == 1:
            keep.append(same[0])
            continue
        frames = {k: int((np.isfinite(xyz[:, k, 0]) & np.any(xyz[:, k] != 0.0, axis=1)).sum()) for k in same}
        best = max(same, key=lambda k: frames[k])   # the first on a tie
        keep.append(best)
        what = {k: f"point {k + 1}" + (f" ({desc[k]!r})" if k < len(desc) and desc[k] else "") + f", {frames[k]} frames"
                for k in same}
        notes.append((n, f"{where}: {len(same)} points are labelled {n!r}; using {what[best]}, not "
                         + ", ".join(what[k] for k in same if k != best)))
    return [names[i] for i in keep], xyz[:, keep, :], notes


@dataclass(frozen=True)
class MarkerData:
    """Marker trajectories.

    time (n,) s; names (nm,); xyz (n, nm, 3) m, NaN where a marker is missing; rate_hz; source file;
    filled: (marker, message) for what the reader did to a marker (short gaps filled, a duplicate
    label's other points dropped), reported when the marker map uses that marker; stated: what the
    file says about its subject ("mass_kg", "height_m": a C3D's PROCESSING Bodymass and Height).
    """

    time: np.ndarray
    names: tuple[str, ...]
    xyz: np.ndarray
    rate_hz: float
    source: Path | None = None
    filled: tuple[tuple[str, str], ...] = ()
    stated: dict[str, float] = field(default_factory=dict)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def marker(self, name: str) -> np.ndarray:
        """(n, 3) trajectory of one marker, m."""
        return self.xyz[:, self.names.index(name), :]

    def mean(self, names) -> np.ndarray:
        """(n, 3) m the mean of those of the named markers the data have (each counted once), per
        frame over the ones captured; NaN where none is (or none is in the data)."""
        idx = [self.names.index(n) for n in dict.fromkeys(names) if n in self.names]
        if not idx:
            return np.full((self.xyz.shape[0], 3), np.nan)
        if len(idx) == 1:
            return self.xyz[:, idx[0], :]
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # frames where none of them is captured: NaN
            return np.nanmean(self.xyz[:, idx, :], axis=1)


@dataclass(frozen=True)
class FootWrench:
    """Measured ground reaction on one foot, in the ground frame.

    force (n, 3) N acting on the foot; point (n, 3) m (centre of pressure / point of application);
    torque (n, 3) N·m, the free moment about ``point``.
    """

    force: np.ndarray
    point: np.ndarray
    torque: np.ndarray


def turned_markers(md: MarkerData, R: np.ndarray) -> MarkerData:
    """The same markers with every position rotated: new = R @ old."""
    return replace(md, xyz=md.xyz @ R.T)


def turned_wrench(fw: FootWrench, R: np.ndarray) -> FootWrench:
    """The same wrench with its force, point and torque rotated: new = R @ old."""
    return FootWrench(force=fw.force @ R.T, point=fw.point @ R.T, torque=fw.torque @ R.T)


#: lab vectors (x, y, z) → OpenSim's frame (y up) for a lab whose up axis is the key: z up maps to
#: (x, z, −y), the rotation osimC3D's rotateData('x', -90) applies.
AXIS_MAPS = {
    "z": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
    "y": np.eye(3),
}


@dataclass(frozen=True)
class ForceData:
    """Ground reactions per foot: feet = {"r": FootWrench, "l": FootWrench}; time (n,) s.

    A C3D file read without a plate-to-foot assignment has no feet yet but its force plates:
    plates[k] the wrench on whatever stands on plate k, plate_corners[k] (4, 3) m its corners.
    vertical_axis: the lab's up axis a C3D file was read with ("z" or "y"), "z" for a .mot turned
    from a z-up lab, else None;
    notes: what the reader corrected (one line each, for the run's notes).
    """

    time: np.ndarray
    feet: dict[str, FootWrench] = field(default_factory=dict)
    rate_hz: float = 0.0
    source: Path | None = None
    plates: tuple[FootWrench, ...] = ()
    plate_corners: tuple[np.ndarray, ...] = ()
    vertical_axis: str | None = None
    notes: tuple[str, ...] = ()


def cop_on_surface(force: np.ndarray, moment: np.ndarray, centre: np.ndarray, unloaded_n: float):
    """(point, torque) (n, 3) of a wrench given as force and moment about the origin (n, 3): the
    centre of pressure on the horizontal surface through ``centre`` and the free (vertical) moment;
    where the vertical force is below ``unloaded_n``, ``centre`` and 0."""
    h = float(centre[1])
    fy = force[:, 1]
    loaded = np.abs(fy) >= unloaded_n
    safe = np.where(loaded, fy, 1.0)
    point = np.empty_like(force)
    point[:, 0] = (moment[:, 2] + h * force[:, 0]) / safe
    point[:, 1] = h
    point[:, 2] = (h * force[:, 2] - moment[:, 0]) / safe
    torque = np.zeros_like(force)
    torque[:, 1] = moment[:, 1] - (point[:, 2] * force[:, 0] - point[:, 0] * force[:, 2])
    point[~loaded] = centre
    torque[~loaded] = 0.0
    return point, torque


BASELINE_BAND_N = 5.0  # N: a plate's unloaded samples lie this close to its unloaded level
OFFSET_MAX_N = 150.0   # N: a quiet level further from zero is a load, unless the plate reads past zero by as much


def unloaded_baseline(fy: np.ndarray) -> float | None:
    """The vertical force (N) a plate reads while unloaded, when it is not zeroed: the level of its
    largest quiet cluster (1 N bins, at least 10 % of the samples within ``BASELINE_BAND_N``) when
    that is 3–150 N from zero, or further when the plate also reads more than 150 N of the other
    sign (a foot's reaction does not change sign: such a level is no one standing on the plate);
    None for a zeroed plate or one never unloaded."""
    fy = fy[np.isfinite(fy)]
    if fy.size < 10 or np.ptp(fy) < 1.0:
        return None
    counts, edges = np.histogram(fy, bins=min(5000, max(1, int(np.ptp(fy)))))
    level = 0.5 * (edges[np.argmax(counts)] + edges[np.argmax(counts) + 1])
    quiet = np.abs(fy - level) < BASELINE_BAND_N
    if quiet.mean() < 0.1:
        return None
    level = float(np.median(fy[quiet]))
    if 3.0 <= abs(level) <= OFFSET_MAX_N or (abs(level) > OFFSET_MAX_N and np.min(np.sign(level) * fy) < -OFFSET_MAX_N):
        return level
    return None


def without_unloaded_wrench(force: np.ndarray, moment: np.ndarray, baseline: float) -> tuple:
    """(force, moment) (n, 3) of a plate not zeroed, less their medians over the samples whose
    vertical force lies within ``BASELINE_BAND_N`` of its unloaded level ``baseline`` (N,
    :func:`unloaded_baseline`)."""
    quiet = np.abs(force[:, 1] - baseline) < BASELINE_BAND_N
    return force - np.median(force[quiet], axis=0), moment - np.median(moment[quiet], axis=0)


LEVEL_TOL_M = 0.025  # m: loaded surfaces further apart in height than this are not one level ground


def check_one_level(heights: dict[str, float], where) -> None:
    """Refuse ground reactions acting at different heights (m, up): stairs, a ramp, plates on a
    step. ``heights`` maps what bears the load ("force platform 2", "right foot") to its height."""
    if len(heights) < 2 or max(heights.values()) - min(heights.values()) <= LEVEL_TOL_M:
        return
    low = min(heights.values())
    listed = ", ".join(f"{k} at {(h - low) * 1000:.0f} mm" for k, h in heights.items())
    raise UserError(where, f"the ground reactions act at different heights ({listed} above the lowest): "
                    "stairs, a ramp or a step? gaitfd models one level ground",
                    "give a walk on level ground, or only the plates of one level in [forces] plates")
