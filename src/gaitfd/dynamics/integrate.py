"""Implicit single-step trapezoidal rule with the accelerations as primary unknowns.

    z = zₙ + h żₙ + h²/4 (z̈ₙ + z̈),      ż = żₙ + h/2 (z̈ₙ + z̈)

and Newton–Raphson on the dynamic residual r(z̈) = M z̈ − Q − Q_contact − B u at (t, z, ż).
The tangent ∂r/∂z̈ ≈ M + h/2 C + h²/4 K is taken by finite differences of r w.r.t. z̈, kept as
D = tangent − M and *reused* across iterations and steps while Newton converges fast (refreshed
when the residual norm contracts by less than ``slow_ratio`` per iteration, or a line search
fails); if the residual also writes M into ``ws[1]``, the M-part is refreshed every step for free.
Each Newton step is followed by a backtracking line search on ‖r‖₂.

The residual plugs in as a first-class numba function (typed by its signature, so the compiled
integrator is cached on disk and shared by every residual with the same argument types):

    @njit(cache=True)
    def residual_fn(t, z, zd, zdd, params, ws, out_r): ...   # writes out_r (ndof,), N / N·m

- ``t`` s; ``z``, ``zd``, ``zdd`` (ndof,) the trapezoid-consistent state at t (read only);
- ``params``: a tuple of anything numba can type (model arrays, gains, reference tables) — inputs;
- ``ws``: a tuple of scratch/output arrays. ``ws[0]`` is ``status`` (float64, ≥ 2 entries): the
  integrator zeroes status[0] before every call, the residual sets status[0] = code > 0 (and
  status[1] = a value) to flag a failure of the accepted state (e.g. a contact force above a bound);
  ``ws[1]`` (ndof, ndof) optional: the residual may write ∂r/∂z̈ at fixed (z, ż) — i.e. M — there
  (leave it zero otherwise). ``ws[2:]`` are the residual's own.
- the residual must be a pure function of (t, z, zd, zdd, params): it is evaluated at trial points.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, typeof, types

from ..errors import SimulationFailed
from ..model.segments import Model
from .linalg import _lu_factor, _lu_solve, _norm2, _norm_inf
from .residuals import residual_workspace
from .trajectory import Trajectory

# result codes of the kernels
OK, NO_CONVERGENCE, NON_FINITE, FELL, FLAGGED = 0, 1, 2, 3, 4
# option vector (float64) indices
_O_MAXIT, _O_RTOL, _O_ATOL, _O_SLOW, _O_FDEPS, _O_LSMAX, _O_FALLC, _O_FALLH, _O_EXTRAP = range(9)
# integrator info vector indices
(_I_TVALID, _I_TH, _I_MASS, _I_NREFRESH, _I_NEVAL, _I_NBACK, _I_TAGE) = range(7)


# ----------------------------------------------------------------------------- the Newton step

@njit(cache=True)
def _eval(fn, params, ws, t, h, zn, zdn, zddn, zdd, z, zd, r, info):
    """r = residual at the trapezoid state implied by the accelerations zdd."""
    c2 = 0.5 * h
    c1 = 0.5 * h * c2
    for i in range(zn.shape[0]):
        s = zddn[i] + zdd[i]
        z[i] = zn[i] + h * zdn[i] + c1 * s
        zd[i] = zdn[i] + c2 * s
    ws[0][0] = 0.0
    fn(t, z, zd, zdd, params, ws, r)
    info[_I_NEVAL] += 1.0


@njit(cache=True)
def _factor_tangent(ws, iws, info):
    """LU ← M (ws[1], if the residual provides it) + D; returns False if singular."""
    D, LU, piv = iws[6], iws[7], iws[8]
    M = ws[1]
    use_m = info[_I_MASS] > 0.0
    n = D.shape[0]
    for i in range(n):
        for j in range(n):
            LU[i, j] = D[i, j] + (M[i, j] if use_m else 0.0)
    return _lu_factor(LU, piv)


@njit(cache=True)
def _refresh_tangent(fn, params, ws, iws, opts, info, t, h, zn, zdn, zddn, zdd, z, zd, r):
    """D ← (finite-difference ∂r/∂z̈ at zdd) − M; re-evaluates r (and ws) at zdd on exit."""
    r_try, zdd_try = iws[1], iws[3]
    D, LU = iws[6], iws[7]
    n = zdd.shape[0]
    _eval(fn, params, ws, t, h, zn, zdn, zddn, zdd, z, zd, r, info)
    M = ws[1]
    mass_given = False
    for i in range(n):
        for j in range(n):
            LU[i, j] = M[i, j]
            if M[i, j] != 0.0:
                mass_given = True
    info[_I_MASS] = 1.0 if mass_given else 0.0
    for j in range(n):
        zdd_try[j] = zdd[j]
    for j in range(n):
        eps = opts[_O_FDEPS] * (1.0 + abs(zdd[j]))
        zdd_try[j] = zdd[j] + eps
        _eval(fn, params, ws, t, h, zn, zdn, zddn, zdd_try, z, zd, r_try, info)
        zdd_try[j] = zdd[j]
        for i in range(n):
            D[i, j] = (r_try[i] - r[i]) / eps - (LU[i, j] if mass_given else 0.0)
    _eval(fn, params, ws, t, h, zn, zdn, zddn, zdd, z, zd, r, info)
    info[_I_TVALID] = 1.0
    info[_I_TH] = h
    info[_I_NREFRESH] += 1.0
    info[_I_TAGE] = 0.0
    return _factor_tangent(ws, iws, info)


@njit(cache=True)
def _step(fn, params, ws, iws, opts, info, t, h, zn, zdn, zddn, zdd, z, zd):
    """Solve one trapezoidal step for zdd (in: predictor, out: solution; z, zd consistent on exit).
    Returns (code, newton iterations)."""
    r, r_try, dx, zdd_try = iws[0], iws[1], iws[2], iws[3]
    LU, piv = iws[7], iws[8]
    n = zdd.shape[0]
    maxit = int(opts[_O_MAXIT])
    rtol, atol, slow = opts[_O_RTOL], opts[_O_ATOL], opts[_O_SLOW]
    lsmax = int(opts[_O_LSMAX])

    _eval(fn, params, ws, t, h, zn, zdn, zddn, zdd, z, zd, r, info)
    nr = _norm2(r)
    if not np.isfinite(nr):
        return NON_FINITE, 0
    fresh = False
    if info[_I_TVALID] == 0.0 or info[_I_TH] != h:
        if not _refresh_tangent(fn, params, ws, iws, opts, info, t, h, zn, zdn, zddn, zdd, z, zd, r):
            return NON_FINITE, 0
        fresh = True
    elif info[_I_MASS] > 0.0:
        if not _factor_tangent(ws, iws, info):
            return NON_FINITE, 0
    info[_I_TAGE] += 1.0
    it = 0
    while True:
        _lu_solve(LU, piv, r, dx)
        for i in range(n):
            dx[i] = -dx[i]
        if _norm_inf(r) <= rtol and _norm_inf(dx) <= atol:
            return OK, it
        if it >= maxit:
            return NO_CONVERGENCE, it
        if not np.isfinite(_norm_inf(dx)):
            return NON_FINITE, it
        # backtracking line search on ‖r‖₂ (Armijo-like sufficient decrease)
        lam = 1.0
        accepted = False
        nrt = 0.0
        for _ in range(lsmax + 1):
            for i in range(n):
                zdd_try[i] = zdd[i] + lam * dx[i]
            _eval(fn, params, ws, t, h, zn, zdn, zddn, zdd_try, z, zd, r_try, info)
            nrt = _norm2(r_try)
            if nrt <= (1.0 - 1e-4 * lam) * nr:
                accepted = True
                break
            lam *= 0.5
            info[_I_NBACK] += 1.0
        if not accepted and not fresh:
            # stale tangent: refresh at the current iterate and retry this iteration
            if not _refresh_tangent(fn, params, ws, iws, opts, info, t, h, zn, zdn, zddn, zdd,
                                    z, zd, r):
                return NON_FINITE, it
            fresh = True
            it += 1
            continue
        if not np.isfinite(nrt):
            return NON_FINITE, it
        ratio = nrt / nr if nr > 0.0 else 0.0
        for i in range(n):
            zdd[i] = zdd_try[i]
            r[i] = r_try[i]
        nr = nrt
        it += 1
        fresh = False
        if ratio > slow and _norm_inf(r) > rtol:
            if not _refresh_tangent(fn, params, ws, iws, opts, info, t, h, zn, zdn, zddn, zdd,
                                    z, zd, r):
                return NON_FINITE, it
            fresh = True


def _run_py(fn, params, ws, iws, opts, info, t0, h, i0, i1, init, T, Z, ZD, ZDD, ITERS):
    """Integrate rows i0 → i1 of (T, Z, ZD, ZDD) (row i0 given; T[i] = t0 + i h). With init, first
    solve ZDD[i0] consistent with (Z[i0], ZD[i0]). Returns (code, row where it stopped)."""
    zn, zdn, zddn, zdd, z, zd = iws[9], iws[10], iws[11], iws[12], iws[4], iws[5]
    n = zn.shape[0]
    fallc = int(opts[_O_FALLC])
    fallh = opts[_O_FALLH]
    extrap = opts[_O_EXTRAP] > 0.0
    for j in range(n):
        zn[j] = Z[i0, j]
        zdn[j] = ZD[i0, j]
        zddn[j] = 0.0
    if init:
        for j in range(n):
            zdd[j] = ZDD[i0, j]
        code, it = _step(fn, params, ws, iws, opts, info, t0 + i0 * h, 0.0, zn, zdn, zddn, zdd,
                         z, zd)
        if code != OK:
            return code, i0
        for j in range(n):
            ZDD[i0, j] = zdd[j]
        if ws[0][0] > 0.0:
            return FLAGGED, i0
    for i in range(i0, i1):
        t = t0 + (i + 1) * h
        for j in range(n):
            zn[j] = Z[i, j]
            zdn[j] = ZD[i, j]
            zddn[j] = ZDD[i, j]
            if extrap and i > 0:
                zdd[j] = 2.0 * ZDD[i, j] - ZDD[i - 1, j]
            else:
                zdd[j] = ZDD[i, j]
        code, it = _step(fn, params, ws, iws, opts, info, t, h, zn, zdn, zddn, zdd, z, zd)
        ITERS[i + 1] = it
        if code != OK:
            return code, i + 1
        finite = True
        for j in range(n):
            Z[i + 1, j] = z[j]
            ZD[i + 1, j] = zd[j]
            ZDD[i + 1, j] = zdd[j]
            if not (np.isfinite(z[j]) and np.isfinite(zd[j]) and np.isfinite(zdd[j])):
                finite = False
        T[i + 1] = t
        if not finite:
            return NON_FINITE, i + 1
        if ws[0][0] > 0.0:
            return FLAGGED, i + 1
        if fallc >= 0 and z[fallc] < fallh:
            return FELL, i + 1
    return OK, i1


_STEPPERS: dict = {}


def residual_signature(params, ws):
    """The numba signature a residual is called with for these params and ws (z, zd, zdd, out_r:
    C-contiguous float64 (ndof,)). The integrator takes the residual as a first-class function of
    this type, so its compiled kernel depends on the argument *types* only and is disk-cached."""
    a1 = types.float64[::1]
    return types.void(types.float64, a1, a1, a1, typeof(params), typeof(ws), a1)


def _stepper(params, ws, iws):
    """The compiled integrator kernel for these argument types (compiled once, cached on disk)."""
    tp, tw, ti = typeof(params), typeof(ws), typeof(iws)
    key = (tp, tw, ti)
    run = _STEPPERS.get(key)
    if run is None:
        a1, a2 = types.float64[::1], types.float64[:, ::1]
        fsig = types.FunctionType(residual_signature(params, ws))
        sig = types.UniTuple(types.int64, 2)(
            fsig, tp, tw, ti, a1, a1, types.float64, types.float64, types.int64, types.int64,
            types.boolean, a1, a2, a2, a2, types.int64[::1])
        run = njit(sig, cache=True)(_run_py)
        _STEPPERS[key] = run
    return run


def integrator_workspace(ndof: int) -> tuple:
    """(r, r_try, dx, zdd_try, z, zd, D, LU, piv, zn, zdn, zddn, zdd): the integrator's scratch."""
    v = [np.zeros(ndof) for _ in range(6)]
    return (*v, np.zeros((ndof, ndof)), np.zeros((ndof, ndof)), np.zeros(ndof, np.int64),
            np.zeros(ndof), np.zeros(ndof), np.zeros(ndof), np.zeros(ndof))


