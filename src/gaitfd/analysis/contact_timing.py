"""When the model's feet touch the ground against when the plates say they do.

Along a motion (the captured one in kinematic replay, or a simulated one) each foot is *in contact*
where its normal force exceeds a threshold; the same threshold applied to the measured force gives
the plates' contacts (breaks and blips shorter than 20 ms removed: plates ring about a low
threshold). Heel strikes (rises) and toe-offs (falls) of the measured record are matched
to the nearest model event of the same kind; the report gives their timing errors (s, model minus
plates, so negative = early), the model events nothing measured matches, and the time the model is
in contact while its plate reads zero (and the reverse).
"""

from __future__ import annotations

import numpy as np

from ..contact.volumetric import contact_series
from ..io.trc import true_runs

FEET = ("r", "l")
THRESHOLD_BW = 0.02   # contact: normal force above this fraction of body weight
MATCH_S = 0.25        # a model event further than this from every measured one is unmatched
TOLERANCE_S = 0.02    # the target: every event within ±20 ms
EDGE_S = 0.005        # events this close outside the window count (a window starts at a heel strike)


def simulated_span(t: np.ndarray) -> tuple[float, float]:
    """The span (s) of a simulation on t whose events are scored: TOLERANCE_S in from each end (an
    event there has its other side outside the simulation: a window starts at a heel strike)."""
    a = float(t[0]) + TOLERANCE_S
    return a, max(a, float(t[-1]) - TOLERANCE_S)


def replay_normal_forces(model, feet, z: np.ndarray, zd: np.ndarray) -> np.ndarray:
    """(n, 2) N: the contact model's normal force per foot (r, l) along (z, zd) (n, 14)."""
    return contact_series(model, feet, z, zd)[:, :, 1]


