"""The soles' height from the walk itself: heel and toe points set where the plates say the foot is
flat on the ground.

The heel and toe points (the default sole's ends, the feet calibration's nominal line) come from
the static pose, where the foot stands flat on the floor. A static captured on another floor
level, shoes compressed differently, or a foot segment whose angle differs between the static and
the walk puts them millimetres to centimetres off the ground in the walk: the model's foot then
lands early or late and carries the wrong load. Here, per foot, the frames of the walk where the
plate carries at least ``LOAD_BW`` body weight and the foot turns slower than ``FLAT_RADPS`` are
foot-flat frames; in them the heel and the toe point must sit at the depth that the contact law
(Table 1) needs to carry the median load on a flat sole of the foot's length. Each point is moved
along the foot's ȳ axis by its median height error there.

The heel's rounding (``heels_from_strikes``): the heel point lies under the heel marker, at the back
of the calcaneus; a shoe's heel is rounded, so at a heel strike (foot dorsiflexed by u) the model's
heel end reaches the ground well before the shoe does (8–19 mm deep at the plates' first load on
the development corpus, 30–80 ms early). Per foot, at each measured heel strike with u > STRIKE_MIN_RAD
the heel end's depth d below the ground is read; if their median is HEEL_MIN_DEPTH_M or more, the sole is raised by r(s) = 2d (1 − s/c)² over
c = (4 − √8) d / sin u from its heel end (s along x̄), the parabola that just touches the ground at
that heel strike (its lowest point, y_heel + s sin u + r(s), is 0), median over the strikes.
"""

from __future__ import annotations

import numpy as np

from .foot import ContactParams, SoleEnds
from .toe import toes_from_walk
from ..model.kinematics import frames, points_world
from ..model.segments import Model

LOAD_BW = 0.3       # a foot-flat frame: the foot's plate carries at least this (body weights) …
FLAT_RADPS = 0.5    # … and the foot turns slower than this (rad/s)
MIN_FLAT_S = 0.05   # less foot-flat time than this (s): that foot is left as the static pose made it
STRIKE_LOAD_BW = 0.02                 # a heel strike: the plate's load rises through this (as contact_timing)
STRIKE_MIN_RAD = np.deg2rad(2.0)      # … with the sole line dorsiflexed more than this
HEEL_MIN_DEPTH_M = 0.003              # a heel this deep at its strikes (median) needs rounding
HEEL_RAISE_MAX_M = 0.03               # the heel end's rise is at most this (and half its depth below the ankle) …
HEEL_LENGTH_MAX = 0.3                 # … over at most this fraction of the sole


def flat_depth(load_n: float, length_m: float, params: ContactParams = ContactParams()) -> float:
    """Penetration (m) of a flat sole of ``length_m`` carrying ``load_n`` under the volumetric law
    f = k_h V^h (V = length × depth × 1 m)."""
    return float((load_n / params.k_h) ** (1.0 / params.h) / length_m)


def soles_from_stance(model: Model, time: np.ndarray, z: np.ndarray, fy: dict[str, np.ndarray],
                      params: ContactParams = ContactParams()) -> tuple[Model, dict]:
    """(model with heel and toe points moved, report {foot: {...}}). z (n, 14) the motion at time
    (n,) s; fy {foot: (n,) N} each foot's measured vertical force at those times."""
    names = list(model.point_names)
    local = np.array(model.point_local)
    bw = model.total_mass * model.gravity
    report = {}
    for f in ("r", "l"):
        ih, it = names.index(f"{f}_heel"), names.index(f"{f}_toe")
        seg = model.feet[f]
        theta = np.array([frames(model, zi)[0][seg] for zi in z])
        flat = (fy[f] > LOAD_BW * bw) & (np.abs(np.gradient(theta, time)) < FLAT_RADPS)
        if flat.sum() * float(np.median(np.diff(time))) < MIN_FLAT_S:
            report[f] = {"frames": int(flat.sum()), "moved": False,
                         "note": f"less than {MIN_FLAT_S} s foot-flat: heel and toe from the static pose"}
            continue
        idx = [ih, it]
        y = np.array([points_world(model, zi, model.point_seg[idx], local[idx])[:, 1] for zi in z[flat]])
        depth = flat_depth(float(np.median(fy[f][flat])), float(local[it, 0] - local[ih, 0]), params)
        cos = np.cos(np.median(theta[flat]))
        shift = -(np.median(y, axis=0) + depth) / cos       # along ȳ, so the median height is −depth
        local[ih, 1] += shift[0]
        local[it, 1] += shift[1]
        report[f] = {"frames": int(flat.sum()), "moved": True, "depth_m": depth,
                     "heel_shift_m": float(shift[0]), "toe_shift_m": float(shift[1])}
    return model.replace(point_local=local), report


