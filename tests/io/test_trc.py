"""TRC reader: units, gap filling, and every malformed-file error."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from gaitfd.errors import UserError
from gaitfd.io.trc import fill_marker_gaps, read_trc
from gaitfd.io.trial import default_trial_path

SHIPPED = default_trial_path().parent / "subject01_walk.trc"


def test_shipped_trc_in_metres_on_exact_grid():
    m = read_trc(SHIPPED)
    assert m.xyz.shape == (151, 41, 3)
    assert m.rate_hz == 60.0
    assert m.names[:3] == ("R.ASIS", "L.ASIS", "V.Sacral") and m.names[-1] == "Top.Head"
    # first row of the file: 617.247620 1055.275020 170.781980 (mm)
    np.testing.assert_allclose(m.marker("R.ASIS")[0], [0.61724762, 1.05527502, 0.17078198], rtol=0, atol=1e-12)
    # the file stores 0.017, 0.033 ...; the reader returns the exact 60 Hz grid
    np.testing.assert_allclose(m.time, np.arange(151) / 60.0, rtol=0, atol=1e-12)
    assert not np.isnan(m.xyz).any()


@pytest.mark.parametrize("units,factor", [("mm", 1000.0), ("m", 1.0), ("cm", 100.0)])
def test_units_give_the_same_metres(write_trc, smooth, units, factor):
    t, names, xyz = smooth
    m = read_trc(write_trc(f"x_{units}.trc", t, names, xyz * factor, units=units))
    # 6 decimals in the file: at worst (units m) 5e-7 m of rounding
    np.testing.assert_allclose(m.xyz, xyz, rtol=0, atol=0.5e-6 / factor + 1e-12)
    assert m.rate_hz == pytest.approx(60.0)


def test_mm_and_m_files_agree(write_trc, smooth):
    t, names, xyz = smooth
    a = read_trc(write_trc("a.trc", t, names, xyz * 1000, units="mm"))
    b = read_trc(write_trc("b.trc", t, names, xyz, units="m"))
    np.testing.assert_allclose(a.xyz, b.xyz, rtol=0, atol=1e-6)


def test_unknown_units(write_trc, smooth):
    t, names, xyz = smooth
    path = write_trc("inch.trc", t, names, xyz, units="in")
    with pytest.raises(UserError) as e:
        read_trc(path)
    assert "inch.trc" in e.value.where and "'in'" in e.value.what and "mm, cm or m" in e.value.hint


def test_short_gap_is_filled_with_warning(write_trc, smooth):
    t, names, xyz = smooth
    holed = xyz.copy()
    holed[20:23, 1, :] = np.nan  # frames 21-23 of marker M2
    path = write_trc("gap3.trc", t, names, holed * 1000)
    m = read_trc(path)  # the reader reports (the subject stage warns for the markers a map uses)
    assert [name for name, _ in m.filled] == ["M2"] and "frames 21–23" in m.filled[0][1]
    assert not np.isnan(m.xyz).any()
    # a cubic spline through a smooth sine: sub-millimetre error
    assert np.max(np.abs(m.xyz[20:23, 1] - xyz[20:23, 1])) < 2e-4
    np.testing.assert_allclose(m.xyz[:, 0], xyz[:, 0], atol=1e-8)  # other markers untouched


def test_long_gap_stays_missing_not_an_error(write_trc, smooth):
    """A marker nothing may need (say an unlabelled '*3') must not block the file: long gaps stay
    NaN; the subject stage fills or names the markers the map uses."""
    t, names, xyz = smooth
    holed = xyz.copy()
    holed[10:30, 2, 0] = np.nan  # only X missing still makes the marker missing
    holed[40:42, 2, :] = np.nan  # a short gap of the same marker is still filled
    m = read_trc(write_trc("gap20.trc", t, names, holed * 1000))
    assert np.isnan(m.xyz[10:30, 2]).all() and np.isfinite(m.xyz[40:42, 2]).all()
    np.testing.assert_allclose(m.marker("M1"), xyz[:, 0], atol=1e-8)


def test_header_with_runs_of_tabs(write_trc, smooth, tmp_path):
    """OpenSim's own TRC files separate the header fields by double tabs."""
    t, names, xyz = smooth
    text = write_trc("single.trc", t, names, xyz * 1000).read_text().splitlines()
    text[1] = text[1].replace("\t", "\t\t")
    text[2] = text[2].replace("\t", "\t\t")
    path = tmp_path / "double.trc"
    path.write_text("\n".join(text) + "\n")
    m = read_trc(path)
    assert m.rate_hz == pytest.approx(60.0)
    np.testing.assert_allclose(m.xyz, xyz, atol=1e-8)


def test_entirely_empty_marker_is_kept_as_nan(write_trc, smooth):
    t, names, xyz = smooth
    holed = xyz.copy()
    holed[:, 2, :] = np.nan  # the last marker: only tabs at the end of every row
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = read_trc(write_trc("empty_marker.trc", t, names, holed * 1000, trailing_tab=False))
    assert np.isnan(m.marker("M3")).all()
    np.testing.assert_allclose(m.marker("M1"), xyz[:, 0], atol=1e-8)


def test_edge_gap_extrapolated(smooth):
    t, names, xyz = smooth
    holed = xyz.copy()
    holed[:2, 0, :] = np.nan
    with pytest.warns(UserWarning, match="edge gaps extrapolated"):
        out = fill_marker_gaps(t, names, holed, where="x.trc")
    assert np.max(np.abs(out[:2, 0] - xyz[:2, 0])) < 2e-3


