"""Measured trial data → sagittal, overground, ground-at-zero data for the model.

Frames: the prepared frame is the overground frame of :mod:`gaitfd.prep.treadmill` (x + v·t,
t0 = 0 = the trial's own time zero) shifted vertically so that the ground is y = 0. Markers and
forces are prepared with the same belt speed and ground level, so they stay consistent.

Swing: the measured wrench is noise near zero during swing, so fx, fy and mz are set to 0
wherever fy < ``off_N`` (10 N by default). The force therefore rises from 0 to ≥ ``off_N`` in one
sample at the start of a contact (and drops likewise at its end), a few ms before the event time,
which is the ``on_N`` (20 N) crossing. px is meaningless without force; there it is linearly
interpolated between the neighbouring contacts' CoPs so it has no NaN or jumps.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np
from scipy import interpolate

from gaitfd.errors import UserError
from gaitfd.io.data import ForceData, MarkerData
from gaitfd.prep.events import ContactInterval, GaitEvents, contact_intervals, contact_mask
from gaitfd.prep.sagittal import WRENCH_COLUMNS, ground_level, project_markers, sagittal_wrench
from gaitfd.prep.signal import lowpass
from gaitfd.prep.treadmill import estimate_belt_speed, to_overground

#: markers that stand still on the belt in mid-stance (OpenSim gait marker set)
DEFAULT_FOOT_MARKERS: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {"r": ("R.Heel", "R.Midfoot.Sup"), "l": ("L.Heel", "L.Midfoot.Sup")}
)


#: an "auto" belt speed below this (m/s) is an overground walk (stance feet drift a few cm/s)
OVERGROUND_MPS = 0.1
#: a pelvis travelling faster than this (``travel_speed``, m/s) walks overground: no belt is estimated
#: from the stance feet (a sprint's, rolling through 0.12 s stances, read as a belt at −0.6 m/s)
TRAVEL_MPS = 0.3


@dataclass(frozen=True)
class PreparedForces:
    """Sagittal ground reactions per foot, in the prepared frame (overground, ground at y = 0).

    time (n,) s; feet[foot] (n, 4) columns ``WRENCH_COLUMNS`` = fx, fy (N, on the foot),
    px (m, CoP on the ground), mz (N·m, about the CoP), zero in swing (see the module notes),
    NaN where the data are missing; contacts[foot] the contact intervals (s); belt_speed_mps
    (> 0: belt moving backwards); ground_y_m the ground height in the measured frame (m);
    valid_start_s / valid_end_s the longest span where every foot's data are finite;
    on_N / off_N the contact thresholds used.
    """

    time: np.ndarray
    feet: dict[str, np.ndarray]
    contacts: dict[str, tuple[ContactInterval, ...]]
    belt_speed_mps: float
    ground_y_m: float
    valid_start_s: float
    valid_end_s: float
    on_N: float = 20.0
    off_N: float = 10.0

    @property
    def events(self) -> GaitEvents:
        """Heel strikes and toe-offs per foot, from ``contacts``."""
        return GaitEvents.from_intervals(self.contacts)

    def column(self, foot: str, name: str) -> np.ndarray:
        """(n,) one column ("fx", "fy", "px" or "mz") of one foot."""
        return self.feet[foot][:, WRENCH_COLUMNS.index(name)]

    def at(self, time_dst: np.ndarray) -> PreparedForces:
        """The same forces linearly resampled onto ``time_dst`` (s, inside the record)."""
        time_dst = np.asarray(time_dst, dtype=float)
        feet = {f: resample(self.time, w, time_dst) for f, w in self.feet.items()}
        return replace(self, time=time_dst, feet=feet)


def resample(time_src: np.ndarray, values: np.ndarray, time_dst: np.ndarray) -> np.ndarray:
    """Linear interpolation of ``values`` (n, ...) from ``time_src`` (n,) onto ``time_dst`` (m,)
    s; ValueError outside [time_src[0], time_src[-1]]. Prepared forces are already zero in swing,
    so the result is too. There is no anti-aliasing: low-pass first when going to a much lower
    rate."""
    time_src = np.asarray(time_src, dtype=float)
    time_dst = np.asarray(time_dst, dtype=float)
    f = interpolate.interp1d(time_src, np.asarray(values, dtype=float), axis=0, kind="linear",
                             bounds_error=True, assume_sorted=True)
    return f(time_dst)


def lowpass_forces(forces: PreparedForces, cutoff_hz: float) -> PreparedForces:
    """The forces low-passed like the kinematics (zero-lag Butterworth, :func:`lowpass`), so that
    inverse dynamics and the consistent reactions see no impact content the motion cannot have
    (Kristianslund et al. 2012, J Biomech 45:666). Filtered per foot over the finite span: fx, fy,
    mz and the moment fy·px, whence px. The contacts stay the plates': where the recorded or the
    filtered fy is below ``off_N`` the foot is in swing (all zero, CoP held), so the filter's
    spread and ringing put no force in the air and move no heel strike or toe-off."""
    t = forces.time
    rate = (len(t) - 1) / (t[-1] - t[0])
    feet = {}
    for f, w in forces.feet.items():
        w = w.copy()
        ok = np.isfinite(w[:, 0]) & np.isfinite(w[:, 1])
        idx = np.flatnonzero(ok)
        if idx.size < 8:
            feet[f] = w
            continue
        a, b = idx[0], idx[-1] + 1
        seg = np.nan_to_num(w[a:b])
        cols = np.column_stack([seg[:, 0], seg[:, 1], seg[:, 1] * seg[:, 2], seg[:, 3]])
        fx, fy, m, mz = lowpass(cols, rate, cutoff_hz, axis=0).T
        swing = (fy < forces.off_N) | (seg[:, 1] < forces.off_N)
        px = np.where(swing, np.nan, m / np.where(swing, 1.0, fy))
        loaded = ~swing
        px = np.interp(t[a:b], t[a:b][loaded], px[loaded]) if loaded.any() else seg[:, 2]
        w[a:b] = np.column_stack([np.where(swing, 0.0, fx), np.where(swing, 0.0, fy), px,
                                  np.where(swing, 0.0, mz)])
        feet[f] = w
    return replace(forces, feet=feet)


def valid_range(forces: ForceData) -> tuple[float, float]:
    """(start, end) s of the longest run of samples where every foot's force is finite (the
    point and torque may be NaN in swing). UserError if there is none."""
    ok = np.ones(len(forces.time), dtype=bool)
    for fw in forces.feet.values():
        ok &= np.all(np.isfinite(np.asarray(fw.force, dtype=float)), axis=1)
    padded = np.concatenate([[False], ok, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    if edges.size == 0:
        raise UserError(forces.source or "forces", "no sample where every foot's ground reaction is known")
    starts, ends = edges[::2], edges[1::2]
    k = int(np.argmax(ends - starts))
    return float(forces.time[starts[k]]), float(forces.time[ends[k] - 1])


def _resolve_speed(speed, forces, markers, contacts, foot_markers) -> float:
    if isinstance(speed, str):
        if speed != "auto":
            raise UserError("treadmill.speed_mps", f"unknown value {speed!r}", 'use "auto", a number, or 0 for overground')
        if markers is None:
            raise UserError("treadmill.speed_mps", '"auto" needs the marker data', "give the speed in m/s")
        xs, masks = {}, {}
        for foot, names in foot_markers.items():
            if foot not in contacts:
                raise UserError("treadmill.speed_mps", f"foot {foot!r} has no force data", f"feet with forces: {sorted(contacts)}")
            missing = [n for n in names if n not in markers.names]
            if missing:
                raise UserError(markers.source or "markers", f"foot marker(s) {missing} not found",
                                "the belt-speed estimate needs heel/midfoot markers; or give [treadmill] speed_mps")
            xs[foot] = np.column_stack([markers.marker(n)[:, 0] for n in names])
            masks[foot] = contact_mask(contacts[foot], markers.time)
        return estimate_belt_speed(markers.time, xs, masks)
    try:
        value = float(speed)
    except (TypeError, ValueError):
        raise UserError("treadmill.speed_mps", f"not a number: {speed!r}", 'use "auto", a number, or 0') from None
    if not np.isfinite(value):
        raise UserError("treadmill.speed_mps", f"not a finite number: {speed!r}", 'use "auto", a number, or 0')
    return value


def prepare_forces(
    forces: ForceData,
    markers: MarkerData | None = None,
    speed: str | float = "auto",
    foot_markers: Mapping[str, Sequence[str]] = DEFAULT_FOOT_MARKERS,
    on_N: float = 20.0,
    off_N: float = 10.0,
    foot_x: Mapping[str, np.ndarray] | None = None,
    travel_mps: float | None = None,
) -> PreparedForces:
    """Sagittal, overground, ground-at-zero forces with contacts and belt speed.

    ``speed``: "auto" (overground when the pelvis travels, ``travel_mps`` above ``TRAVEL_MPS``;
    else estimated in mid-stance from ``foot_x[foot]`` (n, k) m, the x of the feet's heel/toe
    landmarks at the marker times, or else from the ``foot_markers`` of ``markers``), or the belt
    speed in m/s (0 for overground, then ``markers`` is not needed).
    """
    time = np.asarray(forces.time, dtype=float)
    ground_y = ground_level(forces, on_N)
    t_start, t_end = valid_range(forces)
    raw = {f: sagittal_wrench(fw, ground_y) for f, fw in forces.feet.items()}
    contacts = {f: tuple(contact_intervals(time, w[:, 1], on_N, off_N)) for f, w in raw.items()}
    if speed == "auto" and travel_mps is not None and travel_mps > TRAVEL_MPS:
        v = 0.0                     # the subject travels: overground
    elif speed == "auto" and foot_x is not None and markers is not None:
        for f in contacts:
            if f not in foot_x:
                raise UserError("treadmill.speed_mps", f"no heel/toe landmarks for foot {f!r}",
                                "add them to the marker map, or give [treadmill] speed_mps")
        masks = {f: contact_mask(contacts[f], markers.time) for f in contacts}
        v = estimate_belt_speed(markers.time, {f: foot_x[f] for f in contacts}, masks)
        if abs(v) < OVERGROUND_MPS:  # an overground walk: the stance foot stands still
            v = 0.0
    else:
        v = _resolve_speed(speed, forces, markers, contacts, foot_markers)
    feet = {}
    for f, w in raw.items():
        w = w.copy()
        known = np.isfinite(w[:, 1])
        swing = known & (np.where(known, w[:, 1], 0.0) < off_N)
        w[np.ix_(swing, [0, 1, 3])] = 0.0
        w[:, 2] = to_overground(time, w[:, 2], v)
        loaded = known & ~swing & np.isfinite(w[:, 2])
        if loaded.any():
            w[known, 2] = np.interp(time[known], time[loaded], w[loaded, 2])
        feet[f] = w
    return PreparedForces(time, feet, contacts, float(v), float(ground_y), t_start, t_end, on_N, off_N)


def prepare_markers(markers: MarkerData, speed: float, ground_y: float) -> tuple[np.ndarray, np.ndarray]:
    """(time (n,) s, xy (n, nm, 2) m): sagittal markers, overground (x + v·t) and y − ground_y.
    Use the belt speed and ground level of :func:`prepare_forces` (``belt_speed_mps``,
    ``ground_y_m``)."""
    time = np.asarray(markers.time, dtype=float)
    xy = project_markers(markers)
    xy[..., 0] = to_overground(time, xy[..., 0], float(speed))
    xy[..., 1] -= float(ground_y)
    return time, xy
