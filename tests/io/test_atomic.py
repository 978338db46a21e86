"""Atomic writes leave either the old file or the complete new one, never a temp file."""

from __future__ import annotations

import os
import stat

import pytest

from gaitfd.io.atomic import atomic_path, atomic_write_bytes, atomic_write_text


def test_write_text_and_bytes_replace_and_leave_no_temp(tmp_path):
    path = tmp_path / "a.txt"
    path.write_text("old")
    atomic_write_text(path, "new ✓\n")
    assert path.read_text(encoding="utf-8") == "new ✓\n"
    atomic_write_bytes(path, b"\x00\x01")
    assert path.read_bytes() == b"\x00\x01"
    assert os.listdir(tmp_path) == ["a.txt"]
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask  # not mkstemp's 0600


def test_atomic_path_renames_on_success_keeps_suffix(tmp_path):
    path = tmp_path / "fig.png"
    with atomic_path(path) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".png" and tmp != path
        tmp.write_bytes(b"png")
        assert not path.exists()
    assert path.read_bytes() == b"png"
    assert os.listdir(tmp_path) == ["fig.png"]


def test_atomic_path_deletes_temp_on_error_and_keeps_old(tmp_path):
    path = tmp_path / "report.txt"
    path.write_text("old")
    with pytest.raises(RuntimeError, match="boom"):
        with atomic_path(path) as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == ["report.txt"]
