"""The automatic analysis window: a gait cycle in which every foot on the ground has measured force.

Force plates see only the steps that land on them, so the kinematics say when a foot is on the
ground: a foot is down while its heel or toe landmark is within ``above_m`` of that landmark's
stance height (its median over the frames where it moves slowly) and moves slowly (overground
frame). A time is
*measured* when every foot that is down there has force data showing it loaded, allowing
``start_edge_s`` at the start of a kinematic contact and ``end_edge_s`` at its end. Over 25
stances in 12 trials the kinematic contact started 0–85 ms before the plate read 20 N (a heel
marker set low on the shoe comes within reach of the ground early) and ended 0–50 ms *before*
the plate's toe-off. So a stance whose plate loads within ``STRIKE_S`` of its kinematic start is
measured from there, and a stance off the plates counts as unmeasured until ``PUSH_OFF_S`` after
its kinematic end: with a 50 ms allowance instead, a window started at a heel strike 50 ms before
the other foot, on no plate, left the ground by its kinematics; the plates weighed that subject
12 % light and inverse dynamics left a base residual of 28 % BW. A stance is off the plates when
no plate reads it up to ``end_edge_s`` and one marker frame before its kinematic end (at 60 Hz a
kinematic contact can end a frame after its plate's toe-off).

The window is the first complete gait cycle of either foot (heel strike → the same foot's next heel
strike, with a toe-off between) that is measured throughout; heel strikes are the plates' where a
plate saw them, else the kinematic ones. Without such a cycle it is the longest measured stretch
from one heel strike to a later one that holds at least one step (heel strikes of both feet), with
a warning; without that (one plate, say), the longest stretch of at least ``MIN_STRETCH_S`` in
which every foot that is down at all (no edge allowance) is measured: a single stance on a plate,
with a warning.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitfd.errors import UserError
from gaitfd.io.trc import true_runs

FEET = ("r", "l")
SIDE = {"r": "right", "l": "left"}
MIN_STRETCH_S = 0.3  # s: the shortest single-stance window the last fallback accepts
MIN_STEP_S = 0.2     # s: the shortest heel strike → heel strike that counts as a step (a walk's: 0.4–0.7)
PUSH_OFF_S = 0.05    # s: how long an unmeasured stance may go on pushing after its kinematic end
STRIKE_S = 0.1       # s: a plate loading this soon after a kinematic contact starts saw its strike


@dataclass(frozen=True)
class WindowChoice:
    """start_s, end_s; reason (one sentence); warning (or ""); heel_strikes per foot (s);
    longest: the longest fully measured stretch between two heel strikes (s, s), for tuning."""

    start_s: float
    end_s: float
    reason: str
    warning: str = ""
    heel_strikes: dict | None = None
    longest: tuple[float, float] | None = None


def foot_down(time: np.ndarray, points: list[np.ndarray], above_m: float = 0.025,
              slow_mps: float = 0.8, min_s: float = 0.08, bridge_s: float = 0.04) -> np.ndarray:
    """(n,) bool: the foot is on the ground. ``points``: its heel/toe landmarks (n, 2 or 3) m,
    overground frame; a point is down while it moves slowly and is within ``above_m`` of its
    stance height (its median height over the slow frames). Breaks shorter than ``bridge_s`` are
    bridged, runs shorter than ``min_s`` dropped unless the record's ends cut them (the last 78 ms
    of a stance at the start of the record count)."""
    down = np.zeros(time.size, bool)
    for p in points:
        y = p[:, 1]
        ok = np.isfinite(y) & np.isfinite(p[:, 0])
        if ok.sum() < 5:
            continue
        vx = np.full(time.size, np.inf)
        vx[ok] = np.abs(np.gradient(p[ok, 0], time[ok]))
        slow = ok & (vx < slow_mps)
        if not slow.any():
            continue
        stance = np.median(y[slow])
        down |= slow & (np.where(ok, y, np.inf) < stance + above_m)
    for a, b in true_runs(~down):
        if 0 < a and b < time.size and time[b] - time[a - 1] <= bridge_s:
            down[a:b] = True
    for a, b in true_runs(down):
        if 0 < a and b < time.size and time[b - 1] - time[a] < min_s:  # a run cut by the record stays
            down[a:b] = False
    return down


def _heel_strikes(time, down, force_hs, tol_s=0.08):
    """Kinematic contact onsets (not at the record's start), replaced by the plate's heel strike
    when one lies within ``tol_s``; plate heel strikes the kinematics missed are added."""
    out = []
    for a, _ in true_runs(down):
        if a == 0:
            continue
        t = float(time[a])
        near = [h for h in force_hs if abs(h - t) <= tol_s]
        out.append(min(near, key=lambda h: abs(h - t)) if near else t)
    for h in force_hs:
        if all(abs(h - t) > tol_s for t in out):
            out.append(float(h))
    return sorted(out)


def choose_window(time: np.ndarray, down: dict[str, np.ndarray], loaded: dict[str, np.ndarray],
                  known: np.ndarray, force_hs: dict[str, tuple[float, ...]],
                  t_lo: float, t_hi: float, start_edge_s: float = 0.05, end_edge_s: float = 0.02,
                  end_slack_s: float = 0.04,
                  where: str = "window") -> WindowChoice:
    """The window (see the module notes). ``time`` (n,) marker times s; ``down[foot]`` kinematic
    contact (n,); ``loaded[foot]`` the plates show the foot loaded (n,); ``known`` (n,) force data
    exist for every foot; ``force_hs`` the plates' heel strikes; [t_lo, t_hi] the span where both
    markers and forces exist."""
    outside = ~known | (time < t_lo) | (time > t_hi)
    bad = outside.copy()
    dt = float(np.median(np.diff(time))) if time.size > 1 else 0.01
    for f in FEET:
        for a, b in true_runs(down[f]):
            # a plate that read the stance until a frame before its kinematic end saw its toe-off
            seen = np.flatnonzero(loaded[f][a:b])
            off_plate = not seen.size or time[b - 1] - time[a + seen[-1]] > end_edge_s + dt
            end = time[b - 1] + (PUSH_OFF_S if off_plate else -end_edge_s)
            first = seen[time[a + seen] <= time[a] + STRIKE_S]
            start = max(time[a] + start_edge_s, time[a + first[0]] if first.size else -np.inf)
            core = (time >= start) & (time <= end)
            bad |= core & ~loaded[f]
    # a heel strike just past t_hi still closes a cycle (a foot landing on a plate its partner
    # stands on ends the forces there); the window then ends at t_hi
    hs = {f: [min(h, t_hi) for h in _heel_strikes(time, down[f], force_hs.get(f, ()))
              if t_lo <= h <= t_hi + end_slack_s] for f in FEET}

    def measured(a: float, b: float) -> bool:
        return not bad[(time >= a) & (time <= b - dt)].any()

    cycles = []
    for f in FEET:
        ends = [float(time[b - 1]) for _, b in true_runs(down[f])]
        for h0, h1 in zip(hs[f], hs[f][1:]):
            if any(h0 < e < h1 for e in ends) and measured(h0, h1):
                cycles.append((h0, h1, f))
    info = {f: [round(h, 4) for h in hs[f]] for f in FEET}
    strikes = sorted((h, f) for f in FEET for h in hs[f])
    best = None
    for i, (a, fa) in enumerate(strikes):
        for b, fb in strikes[i + 1:]:
            feet_seen = {fa} | {f for h, f in strikes if a < h <= b}
            if (len(feet_seen) == 2 and b - a >= MIN_STEP_S and measured(a, b)
                    and (best is None or b - a > best[1] - best[0])):
                best = (a, b)
    if cycles:
        h0, h1, f = min(cycles)
        return WindowChoice(h0, h1, f"the first complete {SIDE[f]} gait cycle (heel strike to heel "
                                    "strike) in which every foot on the ground has measured force", "", info,
                            best)
    if best is None:
        strict = outside.copy()
        for f in FEET:
            strict |= down[f] & ~loaded[f]
        runs = [(float(time[a]), float(time[b - 1])) for a, b in true_runs(~strict)]
        a, b = max(runs, key=lambda r: r[1] - r[0], default=(0.0, 0.0))
        if b - a < MIN_STRETCH_S:
            raise UserError(where, "no stretch of the trial from one heel strike to another holds a step "
                                   "with every foot on the ground measured by the force plates, and no "
                                   f"measured stance lasts {MIN_STRETCH_S:g} s "
                                   f"(heel strikes: right {info['r']}, left {info['l']})",
                            "set [window] start_s and end_s in the trial file, or use a trial with more plates")
        warn = (f"no stretch from one heel strike to another holds a step with every foot on the ground "
                f"measured; using the longest fully measured stretch, {a:.3f}–{b:.3f} s "
                "(not from heel strike to heel strike)")
        return WindowChoice(a, b, "the longest stretch in which every foot on the ground has measured force "
                                  "(no stretch between two heel strikes that holds a step is fully measured)",
                            warn, info, None)
    a, b = best
    warn = (f"no complete gait cycle has every foot on the ground measured; using the longest fully "
            f"measured stretch, {a:.3f}–{b:.3f} s (at least one step)")
    return WindowChoice(a, b, "the longest stretch between two heel strikes, holding at least one step, "
                              "in which every foot on the ground has measured force (no complete cycle "
                              "is fully measured)", warn, info, best)