def test_truncated_last_row(write_trc, smooth, tmp_path):
    t, names, xyz = smooth
    path = write_trc("cut.trc", t, names, xyz * 1000)
    text = path.read_text()
    path.write_text(text[: len(text) - 40])  # the last row loses its last cells
    with pytest.raises(UserError) as e:
        read_trc(path)
    assert "cut.trc" in e.value.where and "columns" in e.value.what and "truncated" in e.value.hint


def test_fewer_frames_than_numframes(write_trc, smooth):
    t, names, xyz = smooth
    path = write_trc("short.trc", t, names, xyz * 1000, num_frames=100)
    with pytest.raises(UserError) as e:
        read_trc(path)
    assert "short.trc" in e.value.where and "NumFrames = 100" in e.value.what and "60 data rows" in e.value.what


def test_a_stretch_cut_out_with_its_header_left_as_it_was(write_trc, smooth):
    """OpenSim's own example walk_free_01.trc: NumFrames = 900, frames 185–257 (OpenSim reads it)."""
    t, names, xyz = smooth
    path = write_trc("cut_out.trc", t, names, xyz * 1000, num_frames=900)
    lines = path.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("1\t"))
    lines[k:] = [f"{int(line.split(chr(9))[0]) + 184}\t" + line.split("\t", 1)[1] for line in lines[k:]]
    path.write_text("\n".join(lines) + "\n")
    with pytest.warns(UserWarning, match="NumFrames = 900 but the file holds frames 185–244 \\(60 rows"):
        m = read_trc(path)
    assert m.xyz.shape == (60, 3, 3)
    np.testing.assert_allclose(m.xyz, xyz, atol=1e-6)


def test_binary_file(tmp_path):
    path = tmp_path / "walk.trc"
    path.write_bytes(b"\x00\x01\x02C3D\x00" * 50)
    with pytest.raises(UserError) as e:
        read_trc(path)
    assert e.value.where.endswith("walk.trc") and "binary" in e.value.what


def test_undecodable_file(tmp_path):
    path = tmp_path / "latin.trc"
    path.write_bytes(b"PathFileType\t4\t\xe9\xff\xfe\n")
    with pytest.raises(UserError) as e:
        read_trc(path)
    assert "latin.trc" in e.value.where and "UTF-8" in e.value.what


def test_empty_and_missing_file(tmp_path):
    path = tmp_path / "empty.trc"
    path.write_text("\n \n")
    with pytest.raises(UserError) as e:
        read_trc(path)
    assert "empty.trc" in e.value.where and e.value.what == "file is empty"
    with pytest.raises(UserError) as e:
        read_trc(tmp_path / "nope.trc")
    assert "nope.trc" in e.value.where and e.value.what == "file not found"


def test_non_monotonic_time(write_trc, smooth):
    t, names, xyz = smooth
    t = t.copy()
    t[30] = t[28]
    path = write_trc("back.trc", t, names, xyz * 1000, rate=60.0)
    with pytest.raises(UserError) as e:
        read_trc(path)
    # header lines 1-5, a blank line 6, frame 31 is on line 37
    assert "back.trc" in e.value.where and "not increasing: line 37" in e.value.what


def test_no_markers(tmp_path):
    path = tmp_path / "none.trc"
    path.write_text("PathFileType\t4\t(X/Y/Z)\tnone.trc\n"
                    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n60\t60\t2\t0\tmm\n"
                    "Frame#\tTime\t\n\t\t\n\n1\t0\n2\t0.0167\n")
    with pytest.raises(UserError) as e:
        read_trc(path)
    assert "none.trc" in e.value.where and "no markers" in e.value.what


def test_not_a_number_cell(write_trc, smooth):
    t, names, xyz = smooth
    path = write_trc("bad.trc", t, names, xyz * 1000)
    lines = path.read_text().splitlines()
    cells = lines[10].split("\t")
    cells[5] = "12,5"
    lines[10] = "\t".join(cells)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(UserError) as e:
        read_trc(path)
    assert "line 11: marker M2 X = '12,5' is not a number" in e.value.what


def test_last_number_cut_short(write_trc, smooth):
    t, names, xyz = smooth
    path = write_trc("cut2.trc", t, names, xyz * 1000)  # every row ends with a tab
    path.write_text(path.read_text()[:-4])  # drop "\n", the trailing tab and two digits
    with pytest.raises(UserError) as e:
        read_trc(path)
    assert e.value.what == "line 66: the last row is shorter than the others" and "truncated" in e.value.hint


def test_subject_prefix_is_dropped(write_trc, smooth):
    t, names, xyz = smooth
    m = read_trc(write_trc("nexus.trc", t, ["Bob:" + n for n in names], xyz * 1000.0))
    assert m.names == tuple(names)
    np.testing.assert_allclose(m.xyz, xyz, atol=1e-9)
    with pytest.raises(UserError, match="2 subject prefixes"):
        read_trc(write_trc("two.trc", t, ["Bob:M1", "Ann:M2", "M3"], xyz * 1000.0))


def test_marker_at_the_origin_is_missing(write_trc, smooth):
    """Some exporters write a missing marker as 0, 0, 0: a short run of them is filled like a gap."""
    t, names, xyz = smooth
    raw = xyz * 1000.0
    raw[20:23, 1] = 0.0
    m = read_trc(write_trc("zeros.trc", t, names, raw))
    assert [name for name, _ in m.filled] == ["M2"] and "frames 21–23" in m.filled[0][1]
    assert np.max(np.abs(m.xyz[20:23, 1] - xyz[20:23, 1])) < 2e-4
