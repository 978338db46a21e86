"""Leg-level acceptance test of the inverse dynamics against GaitAnalysisToolKit's leg2d reference.

Data: tests/data/leg2d (README.md there: attribution, columns, and how the reference was found to
have been computed). Treadmill walking, right leg, 67.2 kg, 100 Hz, t = 7.00–10.00 s; compared
over the two full right strides 7.21 → 9.60 s (heel strikes), which leaves ≥ 0.2 s to the record
ends for the filters' edge effects.

Pipeline (all gaitfd code): the NaN gaps are filled linearly; markers and force plate are low-pass
filtered with ``lowpass(order=2)`` (leg2d's 2nd-order Butterworth, run forward and backward) at
the reference's cut-off; ż, z̈ of the markers from quintic ``SplineTrajectory``; z, ż, z̈ from
``leg_kinematics_from_markers`` (leg2d's analytic angle derivatives); a ``leg_model`` with the mean
filtered marker-to-marker lengths; the force plate load (ForX, ForY) applied at the global origin
plus MomZ on the foot, exactly as leg2d.m (``generalized_point_force``); ``inverse_dynamics``.
Signs: reference hip = τ[2] (the base-angle residual of the floating thigh, about the hip),
knee = −τ[3], ankle = −τ[4] (their flexion / plantarflexion positive, ours CCW).

The reference is NOT 6 Hz with Winter's parameters (what the toolkit's test script and the
current leg2d.m say): an exact re-implementation reproduces all 15 columns to 3e-14 only with a
4 Hz cut-off and the foot's mass fraction 0.0145 and radius of gyration 0.475 used for the thigh
and the shank as well (test_reference_used_the_foot_mass_fraction_for_every_segment re-derives
the masses from the reference's own joint forces). With those settings:

achieved RMS over the strides (limit 0.05 N·m/kg): hip 0.0173, knee 0.0085, ankle 0.0109 N·m/kg;
angles hip 0.8e-4, knee 1.9e-4, ankle 2.0e-4 rad; angular velocities 2.0e-3, 3.6e-3, 2.2e-3 rad/s;
hip joint force 0.023 N/kg (x and y).

The remaining moment differences are the rigid model against leg2d's frame-by-frame marker
geometry (segment lengths vary by ±8 mm, LM moves ±5 mm relative to the heel → MT5 line): with
leg2d's own filter they are 0.016 / 0.007 / 0.011 N·m/kg, so the filter and differentiation
contribute little. With Winter's thigh and shank parameters the hip would differ by ≈ 0.058
N·m/kg, at 6 Hz the angles by up to 0.04 rad.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from gaitfd.dynamics.inverse import inverse_dynamics
from gaitfd.dynamics.matrix_r import generalized_point_force
from gaitfd.model.anthropometry import SegmentFractions, dempster_winter
from gaitfd.model.kinematics import (point_jacobian, point_jdot_zd, point_velocity,
                                     points_world)
from gaitfd.model.leg import (leg_geometry_from_markers, leg_kinematics_from_markers, leg_model,
                              line_angle)
from gaitfd.prep.signal import SplineTrajectory, lowpass

DATA = Path(__file__).resolve().parents[1] / "data" / "leg2d"
BODY_MASS = 67.2
RATE_HZ = 100.0
CUTOFF_HZ = 4.0          # what refresults was computed with (see the module docstring)
STRIDES = (7.21, 9.60)   # right heel strikes: two full strides
MARKERS = ("SHO", "GTRO", "LEK", "LM", "HEE", "MT5")
# the segment parameters of refresults: the foot's mass and radius of gyration for every segment
REFERENCE_FRACTIONS = {
    "thigh": SegmentFractions(0.0145, 0.433, 0.475, "GTR-KJC"),
    "shank": SegmentFractions(0.0145, 0.433, 0.475, "KJC-MMAL"),
    "foot": SegmentFractions(0.0145, 0.5, 0.475, "HEE-MT5"),
}
MOMENT_TOL = 0.05        # N·m/kg RMS, per joint
ANGLE_TOL = 1e-3         # rad RMS
VELOCITY_TOL = 1e-2      # rad/s RMS
HIP_FORCE_TOL = 0.05     # N/kg RMS


def rms(a, axis=0):
    return np.sqrt(np.mean(np.asarray(a) ** 2, axis=axis))


@pytest.fixture(scope="module")
def leg():
    raw = np.loadtxt(DATA / "rawdata.txt", comments="%")
    ref = np.loadtxt(DATA / "refresults_leg2d.csv", delimiter=",", skiprows=1)
    t = raw[:, 0]
    assert raw.shape == (301, 16) and np.allclose(np.diff(t), 1.0 / RATE_HZ)
    np.testing.assert_array_equal(ref[:, 0], t)
    data = raw[:, 1:].copy()
    for j in range(data.shape[1]):                      # short marker gaps (≤ 4 samples)
        ok = ~np.isnan(data[:, j])
        data[:, j] = np.interp(t, t[ok], data[ok, j])
    filt = lowpass(data, RATE_HZ, CUTOFF_HZ, order=2)
    spline = SplineTrajectory(t, filt[:, :12])
    d1, d2 = spline.d1(t), spline.d2(t)

    def by_name(a):
        return {m: a[:, 2 * i:2 * i + 2] for i, m in enumerate(MARKERS)}

    pos, vel, acc = by_name(filt[:, :12]), by_name(d1), by_name(d2)
    grf = filt[:, 12:15]                                # ForX, ForY (N), MomZ about the origin (N·m)
    geo = leg_geometry_from_markers(pos)
    model = leg_model(BODY_MASS, geo.thigh, geo.shank, geo.foot, geo.heel,
                      fractions=REFERENCE_FRACTIONS)
    z, zd, zdd = leg_kinematics_from_markers(pos, vel, acc)
    foot = model.seg("foot")
    q_ext = np.array([generalized_point_force(model, z[k], foot, (0.0, 0.0), grf[k, :2], grf[k, 2])
                      for k in range(len(t))])
    tau = inverse_dynamics(model, z, zd, zdd, q_ext) / BODY_MASS
    trunk, trunk_rate, _ = line_angle(pos["SHO"], pos["GTRO"], vel["SHO"], vel["GTRO"])
    trunk = trunk + np.pi / 2                           # HAT line, 0 = upright
    # reference sign conventions: hip flexion, knee flexion, ankle plantarflexion positive; the
    # reference hip angle is relative to the HAT line, its ankle angle is the angle between the
    # shank and heel → MT5 lines (−π/2 at our neutral ankle)
    ours = SimpleNamespace(
        moment=np.column_stack([tau[:, 2], -tau[:, 3], -tau[:, 4]]),
        angle=np.column_stack([z[:, 2] - trunk, -z[:, 3], -(z[:, 4] + np.pi / 2)]),
        velocity=np.column_stack([zd[:, 2] - trunk_rate, -zd[:, 3], -zd[:, 4]]),
        hip_force=tau[:, :2],
    )
    reference = SimpleNamespace(angle=ref[:, 1:4], velocity=ref[:, 4:7], moment=ref[:, 7:10],
                                hip_force=ref[:, 10:12], knee_force=ref[:, 12:14],
                                ankle_force=ref[:, 14:16])
    window = (t >= STRIDES[0] - 1e-9) & (t <= STRIDES[1] + 1e-9)
    return SimpleNamespace(t=t, pos=pos, vel=vel, acc=acc, grf=grf, geo=geo, model=model, z=z,
                           zd=zd, zdd=zdd, q_ext=q_ext, ours=ours, ref=reference, window=window)


# ------------------------------------------------------------------------------ the leg model


def test_leg_model_uses_winter_segments_on_the_leg2d_axes():
    heel = (-0.04, -0.036)
    m = leg_model(67.2, 0.40, 0.44, 0.17, heel)
    w = dempster_winter()
    assert m.coord_names == ("x", "y", "thigh", "knee", "ankle")
    np.testing.assert_allclose(m.mass / 67.2, [w["Thigh"].mass, w["Leg"].mass, w["Foot"].mass])
    assert m.total_mass / 67.2 == pytest.approx(w["Total leg"].mass)
    np.testing.assert_allclose(m.com, [(0, -0.433 * 0.40), (0, -0.433 * 0.44),
                                       (heel[0] + 0.5 * 0.17, heel[1])])
    np.testing.assert_allclose(m.inertia, m.mass * (np.array([0.323 * 0.40, 0.302 * 0.44,
                                                              0.475 * 0.17])) ** 2)
    # neutral posture: thigh and shank along −y, heel → MT5 along +x, the ankle off that line
    world = dict(zip(m.marker_names, points_world(m, np.zeros(5), m.marker_seg, m.marker_local)))
    np.testing.assert_allclose(world["LEK"], (0, -0.40))
    np.testing.assert_allclose(world["LM"], (0, -0.84))
    np.testing.assert_allclose(world["HEE"], (heel[0], -0.84 + heel[1]))
    np.testing.assert_allclose(world["MT5"], (heel[0] + 0.17, -0.84 + heel[1]))


def test_markers_of_the_model_give_back_its_coordinates_and_derivatives():
    m = leg_model(70.0, 0.41, 0.43, 0.18, (-0.045, -0.04))
    rng = np.random.default_rng(3)
    n = 6
    z = np.column_stack([rng.normal(0, 0.3, n), rng.normal(0.9, 0.05, n), rng.uniform(-0.4, 0.8, n),
                         rng.uniform(-1.0, 0.0, n), rng.uniform(-0.5, 0.5, n)])
    zd = rng.normal(0, 3.0, (n, 5))
    zdd = rng.normal(0, 30.0, (n, 5))
    pos, vel, acc = ({k: np.zeros((n, 2)) for k in m.marker_names} for _ in range(3))
    for k in range(n):
        for name, seg, local in zip(m.marker_names, m.marker_seg, m.marker_local):
            pos[name][k] = points_world(m, z[k], [seg], [local])[0]
            vel[name][k] = point_velocity(m, z[k], zd[k], seg, local)
            acc[name][k] = point_jacobian(m, z[k], seg, local) @ zdd[k] + point_jdot_zd(
                m, z[k], zd[k], seg, local)
    geo = leg_geometry_from_markers(pos)
    np.testing.assert_allclose([geo.thigh, geo.shank, geo.foot, *geo.heel],
                               [0.41, 0.43, 0.18, -0.045, -0.04], atol=1e-12)
    z2, zd2, zdd2 = leg_kinematics_from_markers(pos, vel, acc)
    np.testing.assert_allclose(z2, z, atol=1e-12)
    np.testing.assert_allclose(zd2, zd, atol=1e-10)
    np.testing.assert_allclose(zdd2, zdd, atol=1e-8)
    z3, zd3, zdd3 = leg_kinematics_from_markers(pos)
    assert zd3 is None and zdd3 is None
    np.testing.assert_array_equal(z3, z2)


# ------------------------------------------------------------------------- against leg2d


def test_load_at_the_origin_plus_momz_is_the_load_at_the_cop(leg):
    """leg2d's (ForX, ForY at the origin, MomZ) equals the force at CoP_x = MomZ/ForY (y = 0)."""
    stance = np.flatnonzero(leg.grf[:, 1] > 200.0)
    assert stance.size > 50
    foot = leg.model.seg("foot")
    for k in stance[::10]:
        fx, fy, mz = leg.grf[k]
        cop = generalized_point_force(leg.model, leg.z[k], foot, (mz / fy, 0.0), (fx, fy), 0.0)
        np.testing.assert_allclose(cop, leg.q_ext[k], rtol=1e-12, atol=1e-9)
    heel, mt5 = leg.pos["HEE"][stance, 0], leg.pos["MT5"][stance, 0]
    cop_x = leg.grf[stance, 2] / leg.grf[stance, 1]
    # under the foot: from the heel marker to the toes (up to 0.1 m past the MT5 head)
    assert np.all((cop_x > heel) & (cop_x < mt5 + 0.10))


