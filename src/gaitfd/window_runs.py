"""One case on several windows, a window that is the start of another simulated only once.

The calibrations score each candidate on the analysis window and on the longest measured window;
on a treadmill trial both start at the same heel strike, so the shorter run is the first part of
the longer one. The integration is causal (the controller reads the reference at the current
time only) and the windows share their grid (``build_reference``), so that part *is* the shorter
run. Sharing it saves the shorter window's simulation (40 % of the calibrations' time on the
shipped trial).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .simulate import CaseResult, Reference, simulate_case


def starts(short: Reference, long: Reference, case: int) -> bool:
    """Is ``short`` the start of ``long`` for ``case``: the same grid and tracked references on
    short's samples? (Case 3 also tracks the reactions' rates, which end one-sided: a case-3
    window never is.)"""
    n = short.t.shape[0]
    keys = ("t", "z", "zd", "zdd") + (("y2", "y2d") if case == 3 else ())
    return n <= long.t.shape[0] and all(np.array_equal(getattr(short, k), getattr(long, k)[:n])
                                        for k in keys)


def cut(res: CaseResult, ref: Reference) -> CaseResult:
    """The run of a longer window cut to ``ref``'s (which it starts with): completed when the long
    run got past ref's end; else the long run itself (it stopped inside ``ref``). Wall time and
    work counters stay the shared run's."""
    tr, n = res.traj, ref.t.shape[0]
    past = tr.completed or tr.failure_time_s > ref.t[-1] + 0.5 * ref.h
    if not past or tr.t.shape[0] < n:
        return res
    traj = replace(tr, t=tr.t[:n], z=tr.z[:n], zd=tr.zd[:n], zdd=tr.zdd[:n],
                   newton_iterations=tr.newton_iterations[:n], completed=True, failure_reason=None,
                   failure_time_s=None, flag=0)
    return replace(res, traj=traj, u=res.u[:n], wrench=res.wrench[:n], y2=res.y2[:n])


def simulate_windows(model, refs: list[Reference], feet, case: int, weights=None, **kw) -> list[CaseResult]:
    """``simulate_case(model, ref, feet, case, weights, **kw)`` for each of ``refs``, in order; a
    window that starts another (:func:`starts`) gets the longer run, :func:`cut` to it."""
    out: list[CaseResult | None] = [None] * len(refs)
    runs: list[tuple[Reference, CaseResult]] = []
    for i in sorted(range(len(refs)), key=lambda k: -refs[k].t.shape[0]):
        ref = refs[i]
        long = next((res for r, res in runs if starts(ref, r, case)), None)
        if long is None:
            long = simulate_case(model, ref, feet, case, weights, **kw)
            runs.append((ref, long))
            out[i] = long
        else:
            out[i] = cut(long, ref)
    return out
