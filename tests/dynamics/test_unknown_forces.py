"""Where the plates' force on a foot is not known (the inverse stage computes with zeros there),
grf.sto says NaN and the GRF figure draws a gap and leaves it out of its error's RMS."""

from dataclasses import replace

import numpy as np
import pytest

from gaitfd.analysis.figures.grf import _grf_figure
from gaitfd.inverse import run_inverse
from gaitfd.io.sto import read_sto
from gaitfd.results.files import write_grf

CUT_S = 1.5


def _cut(subject):
    f = subject.forces
    feet = dict(f.feet, r=np.where((f.time > CUT_S)[:, None], np.nan, f.feet["r"]))
    return replace(subject, forces=replace(f, feet=feet, valid_end_s=CUT_S))


def test_a_force_not_known_is_nan_in_the_files_and_a_gap_in_the_figure(subject_inverse, tmp_path):
    subject, full = subject_inverse
    inv = run_inverse(_cut(subject))
    after = inv.time > CUT_S + 0.01
    assert not inv.known["r"][after].any() and inv.known["r"][inv.time < CUT_S].all() and inv.known["l"].all()
    assert np.all(inv.measured["r"][after] == 0.0)                    # the stages compute with zeros
    assert full.measured["r"][after, 1].max() > 500.0                 # where the plate had a stance

    g = read_sto(write_grf(tmp_path / "grf.sto", inv))
    col = lambda n: g.data[:, g.names.index(n)]
    for name in ("r_fy", "r_fx", "r_fy_consistent"):
        np.testing.assert_array_equal(np.isnan(col(name)), ~inv.known["r"])
    assert np.isfinite(col("l_fy")).all()
    np.testing.assert_allclose(col("l_fy"), inv.measured["l"][:, 1], rtol=1e-8)

    meas = inv.unknown_as_nan(inv.measured)
    sim = {f: full.measured[f] + 10.0 * (f == "r") for f in ("r", "l")}   # 10 N off where known
    fig = _grf_figure(inv.time, meas, None, {"case 2": (inv.time, sim)}, False, subject.window, 20.0)
    texts = [t.get_text() for ax in fig.axes for t in ax.texts if "RMS" in t.get_text()]
    assert "case 2: RMS 10 N" in texts                                # not the 500-N stance after the cut
    spans = [(p.get_x(), p.get_x() + p.get_width()) for ax in fig.axes for p in ax.patches
             if p.get_label() == "plates' force not known"]
    assert len(spans) == 4                                            # the right foot's four panels
    assert spans[0][0] == pytest.approx(inv.time[~inv.known["r"]][0]) and spans[0][1] == inv.time[-1]

