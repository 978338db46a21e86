"""Forward dynamic analysis speed on the shipped trial: cases 1-3 over the right gait cycle, after JIT
warm-up, one core; and the ratio to OpenSim CMC's measured 62 s for the same 1.235 s cycle
(shared/peers/opensim-cmc-subject01, measured on this machine kind)."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from gaitfd.contact.feet_toml import read_feet_toml
from gaitfd.contact.foot import FootShape, default_feet
from gaitfd.control.weights import read_weights_toml
from gaitfd.inverse import run_inverse
from gaitfd.io.trial import default_trial_path, load_trial, load_trial_spec
from gaitfd.simulate import build_reference, simulate_case
from gaitfd.subject import prepare_subject

OPENSIM_CMC_S = 62.0  # CMC wall time for the 1.235 s cycle (peer measurement)


def main(repeats: int = 5) -> None:
    trial = load_trial(load_trial_spec(default_trial_path()))
    spec = trial.spec
    subject = prepare_subject(trial)
    inv = run_inverse(subject)
    feet = read_feet_toml(spec.calibration_feet) if spec.calibration_feet else default_feet(subject.model)
    weights = read_weights_toml(spec.calibration_weights) if spec.calibration_weights else None
    stick = replace(feet, params=replace(feet.params, stiction_m=1e-3))
    # the cost of a toe per foot (gaitfd.contact.toe), as the corpus trials have them
    toes = replace(feet, r=FootShape(feet.r.x, feet.r.y, 0.07, 0.3), l=FootShape(feet.l.x, feet.l.y, 0.07, 0.3))
    runs = [(1e-3, c, feet, "") for c in (1, 2, 3)] + [(1e-3, 2, stick, " stick-slip"), (1e-3, 2, toes, " with toes")] \
        + [(2e-3, c, feet, "") for c in (1, 2, 3)]
    ref, last_h = None, None
    for h, case, ft, label in runs:
        if h != last_h:
            last_h = h
            ref = build_reference(subject, inv, subject.window, h)
            span = ref.t[-1] - ref.t[0]
            print(f"h = {h * 1e3:.0f} ms, window {ref.t[0]:.3f}–{ref.t[-1]:.3f} s ({span:.3f} s)")
        walls = []
        for _ in range(repeats):
            r = simulate_case(subject.model, ref, ft, case, weights)
            walls.append(r.wall_s)
        w = float(np.median(walls))
        tr = r.traj
        state = "completed" if tr.completed else f"failed at {tr.failure_time_s:.3f} s"
        print(f"  case {case}{label}: {state:>18}  loop {w * 1e3:7.1f} ms  ×{(tr.t[-1] - tr.t[0]) / w:6.1f} real time  "
              f"{w / len(tr.t) * 1e6:5.1f} µs/step  {tr.mean_newton_iterations:.2f} Newton it/step  "
              f"{tr.residual_evaluations / len(tr.t):.2f} residuals/step"
              + (f"  vs OpenSim CMC: {OPENSIM_CMC_S / w:,.0f}× faster" if tr.completed else ""))


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"total {time.perf_counter() - t0:.1f} s")
