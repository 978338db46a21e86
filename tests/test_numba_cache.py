"""gaitfd's compiled kernels are cached per version of its sources (gaitfd._numba_cache)."""

import os
import subprocess
import sys

from gaitfd import _numba_cache


def test_the_kernels_cache_under_a_folder_named_by_the_sources_hash():
    from gaitfd.contact.volumetric import _add_contact_forces

    folder = os.environ["NUMBA_CACHE_DIR"]
    assert folder.endswith("numba-" + _numba_cache.source_hash())
    assert _add_contact_forces._cache._cache_path.startswith(folder)


def test_the_hash_follows_every_source_file(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    (pkg / "contact").mkdir(parents=True)
    (pkg / "_numba_cache.py").write_text("")
    (pkg / "contact" / "toe.py").write_text("TOE_DAMPING = 0.25\n")
    monkeypatch.setattr(_numba_cache, "__file__", str(pkg / "_numba_cache.py"))
    a = _numba_cache.source_hash()
    (pkg / "contact" / "toe.py").write_text("TOE_DAMPING = 0.5\n")       # a callee's constant
    assert _numba_cache.source_hash() != a


def test_a_users_own_cache_folder_is_kept(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "mine")}
    out = subprocess.run([sys.executable, "-c", "import gaitfd, os; print(os.environ['NUMBA_CACHE_DIR'])"],
                         env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert out == str(tmp_path / "mine")
