"""CMA-ES (pycma, Hansen's reference implementation) behind the ``AskTell`` protocol of
:mod:`gaitfd.calibrate.optimize`.

Checkpoints without pickle: pycma's state is not plain data, but pycma is deterministic given its
seed and the costs it is told. ``state_dict`` therefore keeps every generation's population and
costs (plain arrays), and ``from_state`` rebuilds the strategy from the seed and *replays* the
recorded ask/tell rounds (checking that every re-asked population equals the recorded one), which
puts it back bit-identically without evaluating anything. pycma draws from NumPy's global
``np.random``; the wrapper keeps its own copy of that generator's state and swaps it in around
each ``ask``, so other code using ``np.random`` in between cannot change the search.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import UserError


@dataclass(frozen=True)
class CMAConfig:
    """x0 (n,) start, sigma0 initial step (in x units), lower/upper (n,) bounds, popsize (None:
    pycma's default 4 + ⌊3 ln n⌋), generations (ask/tell rounds), seed (≥ 0)."""

    x0: Any
    sigma0: float
    lower: Any
    upper: Any
    popsize: int | None = None
    generations: int = 30
    seed: int = 0

    def __post_init__(self):
        for name in ("generations", "seed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise UserError(name, f"must be an integer, got {v!r}")
        if self.generations < 1:
            raise UserError("generations", f"must be at least 1, got {self.generations}")
        if self.seed < 0:
            raise UserError("seed", f"must be >= 0, got {self.seed}")
        if self.popsize is not None and (isinstance(self.popsize, bool) or int(self.popsize) < 2):
            raise UserError("popsize", f"must be an integer >= 2, got {self.popsize!r}")


class CMAES:
    """pycma's ``CMAEvolutionStrategy`` as an ``AskTell`` optimiser (kind "cmaes")."""

    kind = "cmaes"

    def __init__(self, config: CMAConfig):
        import cma

        self.config = config
        self.max_generations = int(config.generations)
        self.generation = 0
        opts = {"seed": int(config.seed) + 1,  # pycma treats seed 0 as "random"
                "bounds": [list(np.asarray(config.lower, float)), list(np.asarray(config.upper, float))],
                "verbose": -9, "tolfun": 0.0, "tolx": 0.0, "tolfunhist": 0.0, "tolstagnation": 10**9}
        if config.popsize is not None:
            opts["popsize"] = int(config.popsize)
        saved = np.random.get_state()
        try:
            self._es = cma.CMAEvolutionStrategy(np.asarray(config.x0, float), float(config.sigma0), opts)
            self._rng = np.random.get_state()
        finally:
            np.random.set_state(saved)
        self._X: list[np.ndarray] = []
        self._f: list[np.ndarray] = []
        self._asked = None
        self._best = (None, np.inf)

    def ask(self) -> np.ndarray:
        if self._asked is not None:
            raise RuntimeError("ask() called twice without tell()")
        saved = np.random.get_state()
        try:
            np.random.set_state(self._rng)
            X = np.array(self._es.ask(), dtype=np.float64)
            self._rng = np.random.get_state()
        finally:
            np.random.set_state(saved)
        self._asked = X
        return X.copy()

    def tell(self, X: np.ndarray, f: np.ndarray) -> None:
        if self._asked is None or not np.array_equal(np.asarray(X), self._asked):
            raise ValueError("tell(X, f): X must be the population ask() returned")
        f = np.asarray(f, dtype=np.float64).ravel()
        f_cma = np.where(np.isfinite(f), f, 1e300)
        self._es.tell(list(self._asked), list(f_cma))
        self._X.append(self._asked)
        self._f.append(f)
        self._asked = None
        self.generation += 1
        i = int(np.argmin(f_cma))
        if f_cma[i] < self._best[1]:
            self._best = (X[i].copy(), float(f_cma[i]))

    def stop(self) -> bool:
        return self.generation >= self.max_generations

    @property
    def best(self):
        return self._best

    @property
    def mean(self) -> np.ndarray:
        return np.array(self._es.mean, float)

    def state_dict(self) -> dict:
        if self._asked is not None:
            raise RuntimeError("state_dict() between ask() and tell()")
        c = self.config
        state = {"config": {"x0": np.asarray(c.x0, float), "sigma0": float(c.sigma0),
                            "lower": np.asarray(c.lower, float), "upper": np.asarray(c.upper, float),
                            "popsize": -1 if c.popsize is None else int(c.popsize), "seed": int(c.seed)},
                 "generation": self.generation}
        for k, (X, f) in enumerate(zip(self._X, self._f)):
            state[f"X{k}"] = X
            state[f"f{k}"] = f
        return state

    @classmethod
    def from_state(cls, state: dict, config: CMAConfig) -> "CMAES":
        sc = state["config"]
        same = (np.array_equal(sc["x0"], np.asarray(config.x0, float)) and sc["sigma0"] == config.sigma0
                and np.array_equal(sc["lower"], np.asarray(config.lower, float))
                and np.array_equal(sc["upper"], np.asarray(config.upper, float))
                and sc["seed"] == config.seed
                and sc["popsize"] == (-1 if config.popsize is None else int(config.popsize)))
        if not same:
            raise UserError("checkpoint", "was written with other CMA-ES settings (seed, popsize or bounds)",
                            "use the same settings, or run without --resume")
        opt = cls(config)
        for k in range(int(state["generation"])):
            X = opt.ask()
            if not np.array_equal(X, np.asarray(state[f"X{k}"])):
                raise UserError("checkpoint", f"generation {k} does not replay identically",
                                "delete the checkpoint and run again")
            opt.tell(X, np.asarray(state[f"f{k}"]))
        return opt
