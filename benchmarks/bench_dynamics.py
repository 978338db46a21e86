"""Speed of the dynamics kernels and of the implicit trapezoidal integrator (one core).

Prints µs per evaluation of M, Q, M+Q, the contact forces, the residual, one Newton iteration
(residual + LU solve), one finite-difference tangent refresh, one whole 1 ms step, Newton
iterations per step, and the real-time factor of a 1.2 s run of the generic human standing and
swaying on its feet under a joint PD controller (after JIT warm-up; best of several repeats).

    .venv/bin/python benchmarks/bench_dynamics.py [--repeats N]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from numba import njit

from gaitfd.dynamics.integrate import integrate
from gaitfd.dynamics.linalg import _lu_factor, _lu_solve, _norm2
from gaitfd.dynamics.residuals import contact_workspace, pd_params, pd_residual, residual_workspace
from gaitfd.dynamics.matrix_r import _bias_forces, _mass_bias, _mass_matrix, dynamics_workspace
from gaitfd.model.human import generic_human, standing_state
from gaitfd.model.kinematics import model_points

try:
    from gaitfd.contact.foot import default_feet
    from gaitfd.contact.friction import friction_state
    from gaitfd.contact.volumetric import _add_contact_forces
    from gaitfd.dynamics.residuals import contact_pd_params, contact_pd_residual
    HAVE_CONTACT = True
except ImportError as exc:  # the contact package is not there yet
    HAVE_CONTACT = False
    CONTACT_ERROR = str(exc)


@njit
def _loop_m(n, parent, joint, mass, com, inertia, z, dws, M):
    for _ in range(n):
        z[3] += 1e-9
        _mass_matrix(parent, joint, mass, com, inertia, z, dws, M)


@njit
def _loop_q(n, parent, joint, mass, com, inertia, z, zd, g, dws, Q):
    for _ in range(n):
        z[3] += 1e-9
        _bias_forces(parent, joint, mass, com, inertia, z, zd, g, dws, Q)


@njit
def _loop_mq(n, parent, joint, mass, com, inertia, z, zd, g, dws, M, Q):
    for _ in range(n):
        z[3] += 1e-9
        _mass_bias(parent, joint, mass, com, inertia, z, zd, g, dws, M, Q)


@njit
def _loop_contact(n, parent, dws, seg, poly, toe, hinge, cpar, fs, Q, W):
    s = 0.0
    for _ in range(n):
        dws[1][3, 1] += 1e-12
        _add_contact_forces(parent, dws[0], dws[1], dws[2], dws[3], seg, poly, toe, hinge, cpar, fs,
                            Q, W)
        s += W[0, 1]
    return s


@njit
def _loop_residual(fn, n, params, ws, z, zd, zdd, r):
    for _ in range(n):
        z[3] += 1e-9
        fn(0.0, z, zd, zdd, params, ws, r)


@njit
def _loop_newton(fn, n, params, ws, z, zd, zdd, r, LU, piv, dx):
    s = 0.0
    for _ in range(n):
        z[3] += 1e-9
        fn(0.0, z, zd, zdd, params, ws, r)
        _lu_solve(LU, piv, r, dx)
        s += _norm2(r) + _norm2(dx)
    return s


@njit
def _loop_lu(n, A, LU, piv):
    for _ in range(n):
        LU[:, :] = A
        _lu_factor(LU, piv)


def best_us(f, n, repeats):
    f(1)
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        f(n)
        best = min(best, time.perf_counter() - t0)
    return best / n * 1e6


def leaning_stance(model, lean_rad):
    z = np.zeros(model.ndof)
    z[2] = -lean_rad
    z[model.coord("r_ankle")] = z[model.coord("l_ankle")] = lean_rad
    z[1] = -model_points(model, z)[:, 1].min()
    return z


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    except (AttributeError, OSError):
        pass
    R = args.repeats
    model = generic_human()
    arrs = (model.parent, model.joint, model.mass, model.com, model.inertia)
    g = model.gravity
    nd = model.ndof
    rng = np.random.default_rng(0)
    z = standing_state(model) + rng.normal(0, 0.1, nd)
    zd = rng.normal(0, 0.5, nd)
    zdd = rng.normal(0, 1.0, nd)
    dws = dynamics_workspace(model)
    M = np.zeros((nd, nd))
    Q = np.zeros(nd)
    N = 20000
    print(f"gaitfd dynamics benchmark — generic human, {model.nseg} segments, {nd} DOF, one core")
    print(f"  M (mass matrix)              {best_us(lambda n: _loop_m(n, *arrs, z, dws, M), N, R):7.2f} µs")
    print(f"  Q (gravity + velocity)       {best_us(lambda n: _loop_q(n, *arrs, z, zd, g, dws, Q), N, R):7.2f} µs")
    print(f"  M and Q in one pass          {best_us(lambda n: _loop_mq(n, *arrs, z, zd, g, dws, M, Q), N, R):7.2f} µs")
    LU = M.copy()
    piv = np.zeros(nd, np.int64)
    print(f"  LU factorisation 14×14       {best_us(lambda n: _loop_lu(n, M, LU, piv), N, R):7.2f} µs")

    if HAVE_CONTACT:
        feet = default_feet(model)
        z0 = leaning_stance(model, 0.07)
        params = contact_pd_params(model, feet, kp=3000.0, kd=100.0, z_ref=z0)
        ws = contact_workspace(model)
        fn = contact_pd_residual
        zc = z0.copy()
        zc[1] -= 0.003
        _mass_bias(*arrs, zc, zd * 0.1, g, ws[4], M, Q)
        W = ws[5]
        print(f"  contact, both feet           "
              f"{best_us(lambda n: _loop_contact(n, model.parent, ws[4], *params[12:17], friction_state(), Q, W), N, R):7.2f} µs"
              f"   (feet {params[13].shape[1]}-point polygons, both in contact)")
        zr = zc
    else:
        print(f"  contact: SKIPPED — gaitfd.contact is not available ({CONTACT_ERROR})")
        z0 = standing_state(model)
        params = pd_params(model, kp=3000.0, kd=100.0, z_ref=z0)
        ws = residual_workspace(model)
        fn = pd_residual
        zr = z0.copy()
    r = np.zeros(nd)
    print(f"  residual r(z̈)                "
          f"{best_us(lambda n: _loop_residual(fn, n, params, ws, zr, zd * 0.1, zdd, r), N, R):7.2f} µs"
          f"   ({fn.__name__}: M, Q, contact, PD)")
    LU = ws[1] + 0.0
    _lu_factor(LU, piv)
    dx = np.zeros(nd)
    print(f"  one Newton iteration         "
          f"{best_us(lambda n: _loop_newton(fn, n, params, ws, zr, zd * 0.1, zdd, r, LU, piv, dx), N, R):7.2f} µs"
          f"   (residual + LU solve + norms)")

    # whole runs: 1.2 s, h = 1 ms, standing and swaying (initial forward push of the hip)
    zd0 = np.zeros(nd)
    zd0[0] = 0.05
    T = 1.2

    def run():
        return integrate(model, fn, params, z0, zd0, 0.0, T, h=1e-3, ws=ws,
                         raise_on_failure=False, chunk_steps=2000)

    t0 = time.perf_counter()
    tr = run()   # JIT warm-up (compiles, or loads the disk-cached integrator)
    print(f"  first run incl. JIT / cache load {time.perf_counter() - t0:6.2f} s")
    walls = []
    for _ in range(R):
        t0 = time.perf_counter()
        tr = run()
        walls.append(time.perf_counter() - t0)
    wall = min(walls)
    steps = len(tr.t) - 1
    what = "standing/swaying on both feet, joint PD" if HAVE_CONTACT else "NO CONTACT (free fall), joint PD"
    print(f"  run: {T} s, h = 1 ms, {what}: completed={tr.completed}"
          + ("" if tr.completed else f" ({tr.failure_reason} at {tr.failure_time_s:.3f} s)"))
    evals = tr.residual_evaluations
    refresh = tr.tangent_updates
    print(f"  one whole 1 ms step          {wall / steps * 1e6:7.2f} µs   (goal ≤ 30 µs)")
    print(f"  Newton iterations per step   {tr.mean_newton_iterations:7.3f}   (max {tr.newton_iterations.max()})")
    print(f"  residual evaluations / step  {evals / steps:7.3f}   ({refresh} tangent refreshes of {nd + 2} evaluations each)")
    print(f"  line-search backtracks       {tr.line_search_backtracks:7d}")
    print(f"  real-time factor             {T / wall:7.1f} ×   (wall {wall * 1e3:.1f} ms for {T} s)")


if __name__ == "__main__":
    main()
