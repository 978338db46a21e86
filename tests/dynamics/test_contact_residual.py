import numpy as np
import pytest

from gaitfd.contact.foot import default_feet
from gaitfd.contact.volumetric import foot_wrenches
from gaitfd.dynamics.integrate import integrate
from gaitfd.dynamics.residuals import (
    CONTACT_PD_STATUS, contact_pd_params, contact_pd_residual, contact_workspace,
)
from gaitfd.errors import SimulationFailed
from gaitfd.model.human import generic_human
from gaitfd.model.kinematics import model_points

MODEL = generic_human()
FEET = default_feet(MODEL)
W = MODEL.total_mass * MODEL.gravity


def leaning_stance(lean_rad, clearance_m=0.0):
    """Straight body pivoted forward about the ankles (feet flat): the CoM above mid-foot."""
    z = np.zeros(MODEL.ndof)
    z[2] = -lean_rad
    z[MODEL.coord("r_ankle")] = z[MODEL.coord("l_ankle")] = lean_rad
    z[1] = clearance_m - model_points(MODEL, z)[:, 1].min()
    return z


def test_standing_on_both_feet_settles_to_body_weight():
    z0 = leaning_stance(0.07)
    p = contact_pd_params(MODEL, FEET, kp=3000.0, kd=100.0, z_ref=z0)
    ws = contact_workspace(MODEL)
    tr = integrate(MODEL, contact_pd_residual, p, z0, np.zeros(MODEL.ndof), 0.0, 1.5, ws=ws,
                   status_messages=CONTACT_PD_STATUS)
    assert tr.completed
    w = foot_wrenches(MODEL, FEET, tr.z[-1], tr.zd[-1])
    # measured: Σ f_y / W = 1.0001, each foot 0.50, |ż| < 0.01 after 1.5 s
    assert w[:, 1].sum() == pytest.approx(W, rel=0.01)
    np.testing.assert_allclose(w[:, 1], W / 2, rtol=0.01)
    assert np.abs(tr.zd[-1]).max() < 0.03
    np.testing.assert_allclose(ws[5], foot_wrenches(MODEL, FEET, tr.z[-1], tr.zd[-1], ws[6]),
                               rtol=1e-9, atol=1e-9)   # the residual's own report
    assert -0.01 < tr.z[-1, 1] - z0[1] < -0.001                 # sank a few mm into the ground
    assert tr.mean_newton_iterations < 3.0


def test_contact_force_bound_stops_a_drop():
    z0 = leaning_stance(0.07, clearance_m=0.3)
    p = contact_pd_params(MODEL, FEET, kp=3000.0, kd=100.0, z_ref=z0, f_max_bw=1.0)
    with pytest.raises(SimulationFailed) as info:
        integrate(MODEL, contact_pd_residual, p, z0, np.zeros(MODEL.ndof), 0.0, 1.0,
                  ws=contact_workspace(MODEL), status_messages=CONTACT_PD_STATUS)
    e = info.value
    assert "contact force above the bound" in e.reason
    t_touch = np.sqrt(2 * 0.3 / MODEL.gravity)            # 0.247 s
    assert t_touch < e.time_s < t_touch + 0.03
    assert float(e.reason.split("value ")[1].rstrip(")")) > W
