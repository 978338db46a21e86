"""gaitfd: underactuated control-based forward dynamics of captured human gait.

``gaitfd.run_trial(path, cases=(1, 2, 3), out=None)`` runs a trial and returns its results
(:mod:`gaitfd.api`); the stages are in their own modules (``gaitfd.subject``, ``gaitfd.inverse``,
``gaitfd.simulate``, …).
"""

__version__ = "0.1.0"

from ._numba_cache import use_source_keyed_cache

use_source_keyed_cache()


def __getattr__(name):  # imported on use: `import gaitfd` and the CLI's --help stay fast
    if name in ("run_trial", "TrialRun"):
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'gaitfd' has no attribute {name!r}")
