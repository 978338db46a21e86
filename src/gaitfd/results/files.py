"""The .sto files of a results folder (OpenSim layout): the inverse stage's ik/id/grf, the
references on the simulation grid and each simulated case."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..inverse import FEET, InverseResult
from ..io.sto import write_sto
from ..subject import Subject


JOINTS = ("r_hip", "r_knee", "r_ankle", "l_hip", "l_knee", "l_ankle", "neck", "r_shoulder",
          "r_elbow", "l_shoulder", "l_elbow")
GRF_NAMES = [f"{f}_{c}" for f in ("r", "l") for c in ("fx", "fy", "px", "mz")]
GRF_UNITS = "fx, fy in N (on the foot); px in m (centre of pressure on the ground); mz in N·m about the CoP"


def coordinates_table(model_coords, z: np.ndarray) -> np.ndarray:
    """z (n, 14) in file units: x, y in m, angles in degrees."""
    out = np.array(z, float).copy()
    out[:, 2:] = np.rad2deg(out[:, 2:])
    return out


def write_ik(path: Path, subject: Subject) -> Path:
    m = subject.model
    return write_sto(path, subject.time, m.coord_names, coordinates_table(m.coord_names, subject.z),
                     name="gaitfd_ik", in_degrees=True, units="x, y in m (overground frame, ground at y = 0); angles in deg",
                     comments=[f"trial={subject.trial.spec.name}",
                               f"lowpass_hz={subject.trial.spec.lowpass_hz}",
                               f"hold_stance_feet={str(subject.trial.spec.hold_stance_feet).lower()}",
                               f"belt_speed_mps={subject.belt_speed_mps:.6f}",
                               "angles: counter-clockwise seen from the right (hip flexion +, knee flexion -, ankle dorsiflexion +)"])


def write_id(path: Path, inv: InverseResult, model) -> Path:
    names = [f"{j}_moment" for j in JOINTS] + ["x_force", "y_force", "trunk_moment"]
    names += [f"{j}_moment_consistent" for j in JOINTS]
    idx = [model.coord(j) for j in JOINTS]
    data = np.c_[inv.tau_measured[:, idx], inv.tau_measured[:, :3], inv.tau_consistent[:, idx]]
    return write_sto(path, inv.time, names, data, name="gaitfd_id", in_degrees=False,
                     units="moments in N·m, forces in N",
                     comments=["<joint>_moment and the base residuals x_force, y_force, trunk_moment: with the measured ground reactions",
                               "<joint>_moment_consistent: with the motion-consistent ground reactions (base residuals 0)"])


def write_grf(path: Path, inv: InverseResult) -> Path:
    names, cols = [], []
    for suffix, src in (("", inv.unknown_as_nan(inv.measured)), ("_consistent", inv.unknown_as_nan(inv.consistent))):
        for f in FEET:
            for k, c in enumerate(("fx", "fy", "px", "mz")):
                names.append(f"{f}_{c}{suffix}")
                cols.append(src[f][:, k])
    return write_sto(path, inv.time, names, np.column_stack(cols), name="gaitfd_grf", in_degrees=False,
                     units="fx, fy in N (on the foot); px in m (centre of pressure on the ground, overground frame); mz in N·m about the CoP",
                     comments=["<foot>_<c>: measured; <foot>_<c>_consistent: corrected so that the inverse-dynamics base residuals vanish",
                               "NaN: the plates' force on that foot is not known there (e.g. both feet on one plate)"])



def write_case_files(out: Path, model, result) -> list[Path]:
    k, tr = result.case, result.traj
    note = [f"case={k}", f"completed={'yes' if tr.completed else 'no'}"]
    if not tr.completed:
        note.append(f"failure=t {tr.failure_time_s:.4f} s: {tr.failure_reason}")
    return [
        write_sto(out / f"case{k}_kinematics.sto", tr.t, model.coord_names, coordinates_table(None, tr.z),
                  name=f"gaitfd_case{k}_kinematics", in_degrees=True, units="x, y in m; angles in deg",
                  comments=note),
        write_sto(out / f"case{k}_torques.sto", tr.t, [f"{j}_moment" for j in model.coord_names[3:]],
                  result.u, name=f"gaitfd_case{k}_torques", in_degrees=False,
                  units="N·m (joint actuators; the base has none)", comments=note),
        write_sto(out / f"case{k}_grf.sto", tr.t, GRF_NAMES, result.wrench.reshape(len(tr.t), 8),
                  name=f"gaitfd_case{k}_grf", in_degrees=False, units=GRF_UNITS,
                  comments=note + ["contact model forces (volumetric, Table 1 law)"]),
    ]


def write_reference_files(out: Path, model, ref) -> list[Path]:
    return [
        write_sto(out / "reference_kinematics.sto", ref.t, model.coord_names, coordinates_table(None, ref.z),
                  name="gaitfd_reference_kinematics", in_degrees=True, units="x, y in m; angles in deg",
                  comments=["the captured motion (smoothed IK) on the simulation grid"]),
        write_sto(out / "reference_grf.sto", ref.t,
                  [f"{f}_{c}" for f in ("r", "l") for c in ("fn", "ft", "m_ankle")], ref.y2,
                  name="gaitfd_reference_grf", in_degrees=False,
                  units="fn, ft in N; m_ankle in N·m (moment about the ankle joint centre)",
                  comments=["motion-consistent ground reactions of the inverse stage (case-3 targets)"]),
    ]