def heels_from_strikes(model: Model, time: np.ndarray, z: np.ndarray, fy: dict[str, np.ndarray]) -> tuple[dict, dict]:
    """({side: (heel_raise_m, heel_length_m)} for the feet whose heel needs rounding, report); see
    the module. time (n,) s, z (n, 14) the captured motion, fy {side: (n,) N} measured vertical
    forces."""
    names = list(model.point_names)
    bw = model.total_mass * model.gravity
    out, report = {}, {}
    for f in ("r", "l"):
        seg = model.feet[f]
        heel = model.point_local[names.index(f"{f}_heel")]
        tip = model.point_local[names.index(f"{f}_toe")]
        beta = np.arctan2(tip[1] - heel[1], tip[0] - heel[0])
        on = np.asarray(fy[f]) > STRIKE_LOAD_BW * bw
        strikes = []
        for i in np.flatnonzero(~on[:-1] & on[1:]) + 1:
            theta, origin = frames(model, z[i])
            u = theta[seg] + beta
            y = points_world(model, z[i], np.array([seg]), heel[None])[0, 1]
            strikes.append({"time_s": float(time[i]), "sole_angle_deg": float(np.rad2deg(u)), "heel_height_m": float(y)})
        deep = [(max(0.0, -s["heel_height_m"]), np.deg2rad(s["sole_angle_deg"])) for s in strikes
                if np.deg2rad(s["sole_angle_deg"]) > STRIKE_MIN_RAD]
        report[f] = {"strikes": strikes}
        if deep and np.median([d for d, _ in deep]) >= HEEL_MIN_DEPTH_M:
            d = np.array([(d, u) for d, u in deep if d > 0])
            raise_m = float(min(np.median(2.0 * d[:, 0]), HEEL_RAISE_MAX_M, -0.5 * heel[1]))
            length = float(min(np.median((4.0 - np.sqrt(8.0)) * d[:, 0] / np.sin(d[:, 1])),
                               HEEL_LENGTH_MAX * (tip[0] - heel[0])))
            out[f] = (raise_m, length)
            report[f].update(heel_raise_m=raise_m, heel_length_m=length)
    return out, report


def soles_from_walk(model: Model, time: np.ndarray, z: np.ndarray, fy: dict[str, np.ndarray]) -> tuple[Model, dict, dict]:
    """Everything the walk says about the soles: (model with the heel and toe points moved
    (``soles_from_stance``), {side: ``SoleEnds``} (toes: ``gaitfd.contact.toe.toes_from_walk``,
    heels: ``heels_from_strikes``; only the feet that need either), report {"soles_from_stance",
    "toes", "heels"} for summary.json's inputs)."""
    model, soles = soles_from_stance(model, time, z, fy)
    toes, toe_report = toes_from_walk(model, time, z, fy)
    heels, heel_report = heels_from_strikes(model, time, z, fy)
    ends = {f: SoleEnds(*toes.get(f, (0.0, 1.0, 0.0)), *heels.get(f, (0.0, 0.0))) for f in ("r", "l")
            if f in toes or f in heels}
    return model, ends, {"soles_from_stance": soles, "toes": toe_report, "heels": heel_report}
