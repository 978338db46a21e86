"""The inverse stage: joint torques and base residuals from the captured motion and the measured
ground reactions, then the motion-consistent ground reactions (the calibration targets)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dynamics.grf import consistent_wrenches
from .dynamics.inverse import inverse_dynamics
from .dynamics.matrix_r import generalized_point_force
from .model.segments import Model
from .prep.prepare import lowpass_forces
from .subject import Subject

FEET = ("r", "l")


@dataclass(frozen=True)
class InverseResult:
    """Inverse dynamics on the force samples inside the marker record.

    time (m,) s; z, zd, zdd (m, 14) the smoothed motion; measured / filtered / consistent: foot →
    (m, 4) [fx N, fy N, px m, mz N·m about the CoP]: the plates' record, the same low-passed like
    the kinematics (what inverse dynamics and the consistent reactions use), and the consistent
    reactions; contact: foot → (m,) bool (filtered force); tau_measured / tau_consistent (m, 14):
    base residuals (x force N, y force N, trunk moment N·m) then the 11 joint torques N·m, with the
    recorded and with the consistent reactions; unresolved (m,) samples where no foot was
    on the ground (the residual could not be removed); known: foot → (m,) bool where the plates'
    force on that foot is known (outside, e.g. once both feet stand on one plate, the record holds
    zeros, and the consistent reactions rest on them).
    """

    time: np.ndarray
    z: np.ndarray
    zd: np.ndarray
    zdd: np.ndarray
    measured: dict[str, np.ndarray]
    consistent: dict[str, np.ndarray]
    contact: dict[str, np.ndarray]
    tau_measured: np.ndarray
    tau_consistent: np.ndarray
    unresolved: np.ndarray
    filtered: dict[str, np.ndarray] | None = None
    known: dict[str, np.ndarray] | None = None

    def unknown_as_nan(self, wrenches: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Copies of per-foot wrenches (m, 4) on ``time`` with NaN rows where the foot's force is
        not known (for files and figures: a zero there would read as a measured swing)."""
        if self.known is None:
            return wrenches
        return {f: np.where(self.known[f][:, None], w, np.nan) for f, w in wrenches.items()}

    def in_window(self, window) -> np.ndarray:
        return (self.time >= window[0] - 1e-9) & (self.time <= window[1] + 1e-9)


def ground_reaction_q(model: Model, z: np.ndarray, wrench: dict[str, np.ndarray]) -> np.ndarray:
    """Generalized forces (m, ndof) of per-foot wrenches (m, 4) applied at the CoP on y = 0."""
    q = np.zeros((z.shape[0], model.ndof))
    for f, w in wrench.items():
        seg = model.feet[f]
        for i in range(z.shape[0]):
            if w[i, 1] != 0.0 or w[i, 0] != 0.0 or w[i, 3] != 0.0:
                q[i] += generalized_point_force(model, z[i], seg, (w[i, 2], 0.0), w[i, :2], w[i, 3])
    return q


def run_inverse(subject: Subject) -> InverseResult:
    """Inverse dynamics with the measured forces, then the motion-consistent forces and torques."""
    model = subject.model
    ft = subject.forces.time
    t = ft[(ft >= subject.time[0]) & (ft <= subject.time[-1])]
    raw = subject.forces.at(t).feet
    known = {f: np.isfinite(w[:, 1]) for f, w in raw.items()}
    measured = {f: np.nan_to_num(w) for f, w in raw.items()}
    cutoff = subject.trial.spec.lowpass_hz
    filtered = {f: np.nan_to_num(w) for f, w in lowpass_forces(subject.forces, cutoff).at(t).feet.items()}
    z, zd, zdd = subject.reference(t)
    contact = {f: filtered[f][:, 1] > 0.0 for f in FEET}
    # joint moments with the plates' forces as recorded (as OpenSim's ID tool takes them: the
    # reference they are checked against); the consistent reactions from the filtered ones
    tau_m = inverse_dynamics(model, z, zd, zdd, ground_reaction_q(model, z, measured))
    tau_f = inverse_dynamics(model, z, zd, zdd, ground_reaction_q(model, z, filtered))
    consistent, unresolved = consistent_wrenches(z[:, :2], filtered, tau_f[:, :3], contact)
    tau_c = inverse_dynamics(model, z, zd, zdd, ground_reaction_q(model, z, consistent))
    return InverseResult(t, z, zd, zdd, measured, consistent, contact, tau_m, tau_c, unresolved, filtered, known)


def rms(a, axis=0):
    return np.sqrt(np.mean(np.square(a), axis=axis))
