"""Where numba keeps gaitfd's compiled kernels: one folder per version of the package's sources.

numba checks a cached kernel against its own source file only, but a kernel inlines the constants
and callees of other modules (``toe.TOE_DAMPING`` inside ``volumetric._add_contact_forces``):
after a ``git pull`` that changes only the callee's file it would run the old code. Keying the
folder on a hash of every gaitfd source file makes any change recompile everything once.
The folder is ``$XDG_CACHE_HOME/gaitfd/numba-<hash>`` (default ``~/.cache``); a user's own
``NUMBA_CACHE_DIR`` is left as it is. Safe to delete.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path


def source_hash() -> str:
    """12 hex digits of SHA-1 over the package's .py files (relative paths and contents)."""
    root = Path(__file__).resolve().parent
    h = hashlib.sha1()
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:12]


def use_source_keyed_cache() -> None:
    """Point numba's cache at this version's folder (before any kernel module is imported)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    try:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
        folder = str(base / "gaitfd" / f"numba-{source_hash()}")
    except (OSError, RuntimeError):   # no home folder, unreadable sources: numba's default
        return
    os.environ["NUMBA_CACHE_DIR"] = folder          # also for spawned worker processes
    if "numba" in sys.modules:                      # numba read its config already
        from numba.core import config

        config.CACHE_DIR = folder
