"""The stick-figure GIF: frame count and timing for the fps, size, colours, camera."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image, ImageSequence

from gaitfd.analysis.animation import frame_times, stick_gif
from gaitfd.analysis.figures import SEGMENTS

RED = np.array([214, 39, 40])


def _frames(path):
    with Image.open(path) as im:
        assert im.format == "GIF"
        info = dict(im.info)
        frames = [np.asarray(f.convert("RGB")).astype(int) for f in ImageSequence.Iterator(im)]
        return im.size, info, frames


def test_frame_times_count():
    t = np.arange(0.0, 1.2 + 1e-9, 0.01)             # 1.2 s sampled at 100 Hz
    assert len(frame_times(t, 25)) == 31              # 0, 0.04, …, 1.20
    assert len(frame_times(t + 0.618, 25)) == 31
    assert len(frame_times(t[:-1], 25)) == 30         # ends at 1.19 s: 1.20 s is not shown
    assert np.allclose(np.diff(frame_times(t, 10)), 0.1)
    with pytest.raises(ValueError, match="fps"):
        frame_times(t, 0)
    with pytest.raises(ValueError, match="times"):
        frame_times(t[::-1], 25)


def test_gif_frames_size_and_colours(tmp_path, walk):
    t = walk["t"] + 0.618                             # the trial's own seconds
    out = stick_gif(tmp_path / "case2_walk.gif", SEGMENTS, walk["P"], walk["Ps"], t, fps=25,
                    title="case 2 vs reference")
    assert out == tmp_path / "case2_walk.gif"
    assert 0 < out.stat().st_size <= 2_000_000
    size, info, frames = _frames(out)
    assert size == (480, 360)
    assert len(frames) == len(frame_times(t, 25)) == 31
    assert info.get("duration") == 40                 # ms per frame at 25 fps
    assert all(int((np.abs(f - RED).sum(axis=2) < 30).sum()) > 20 for f in frames)
    assert int((frames[0] == 255).all(axis=2).mean() * 100) > 50     # a white background
    assert not np.array_equal(frames[0], frames[-1])
    assert not list(tmp_path.glob(".*tmp*"))


def test_gif_reference_only_fixed_camera(tmp_path, walk):
    t = walk["t"][:51]                                # 0.5 s
    out = stick_gif(tmp_path / "ref.gif", SEGMENTS, walk["P"][:51], None, t, fps=10,
                    follow=None)
    _, info, frames = _frames(out)
    assert len(frames) == 6 and info.get("duration") == 100
    assert all(int((np.abs(f - RED).sum(axis=2) < 30).sum()) == 0 for f in frames)


def test_gif_rejects_bad_input(tmp_path, walk):
    P, t = walk["P"], walk["t"]
    with pytest.raises(ValueError, match="times"):
        stick_gif(tmp_path / "x.gif", SEGMENTS, P, None, t[:-1])
    with pytest.raises(ValueError, match="follow"):
        stick_gif(tmp_path / "x.gif", SEGMENTS, P, None, t, follow=99)
    assert not (tmp_path / "x.gif").exists()
