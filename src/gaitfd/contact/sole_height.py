"""The soles from the walk itself (``soles_from_walk``): heel and toe points set where the plates say
the foot is flat on the ground, the toes the feet need (``toes_from_walk``; the toe itself:
``gaitfd.contact.toe``) and the heels' rounding.

The heel and toe points (the default sole's ends, the feet calibration's nominal line) come from
the static pose, where the foot stands flat on the floor. A static captured on another floor
level, shoes compressed differently, or a foot segment whose angle differs between the static and
the walk puts them millimetres to centimetres off the ground in the walk: the model's foot then
lands early or late and carries the wrong load. Here, per foot, the frames of the walk where the
plate carries at least ``LOAD_BW`` body weight and the foot turns slower than ``FLAT_RADPS`` are
foot-flat frames (at least ``MIN_FLAT_S`` of them: the slowest-turning loaded frames up to
``FLAT_MAX_RADPS`` make up the rest); in them the heel and the toe point must sit at the depth
that the contact law (Table 1) needs to carry the median load on a flat sole of the foot's length.
Each point is moved along the foot's ȳ axis by its median height error there (not to within
``ANKLE_CLEAR_M`` of the ankle).

The heel's rounding (``heels_from_strikes``): the heel point lies under the heel marker, at the back
of the calcaneus; a shoe's heel is rounded, so at a heel strike (foot dorsiflexed by u) the model's
heel end reaches the ground well before the shoe does (8–19 mm deep at the plates' first load on
the development corpus, 30–80 ms early). Per foot, at each measured heel strike with
u > STRIKE_MIN_RAD the heel end's depth d below the ground is read; if their median is
HEEL_MIN_DEPTH_M or more, the sole is raised by r(s) = 2d (1 − s/c)² over c = (4 − √8) d / sin u
from its heel end (s along x̄), the parabola that just touches the ground at that heel strike (its
lowest point, y_heel + s sin u + r(s), is 0), median over the strikes.
"""

from __future__ import annotations

import math

import numpy as np

from .foot import ContactParams, SoleEnds, heel_toe_line
from .toe import heel_toe_angle
from ..model.kinematics import frames, points_world
from ..model.segments import Model

LOAD_BW = 0.3       # a foot-flat frame: the foot's plate carries at least this (body weights) …
FLAT_RADPS = 0.5    # … and the foot turns slower than this (rad/s)
MIN_FLAT_S = 0.05   # at least this much foot-flat time (s): short of it, the loaded frames turning slowest …
FLAT_MAX_RADPS = 1.0  # … up to this (rad/s) make it up; short even then, the foot is left as the static pose made it
ANKLE_CLEAR_M = 0.02  # a heel or toe point moved to within this of the ankle (or above it) is no sole: not moved
EVENT_BW = 0.02                       # heel strikes and toe-offs: the plate's load crosses this (as contact_timing)
STRIKE_MIN_RAD = np.deg2rad(2.0)      # … with the sole line dorsiflexed more than this
HEEL_MIN_DEPTH_M = 0.003              # a heel this deep at its strikes (median) needs rounding
HEEL_RAISE_MAX_M = 0.03               # the heel end's rise is at most this (and half its depth below the ankle) …
HEEL_LENGTH_MAX = 0.3                 # … over at most this fraction of the sole
TOE_FRACTION = 0.35     # toe length / heel-to-metatarsal-heads length (toes ≈ 26 % of a foot)
TOE_MAX_M = 0.15        # … and at most this (m)
MIN_LIFT_M = 0.005      # a toe when the sole's end is this high at the measured toe-offs (median)
PUSH_OFF_RAD = math.radians(-20.0)   # a toe-off counts when the sole line is plantarflexed beyond