# ----------------------------------------------------------------------------- Python API

def integrate(model: Model, residual_fn, params, z0, zd0, t0: float, t1: float, h: float = 1e-3, *,
              ws=None, zdd0=None, fall_height: float | None = 0.4, fall_coord: int = 1,
              max_iterations: int = 20, r_tol: float | None = None, a_tol: float = 1e-5,
              slow_ratio: float = 0.3, fd_eps: float = 1e-6, max_backtracks: int = 10,
              extrapolate: bool = True, status_messages: dict | None = None,
              raise_on_failure: bool = True, progress=None, chunk_steps: int = 200) -> Trajectory:
    """Integrate M z̈ = Q + … (as given by ``residual_fn``) from (z0, zd0) at t0 to t1 with step h (s).

    h is adjusted down so that it divides t1 − t0 evenly. ``ws``: the residual's workspace
    (default ``gaitfd.dynamics.residuals.residual_workspace``). ``zdd0``: initial accelerations
    (default: solved from the residual, consistent with z0, zd0). Failure detection: Newton not
    converged in ``max_iterations``, non-finite values, a fall (z[fall_coord] < fall_height m; None
    disables), or the residual flagging status[0] = code (message from ``status_messages[code]``, if given).
    Newton converges when ‖r‖∞ ≤ r_tol (default 1e-6 body weights, N) and the Newton correction
    ‖Δz̈‖∞ ≤ a_tol (m/s², rad/s²). The Newton predictor is z̈ extrapolated linearly from the last
    two steps (``extrapolate``; else z̈ₙ). ``progress(t)``, optional, is called every
    ``chunk_steps`` steps.
    On failure raises :class:`~gaitfd.errors.SimulationFailed` (time, reason, partial=the
    Trajectory so far) — or returns that partial Trajectory when ``raise_on_failure`` is False.
    """
    nd = model.ndof
    if not hasattr(residual_fn, "py_func"):
        raise TypeError("residual_fn: must be a numba @njit function "
                        "(t, z, zd, zdd, params, ws, out_r) -> None")
    z0 = _vec(z0, nd, "z0")
    zd0 = _vec(zd0, nd, "zd0")
    if not (h > 0 and t1 > t0):
        raise ValueError(f"need h > 0 and t1 > t0 (got h={h}, t0={t0}, t1={t1})")
    nsteps = max(1, int(math.ceil((t1 - t0) / h - 1e-9)))
    h = (t1 - t0) / nsteps
    if ws is None:
        ws = residual_workspace(model)
    if not (isinstance(ws, tuple) and len(ws) >= 2 and ws[0].ndim == 1 and ws[0].size >= 2
            and ws[1].shape == (nd, nd)):
        raise ValueError("ws: must be a tuple (status (≥2,), mass (ndof, ndof), …)")
    if r_tol is None:
        r_tol = 1e-6 * model.total_mass * model.gravity
    opts = np.zeros(9)
    opts[_O_MAXIT], opts[_O_RTOL], opts[_O_ATOL] = max_iterations, r_tol, a_tol
    opts[_O_SLOW], opts[_O_FDEPS], opts[_O_LSMAX] = slow_ratio, fd_eps, max_backtracks
    opts[_O_FALLC] = -1 if fall_height is None else fall_coord
    opts[_O_FALLH] = -np.inf if fall_height is None else fall_height
    opts[_O_EXTRAP] = 1.0 if extrapolate else 0.0
    info = np.zeros(8)
    iws = integrator_workspace(nd)
    T = t0 + h * np.arange(nsteps + 1)
    Z = np.zeros((nsteps + 1, nd))
    ZD = np.zeros_like(Z)
    ZDD = np.zeros_like(Z)
    ITERS = np.zeros(nsteps + 1, np.int64)
    Z[0], ZD[0] = z0, zd0
    init = zdd0 is None
    if not init:
        ZDD[0] = _vec(zdd0, nd, "zdd0")
    run = _stepper(params, ws, iws)
    i = 0
    code = OK
    while i < nsteps:
        i1 = min(nsteps, i + int(chunk_steps))
        code, stop = run(residual_fn, params, ws, iws, opts, info, float(t0), float(h), i, i1,
                         init, T, Z, ZD, ZDD, ITERS)
        init = False
        if code != OK:
            break
        i = i1
        if progress is not None:
            progress(float(T[i]))
    if code == OK:
        return _traj(T, Z, ZD, ZDD, ITERS, nsteps + 1, True, None, None, info, h)
    # rows kept: up to the stopping row if its state was accepted (fall / flag), else before it
    keep = stop + 1 if code in (FELL, FLAGGED) else stop
    t_fail = float(t0 + stop * h)
    if code == NO_CONVERGENCE:
        reason = f"Newton did not converge in {max_iterations} iterations"
    elif code == NON_FINITE:
        reason = "non-finite values (the solution diverged)"
    elif code == FELL:
        reason = (f"fell: {model.coord_names[fall_coord]} = {Z[stop, fall_coord]:.3f} m "
                  f"< {fall_height} m")
    else:
        c = int(ws[0][0])
        msg = (status_messages or {}).get(c, f"residual flagged status {c}")
        reason = f"{msg} (value {ws[0][1]:.6g})"
    traj = _traj(T, Z, ZD, ZDD, ITERS, max(keep, 1), False, reason, t_fail, info, h,
                 int(ws[0][0]) if code == FLAGGED else 0)
    if raise_on_failure:
        raise SimulationFailed(t_fail, reason, partial=traj)
    return traj


def _traj(T, Z, ZD, ZDD, ITERS, n, completed, reason, t_fail, info, h, flag=0) -> Trajectory:
    return Trajectory(T[:n].copy(), Z[:n].copy(), ZD[:n].copy(), ZDD[:n].copy(), ITERS[:n].copy(),
                      completed, reason, t_fail, int(info[_I_NREFRESH]), int(info[_I_NEVAL]),
                      int(info[_I_NBACK]), h, flag)


def _vec(a, n, name):
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{name}: shape {a.shape}, expected ({n},)")
    return a
