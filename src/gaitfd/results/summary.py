"""summary.json of the inverse stage: window, IK and ID figures, comparison with OpenSim's results."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np

from .. import __version__
from ..inverse import FEET, InverseResult, rms
from ..io.sto import read_sto
from ..subject import Subject
from .files import JOINTS


#: % body weight: a base residual of inverse dynamics above this (RMS over the window) means the
#: measured forces do not carry the captured motion (the corpus: 3–9 %).
RESIDUAL_WARN_PCT_BW = 15.0

# OpenSim gait10dof18musc coordinate names for the reference comparison (our name → theirs)
OPENSIM_NAMES = {
    "r_hip": "hip_flexion_r", "r_knee": "knee_angle_r", "r_ankle": "ankle_angle_r",
    "l_hip": "hip_flexion_l", "l_knee": "knee_angle_l", "l_ankle": "ankle_angle_l",
}



def reference_comparison(subject: Subject, inv: InverseResult) -> dict:
    """Correlation and RMS difference against OpenSim's IK and ID when the trial names them."""
    out = {}
    spec, m = subject.trial.spec, subject.model
    w0, w1 = subject.window
    if spec.reference_ik is not None:
        ref = read_sto(spec.reference_ik)
        rows = {}
        for ours, theirs in OPENSIM_NAMES.items():
            if theirs in ref.names:
                b = ref.data[:, ref.names.index(theirs)]
                b = b if ref.in_degrees else np.rad2deg(b)
                a = np.interp(ref.time, subject.time, np.rad2deg(subject.z[:, m.coord(ours)]))
                rows[ours] = {"r": float(np.corrcoef(a, b)[0, 1]), "rms_diff_deg": float(rms(a - b)),
                              "mean_offset_deg": float(np.mean(a - b))}
        out["ik_vs_reference"] = rows
    if spec.reference_id is not None:
        ref = read_sto(spec.reference_id)
        rows = {}
        sel = (ref.time >= w0) & (ref.time <= w1)
        for ours, theirs in OPENSIM_NAMES.items():
            col = theirs + "_moment"
            if col in ref.names:
                b = ref.data[sel, ref.names.index(col)]
                a = np.interp(ref.time[sel], inv.time, inv.tau_measured[:, m.coord(ours)])
                peak = float(np.max(np.abs(b)))
                rows[ours] = {"r": float(np.corrcoef(a, b)[0, 1]), "rms_diff_Nm": float(rms(a - b)),
                              "rms_diff_of_peak": float(rms(a - b) / peak) if peak > 0 else None}
        out["id_vs_reference_window"] = rows
    return out


def inverse_summary(subject: Subject, inv: InverseResult) -> dict:
    m = subject.model
    w = inv.in_window(subject.window)
    res_m, res_c = inv.tau_measured[w, :3], inv.tau_consistent[w, :3]
    markers = {k: v for k, v in subject.marker_rmse_m.items() if k in m.marker_names}
    landmarks = {k: v for k, v in subject.marker_rmse_m.items() if k not in m.marker_names}
    peaks = {}
    for j in JOINTS:
        tau = inv.tau_measured[w, m.coord(j)]
        k = int(np.argmax(np.abs(tau)))
        peaks[j] = float(tau[k])
    ev = subject.forces.events
    residual_n = float(rms(np.hypot(res_m[:, 0], res_m[:, 1])))
    notes = list(subject.notes)
    pct = 100.0 * residual_n / (m.total_mass * m.gravity)
    if pct > RESIDUAL_WARN_PCT_BW:
        notes.append(f"the measured forces do not carry the motion: inverse dynamics leaves a base "
                     f"residual of {pct:.0f} % BW RMS over the window (trials that hold: 3–9 %); check the "
                     f"plates (which foot, zeroing, units), mass_kg and the window")
        warnings.warn(notes[-1])
    return {
        "trial": subject.trial.spec.name,
        "gaitfd_version": __version__,
        "window": {"start_s": subject.window[0], "end_s": subject.window[1]},
        "belt_speed_mps": subject.belt_speed_mps,
        "ground_y_m": subject.forces.ground_y_m,
        "body_mass_kg": m.total_mass,
        "events_s": {f: {"heel_strikes": list(ev[f].heel_strikes), "toe_offs": list(ev[f].toe_offs)} for f in ev.feet},
        "ik": {
            "mean_marker_rmse_m": float(np.mean(list(markers.values()))) if markers else None,
            "mean_landmark_rmse_m": float(np.mean(list(landmarks.values()))) if landmarks else None,
            "marker_rmse_m": markers, "landmark_rmse_m": landmarks,
            "fixed_coordinates": list(subject.fixed_coords),
        },
        "inverse_dynamics": {
            "residual_force_rms_N": residual_n,
            "residual_rms": {"x_force_N": float(rms(res_m[:, 0])), "y_force_N": float(rms(res_m[:, 1])),
                             "trunk_moment_Nm": float(rms(res_m[:, 2]))},
            "residual_max_abs": {"x_force_N": float(np.abs(res_m[:, 0]).max()), "y_force_N": float(np.abs(res_m[:, 1]).max()),
                                 "trunk_moment_Nm": float(np.abs(res_m[:, 2]).max())},
            "residual_after_correction_max_abs": {"x_force_N": float(np.abs(res_c[:, 0]).max()),
                                                  "y_force_N": float(np.abs(res_c[:, 1]).max()),
                                                  "trunk_moment_Nm": float(np.abs(res_c[:, 2]).max())},
            "samples_without_contact": int(inv.unresolved[w].sum()),
            "grf_correction_rms": {f: {"fx_N": float(rms(inv.consistent[f][w, 0] - inv.measured[f][w, 0])),
                                       "fy_N": float(rms(inv.consistent[f][w, 1] - inv.measured[f][w, 1])),
                                       "mz_Nm": float(rms(inv.consistent[f][w, 3] - inv.measured[f][w, 3]))} for f in FEET},
            "joint_moment_peak_Nm": peaks,
        },
        "reference": reference_comparison(subject, inv),
        "inputs": subject.inputs,
        "notes": notes,
        **opensim_cmc(subject),
    }


def opensim_cmc(subject: Subject) -> dict:
    """{"opensim_cmc": …}: OpenSim CMC's headline figures on the same cycle, when the trial's folder
    holds them (``opensim_cmc.json``, as the shipped trial does) and its window is the analysis window."""
    p = Path(subject.trial.spec.path).parent / "opensim_cmc.json"
    if not p.is_file():
        return {}
    try:
        cmc = json.loads(p.read_text())
        w0, w1 = (float(v) for v in cmc["window_s"])
    except (ValueError, KeyError, TypeError):
        return {}
    if abs(w0 - subject.window[0]) > 5e-3 or abs(w1 - subject.window[1]) > 5e-3:
        return {}
    return {"opensim_cmc": cmc}