def _plate_edges(fy, bw: float, usable: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(rises, falls): the first frames above / at or below EVENT_BW body weights of a plate's
    vertical force fy (n,) N (heel strikes and toe-offs), among the ``usable`` frames (all)."""
    on = np.asarray(fy) > EVENT_BW * bw
    rises, falls = np.flatnonzero(~on[:-1] & on[1:]) + 1, np.flatnonzero(on[:-1] & ~on[1:]) + 1
    if usable is None:
        return rises, falls
    return rises[usable[rises]], falls[usable[falls]]


def flat_depth(load_n: float, length_m: float, params: ContactParams = ContactParams()) -> float:
    """Penetration (m) of a flat sole of ``length_m`` carrying ``load_n`` under the volumetric law
    f = k_h V^h (V = length × depth × 1 m)."""
    return float((load_n / params.k_h) ** (1.0 / params.h) / length_m)


def foot_flat(loaded: np.ndarray, omega: np.ndarray, n_min: int) -> np.ndarray:
    """(n,) bool: the foot-flat frames — loaded ones turning at |omega| < FLAT_RADPS (rad/s); when
    fewer than n_min, the n_min loaded ones turning slowest, if all under FLAT_MAX_RADPS (a foot that
    rolls through its stance, as btk's right foot at 0.48–1 rad/s, is no less flat for it); else none."""
    flat = loaded & (omega < FLAT_RADPS)
    if flat.sum() >= n_min:
        return flat
    idx = np.flatnonzero(loaded)
    slow = idx[np.argsort(omega[idx], kind="stable")[:n_min]]
    out = np.zeros_like(flat)
    if len(slow) == n_min and np.all(omega[slow] < FLAT_MAX_RADPS):
        out[slow] = True
    return out


def soles_from_stance(model: Model, time: np.ndarray, z: np.ndarray, fy: dict[str, np.ndarray],
                      params: ContactParams = ContactParams(), usable: np.ndarray | None = None) -> tuple[Model, dict]:
    """(model with heel and toe points moved, report {foot: {...}}). z (n, 14) the motion at time
    (n,) s; fy {foot: (n,) N} each foot's measured vertical force at those times; usable (n,) bool
    the frames to read (all)."""
    names = list(model.point_names)
    local = np.array(model.point_local)
    bw = model.total_mass * model.gravity
    report = {}
    for f in ("r", "l"):
        ih, it = names.index(f"{f}_heel"), names.index(f"{f}_toe")
        seg = model.feet[f]
        theta = np.array([frames(model, zi)[0][seg] for zi in z])
        loaded = (fy[f] > LOAD_BW * bw) & (True if usable is None else usable)
        flat = foot_flat(loaded, np.abs(np.gradient(theta, time)),
                         math.ceil(MIN_FLAT_S / float(np.median(np.diff(time))) - 1e-9))
        if not flat.any():
            report[f] = {"frames": 0, "moved": False,
                         "note": f"less than {MIN_FLAT_S} s loaded and turning under {FLAT_MAX_RADPS} rad/s: "
                                 "heel and toe from the static pose"}
            continue
        idx = [ih, it]
        y = np.array([points_world(model, zi, model.point_seg[idx], local[idx])[:, 1] for zi in z[flat]])
        depth = flat_depth(float(np.median(fy[f][flat])), float(local[it, 0] - local[ih, 0]), params)
        cos = np.cos(np.median(theta[flat]))
        shift = -(np.median(y, axis=0) + depth) / cos       # along ȳ, so the median height is −depth
        if max(local[ih, 1] + shift[0], local[it, 1] + shift[1]) > -ANKLE_CLEAR_M:
            report[f] = {"frames": int(flat.sum()), "moved": False,
                         "note": f"the foot-flat frames would move the heel {1000 * shift[0]:+.0f} mm and the toe "
                                 f"{1000 * shift[1]:+.0f} mm, to within {1000 * ANKLE_CLEAR_M:.0f} mm of the ankle: "
                                 "heel and toe from the static pose"}
            continue
        local[ih, 1] += shift[0]
        local[it, 1] += shift[1]
        report[f] = {"frames": int(flat.sum()), "moved": True, "depth_m": depth,
                     "heel_shift_m": float(shift[0]), "toe_shift_m": float(shift[1])}
    return model.replace(point_local=local), report


def toes_from_walk(model, time: np.ndarray, z: np.ndarray, fy: dict[str, np.ndarray],
                   usable: np.ndarray | None = None) -> tuple[dict, dict]:
    """({side: (toe_m, toe_ratio, toe_angle_rad)} or {} when the soles need no toes, report).

    time (n,) s, z (n, 14) the captured motion, fy {side: (n,) N} the measured vertical forces.
    The toe (``gaitfd.contact.toe``) is hinged at the model's toe point, on the heel → toe line of the default sole (which has no
    front curl when it has a toe). At each measured toe-off with the sole line
    plantarflexed beyond PUSH_OFF_RAD the hinge's height y_H is read; if their median over both
    feet is below MIN_LIFT_M the sole already reaches the ground as long as the plates are loaded
    (the toe landmark is the toe tip) and no toe is added. Otherwise each toe is TOE_FRACTION of the
    heel-to-hinge length L_f, or, where that is shorter, as long as a rigid toe (κ = 1) must be to
    touch the ground at the foot's measured toe-offs (median of y_H / |sin u|: a toe landmark well
    behind the metatarsal heads, as Codamotion's), at most TOE_MAX_M; κ (per foot, the median over
    its toe-offs, clipped to 0–1) makes the toe's tip touch the ground at the toe-off:
    y_H + L sin(κ u) = 0.
    """
    bw = model.total_mass * model.gravity
    events, hinges, heel_x = {}, {}, {}
    for side in ("r", "l"):
        seg = model.feet[side]
        heel, tip = heel_toe_line(model, side)
        heel_x[side] = heel[0]
        hinges[side] = np.array([tip[0], tip[1], heel_toe_angle(heel, tip)])
        hx, hy, beta = hinges[side][:3]
        falls = _plate_edges(fy[side], bw, usable)[1]
        rows = []
        for i in falls:
            th, o = frames(model, z[i])
            u = th[seg] + beta
            if u < PUSH_OFF_RAD:
                rows.append((float(o[seg, 1] + math.sin(th[seg]) * hx + math.cos(th[seg]) * hy), float(u)))
        events[side] = rows
    lifts = [y for rows in events.values() for y, _ in rows]
    report = {"toe_offs": {s: [{"hinge_height_m": y, "sole_angle_deg": math.degrees(u)} for y, u in r]
                           for s, r in events.items()}}
    if not lifts or float(np.median(lifts)) < MIN_LIFT_M:
        report["toes"] = False
        report["why"] = (f"the sole's end is {1000 * float(np.median(lifts)):.1f} mm above the ground at the "
                         f"measured toe-offs (median), under the {1000 * MIN_LIFT_M:.0f} mm that asks for a toe"
                         if lifts else "no measured push-off")
        return {}, report
    toes, ratios = {}, {}
    for side in ("r", "l"):
        rigid = [max(y, 0.0) / -math.sin(u) for y, u in events[side]]    # κ = 1 just touches
        length = min(max(TOE_FRACTION * float(hinges[side][0] - heel_x[side]),
                         float(np.median(rigid)) if rigid else 0.0), TOE_MAX_M)
        if not length > 0:
            continue
        ks = [float(np.clip(-math.asin(min(max(y, 0.0) / length, 1.0)) / u, 0.0, 1.0))
              for y, u in events[side]]
        ratios[side] = float(np.median(ks)) if ks else None
        toes[side] = length
    known = [k for k in ratios.values() if k is not None]
    out = {s: (toes[s], ratios[s] if ratios[s] is not None else float(np.median(known) if known else 1.0),
               float(hinges[s][2])) for s in toes}
    report["toes"] = True
    report.update({s: {"toe_m": v[0], "toe_ratio": v[1], "toe_angle_rad": v[2]} for s, v in out.items()})
    return out, report


def heels_from_strikes(model: Model, time: np.ndarray, z: np.ndarray, fy: dict[str, np.ndarray],
                       usable: np.ndarray | None = None) -> tuple[dict, dict]:
    """({side: (heel_raise_m, heel_length_m)} for the feet whose heel needs rounding, report); see
    the module. time (n,) s, z (n, 14) the captured motion, fy {side: (n,) N} measured vertical
    forces."""
    bw = model.total_mass * model.gravity
    out, report = {}, {}
    for f in ("r", "l"):
        seg = model.feet[f]
        heel, tip = heel_toe_line(model, f)
        beta = heel_toe_angle(heel, tip)
        strikes = []
        for i in _plate_edges(fy[f], bw, usable)[0]:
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


def soles_from_walk(model: Model, time: np.ndarray, z: np.ndarray, fy: dict[str, np.ndarray],
                    usable: np.ndarray | None = None) -> tuple[Model, dict, dict]:
    """Everything the walk says about the soles: (model with the heel and toe points moved
    (``soles_from_stance``), {side: ``SoleEnds``} (toes: ``toes_from_walk``,
    heels: ``heels_from_strikes``; only the feet that need either), report {"soles_from_stance",
    "toes", "heels"} for summary.json's inputs). usable (n,) bool: the frames to read (all; the
    pipeline passes those whose pelvis faces the walking direction: a planar model's IK of a
    walk turning round a circuit says nothing of its soles)."""
    model, soles = soles_from_stance(model, time, z, fy, usable=usable)
    toes, toe_report = toes_from_walk(model, time, z, fy, usable)
    heels, heel_report = heels_from_strikes(model, time, z, fy, usable)
    ends = {f: SoleEnds(*toes.get(f, (0.0, 1.0, 0.0)), *heels.get(f, (0.0, 0.0))) for f in ("r", "l")
            if f in toes or f in heels}
    return model, ends, {"soles_from_stance": soles, "toes": toe_report, "heels": heel_report}