def test_reference_used_the_foot_mass_fraction_for_every_segment(leg):
    """Newton's law per segment with the reference's joint forces: m (a_CoM + g) = F_prox + F_dist.
    The fitted mass fractions are the foot's 0.0145, not Winter's thigh 0.100 / shank 0.0465."""
    w, r = leg.window, leg.ref
    segments = (("GTRO", "LEK", 0.433, r.hip_force, -r.knee_force),
                ("LEK", "LM", 0.433, r.knee_force, -r.ankle_force),
                ("HEE", "MT5", 0.5, r.ankle_force, leg.grf[:, :2] / BODY_MASS))
    for a, b, cm, f_prox, f_dist in segments:
        acc = leg.acc[a] + cm * (leg.acc[b] - leg.acc[a]) + np.array([0.0, leg.model.gravity])
        lhs = (f_prox + f_dist)[w]
        frac = np.sum(lhs * acc[w]) / np.sum(acc[w] ** 2)
        assert frac == pytest.approx(0.0145, abs=2e-4), (a, b, frac)
        assert rms((lhs - frac * acc[w]).ravel()) < 0.01      # N/kg: the law holds with it


def test_joint_moments_match_the_reference(leg):
    err = rms(leg.ours.moment[leg.window] - leg.ref.moment[leg.window])
    print(f"moment RMS (N·m/kg) hip {err[0]:.4f} knee {err[1]:.4f} ankle {err[2]:.4f}")
    assert np.all(err < MOMENT_TOL), err
    # the comparison is not trivially small: the reference ankle moment peaks near 1.8 N·m/kg
    assert np.abs(leg.ref.moment[leg.window, 2]).max() > 1.7


def test_joint_angles_and_velocities_match_the_reference(leg):
    w = leg.window
    ang = rms(leg.ours.angle[w] - leg.ref.angle[w])
    vel = rms(leg.ours.velocity[w] - leg.ref.velocity[w])
    print(f"angle RMS (rad) {ang}, angular velocity RMS (rad/s) {vel}")
    assert np.all(ang < ANGLE_TOL), ang
    assert np.all(vel < VELOCITY_TOL), vel


def test_hip_residual_force_matches_the_reference_hip_force(leg):
    """τ[0:2] of the floating thigh is the force the pelvis applies at the hip: leg2d's hip Fx, Fy."""
    w = leg.window
    err = rms(leg.ours.hip_force[w] - leg.ref.hip_force[w])
    print(f"hip force RMS (N/kg) {err}")
    assert np.all(err < HIP_FORCE_TOL), err
