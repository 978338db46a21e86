"""The windows the calibrations simulate per candidate: the analysis window and the longest
measured one, capped for long records."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from gaitfd.calibration_stages import MAX_TUNING_S, tuning_windows


def subject(window, longest, record_s=60.0):
    forces = SimpleNamespace(valid_start_s=0.0, valid_end_s=record_s, events=None)
    return SimpleNamespace(forces=forces, time=np.linspace(0.0, record_s, 11), window=window,
                           inputs={"window": {"longest_measured_s": list(longest)}})


def test_a_long_record_is_tuned_on_its_first_seconds():
    wins = tuning_windows(subject((0.6, 1.8), (0.6, 59.4)))
    assert wins == [(0.6, 1.8), (0.6, pytest.approx(0.6 + MAX_TUNING_S))]


def test_a_short_record_keeps_its_longest_window_and_one_cycle_only_its_own():
    assert tuning_windows(subject((0.618, 1.852), (0.618, 2.459), 2.5)) == [(0.618, 1.852), (0.618, 2.459)]
    assert tuning_windows(subject((0.618, 1.852), (0.618, 1.88), 2.5)) == [(0.618, 1.852)]