def _edges(t: np.ndarray, on: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) of rises and falls of a boolean series, at the midpoint between samples."""
    d = np.diff(on.astype(np.int8))
    mid = 0.5 * (t[1:] + t[:-1])
    return mid[d > 0], mid[d < 0]


def _debounce(t: np.ndarray, on: np.ndarray, min_s: float = TOLERANCE_S) -> np.ndarray:
    """``on`` (n,) bool with breaks and blips shorter than ``min_s`` (s) removed: a plate's force
    that rings about the threshold at a toe-off (a 47.5 kg subject's 9 N) makes one event, not five."""
    on = on.copy()
    for value in (False, True):  # bridge short breaks first, then drop short blips
        for a, b in true_runs(on == value):
            if 0 < a and b < on.size and t[b] - t[a - 1] < min_s:
                on[a:b] = not value
    return on


def plate_strikes(t: np.ndarray, measured_fn: np.ndarray, bw: float, threshold_bw: float = THRESHOLD_BW) -> np.ndarray:
    """Times (s) of the heel strikes in one foot's measured normal force (n,) on t (n,) s: its rises
    through the contact threshold, debounced as :func:`contact_timing` does."""
    return _edges(t, _debounce(t, measured_fn > threshold_bw * bw))[0]


def _match(measured: np.ndarray, model: np.ndarray, window) -> tuple[list, int]:
    """Errors (s) model − measured for each measured event inside ``window`` (None: no model event
    within MATCH_S), and the number of model events inside it left unmatched."""
    errs, used = [], set()
    a, b = window[0] - EDGE_S, window[1] + EDGE_S
    for tm in measured[(measured >= a) & (measured <= b)]:
        if model.size:
            k = int(np.argmin(np.abs(model - tm)))
            if abs(model[k] - tm) <= MATCH_S and k not in used:
                used.add(k)
                errs.append(float(model[k] - tm))
                continue
        errs.append(None)
    inside = {k for k in range(model.size) if a <= model[k] <= b}
    return errs, len(inside - used)


def contact_timing(t: np.ndarray, model_fn: np.ndarray, measured_fn: np.ndarray, bw: float, window=None,
                   threshold_bw: float = THRESHOLD_BW, tolerance_s: float = TOLERANCE_S,
                   on_at_start: bool = False) -> dict:
    """Timing report (summary.json ``contact_timing``) of model normal forces (n, 2) against the
    measured ones (n, 2), both on t (n,) s, per foot; ``bw`` body weight (N). Events are counted
    inside ``window`` (s; default all of t): give t a margin around it so that an event at the
    window's edge is seen on both sides. ``on_at_start``: a model contact already on at t[0] is a
    heel strike at t[0] (it is at least that early), so that a sole landing before the margin
    reports its error instead of a missed event."""
    thr = threshold_bw * bw
    window = (t[0], t[-1]) if window is None else window
    inw = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    dt = np.diff(t, prepend=t[0])
    out = {"threshold_N": thr, "tolerance_s": tolerance_s}
    worst = 0.0
    ok = True
    for k, f in enumerate(FEET):
        on_m, on_s = _debounce(t, measured_fn[:, k] > thr), model_fn[:, k] > thr
        (hs_m, to_m), (hs_s, to_s) = _edges(t, on_m), _edges(t, on_s)
        if on_at_start and on_s[0] and t[0] < window[0] - EDGE_S:
            hs_s = np.r_[t[0], hs_s]
        hs, extra_hs = _match(hs_m, hs_s, window)
        to, extra_to = _match(to_m, to_s, window)
        errs = [e for e in hs + to if e is not None]
        missed = sum(e is None for e in hs + to)
        worst_f = max((abs(e) for e in errs), default=0.0)
        false_s = float(dt[inw & on_s & ~on_m].sum())
        missing_s = float(dt[inw & on_m & ~on_s].sum())
        out[f] = {"heel_strike_error_s": hs, "toe_off_error_s": to, "max_abs_error_s": worst_f,
                  "missed_events": missed, "extra_events": extra_hs + extra_to,
                  "contact_while_unloaded_s": false_s, "no_contact_while_loaded_s": missing_s}
        worst = max(worst, worst_f)
        ok &= worst_f <= tolerance_s + 1e-9 and missed == 0 and extra_hs + extra_to == 0  # 1e-9: edges on a grid
    out["max_abs_error_s"] = worst
    out["holds"] = bool(ok)
    return out


def timing_problems(report: dict) -> list[str]:
    """Why a :func:`contact_timing` report does not hold, one phrase per foot and kind (empty if it
    holds): events beyond the tolerance, measured events the model misses, model events the plates
    do not have."""
    tol, out = report.get("tolerance_s", TOLERANCE_S), []
    for f, side in zip(FEET, ("right", "left")):
        r = report.get(f) or {}
        for kind, key in (("heel strike", "heel_strike_error_s"), ("toe-off", "toe_off_error_s")):
            for e in r.get(key, []):
                if e is not None and abs(e) > tol + 1e-9:
                    out.append(f"{side} {kind} {1000 * abs(e):.0f} ms {'early' if e < 0 else 'late'}")
        if r.get("missed_events"):
            out.append(f"{side} foot: {r['missed_events']} measured contact event(s) with no model contact")
        if r.get("extra_events"):
            out.append(f"{side} foot: {r['extra_events']} contact event(s) the plates do not have "
                       f"({1000 * r.get('contact_while_unloaded_s', 0.0):.0f} ms in contact while its plate reads zero)")
    return out


MARGIN_S = 0.1  # the replay runs this far beyond the window on both sides (where data allow)


def replay_inputs(subject, t_force, measured: dict, window=None, h: float = 1e-3) -> tuple:
    """(t, z, zd, measured normal forces (n, 2), window) for :func:`contact_timing` along the
    captured motion (``subject.reference``, step h s) over ``window`` (default the subject's) with
    MARGIN_S either side where both the motion and the wrenches {foot: (m, 4)} at t_force are known
    (inside the forces' valid span: beyond it, e.g. once both feet share a plate, a foot's force
    is unknown, not zero, and its fall there is no toe-off)."""
    window = subject.window if window is None else window
    fv = subject.forces
    a = max(window[0] - MARGIN_S, float(t_force[0]), float(subject.time[0]), float(fv.valid_start_s))
    b = min(window[1] + MARGIN_S, float(t_force[-1]), float(subject.time[-1]), float(fv.valid_end_s))
    t = np.arange(a, b + 0.5 * h, h)
    t = t[t <= b]
    z, zd, _ = subject.reference(t)
    meas = np.column_stack([np.interp(t, t_force, measured[f][:, 1]) for f in FEET])
    return t, z, zd, meas, tuple(window)


def replayed_contact(model, feet, replay: tuple) -> tuple[np.ndarray, dict]:
    """(the soles' normal forces (n, 2) N, their :func:`contact_timing`) along a replay (the output
    of :func:`replay_inputs`): a sole already on the ground at the replay's start is a heel strike
    there, so a sole landing before the margin reports its error (the report and the feet
    calibration's replay check both count it so)."""
    t, z, zd, meas, window = replay
    fn = replay_normal_forces(model, feet, z, zd)
    return fn, contact_timing(t, fn, meas, model.total_mass * model.gravity, window, on_at_start=True)


def replay_timing(subject, feet, t_force, measured: dict, window=None, h: float = 1e-3) -> dict:
    """:func:`contact_timing` of the contact model along the captured motion (kinematic replay)
    against the plates (see :func:`replay_inputs`, :func:`replayed_contact`)."""
    return replayed_contact(subject.model, feet, replay_inputs(subject, t_force, measured, window, h))[1]
