"""The optimisation loop, written once for every population optimiser (GA here, CMA-ES elsewhere).

Protocol (``AskTell``, after pycma's ``ask``/``tell``): an optimiser proposes a population with
``ask() -> X (k, n)``, is told the costs with ``tell(X, f)``, says when it is done with ``stop()``,
keeps its best point in ``best -> (x, f)``, counts completed generations in ``generation`` (one
generation = one ask/tell round, the initial population included) against ``max_generations``, and
can be checkpointed: ``state_dict()`` returns plain data (NumPy arrays and JSON scalars, lists,
dicts — the RNG state included) and ``cls.from_state(state, config)`` rebuilds it, identical, with
a possibly larger generation budget taken from ``config``. Nothing user-supplied is ever pickled.

``minimize(objective, cls, config, ...)`` runs the loop: ask, evaluate through an ``Evaluator``
(serial, local processes or Dask: same numbers on each), tell, record the history, write the
checkpoint (atomically, after every generation), report progress (a rich progress bar on a
terminal, one log line per generation otherwise). With ``resume=True`` and an existing checkpoint
it continues from there and ends bit-identical to an uninterrupted run with the same seed.

Checkpoint file: an ``.npz`` (``np.load(..., allow_pickle=False)`` reads it) holding every array of
the state under its key path ("optimizer/pop_X") and one JSON text entry ``__meta__`` with the
rest (format version, optimiser kind, the objective's fingerprint, scalars, RNG state).
"""

from __future__ import annotations

import io
import json
import logging
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from gaitfd.errors import UserError
from gaitfd.io.atomic import atomic_write_bytes

from .parallel import Evaluator

log = logging.getLogger("gaitfd.calibrate")

CHECKPOINT_FORMAT = 1
_META = "__meta__"


# --------------------------------------------------------------------------------------------
# the protocol
# --------------------------------------------------------------------------------------------

@runtime_checkable
class AskTell(Protocol):
    """What ``minimize`` needs from an optimiser (see the module docstring)."""

    kind: str               # class attribute, e.g. "ga"; stored in checkpoints
    generation: int         # completed ask/tell rounds
    max_generations: int

    def ask(self) -> np.ndarray: ...

    def tell(self, X: np.ndarray, f: np.ndarray) -> None: ...

    def stop(self) -> bool: ...

    @property
    def best(self) -> tuple[np.ndarray, float]: ...

    def state_dict(self) -> dict[str, Any]: ...

    # @classmethod from_state(cls, state: dict, config) -> "AskTell"


# --------------------------------------------------------------------------------------------
# checkpoints: NPZ of arrays + one JSON entry
# --------------------------------------------------------------------------------------------

def _split(tree: dict, prefix: str, arrays: dict) -> dict:
    """The JSON part of ``tree``; its arrays go to ``arrays`` under their '/'-joined key path."""
    out = {}
    for key, v in tree.items():
        if not isinstance(key, str) or "/" in key or key == _META:
            raise ValueError(f"state key {key!r}: keys must be strings without '/'")
        path = f"{prefix}{key}"
        if isinstance(v, np.ndarray):
            if v.dtype == object:
                raise ValueError(f"state {path}: object arrays cannot be checkpointed")
            arrays[path] = v
        elif isinstance(v, dict):
            out[key] = _split(v, path + "/", arrays)
        elif isinstance(v, (np.integer, np.floating, np.bool_)):
            out[key] = v.item()
        else:
            out[key] = v
    return out


def _join(meta: dict, arrays: dict) -> dict:
    for path, a in arrays.items():
        node = meta
        *parents, leaf = path.split("/")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = a
    return meta


def write_checkpoint(path: str | Path, state: dict) -> Path:
    """Write ``state`` (nested dicts of arrays and JSON data) to ``path`` atomically."""
    arrays: dict[str, np.ndarray] = {}
    meta = _split(state, "", arrays)
    text = json.dumps(meta, sort_keys=True, allow_nan=True)
    buf = io.BytesIO()
    np.savez(buf, **{_META: np.array(text)}, **arrays)
    return atomic_write_bytes(path, buf.getvalue())


def read_checkpoint(path: str | Path) -> dict:
    """The state written by ``write_checkpoint`` (UserError if the file is not one)."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, EOFError) as exc:
        raise UserError(str(path), f"not a gaitfd checkpoint: {exc}",
                        "delete it, or run without --resume") from None
    if _META not in arrays:
        raise UserError(str(path), "not a gaitfd checkpoint (no metadata)",
                        "delete it, or run without --resume")
    meta = json.loads(str(arrays.pop(_META)[()]))
    return _join(meta, arrays)


# --------------------------------------------------------------------------------------------
# progress: a rich bar on a terminal, a log line per generation elsewhere
# --------------------------------------------------------------------------------------------

class _Progress:
    def __init__(self, label: str, total: int, done: int, show: bool | None):
        self.label = label
        self.total = total
        self.t0 = time.perf_counter()
        self.done0 = done
        self.bar = None
        if show is None:
            show = sys.stderr.isatty()
        if show:
            from rich.console import Console
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                       TimeElapsedColumn, TimeRemainingColumn)
            self.bar = Progress(
                TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                TextColumn("gen · best {task.fields[best]}"), TimeElapsedColumn(),
                TextColumn("ETA"), TimeRemainingColumn(), console=Console(stderr=True),
                transient=False)
            self.task = self.bar.add_task(label, total=total, completed=done, best="–")
            self.bar.start()

    def update(self, generation: int, best: float, evaluations: int) -> None:
        if self.bar is not None:
            self.bar.update(self.task, completed=generation, best=f"{best:.6g}")
            return
        elapsed = time.perf_counter() - self.t0
        run = generation - self.done0
        step = max(1, self.total // 10)  # about ten log lines per run, plus the last generation
        if generation % step and generation != self.total and run != 1:
            return
        eta = elapsed / run * (self.total - generation) if run > 0 else float("nan")
        log.info("%s: generation %d/%d, best cost %.6g, %d evaluations, %.1f s elapsed, "
                 "ETA %.0f s", self.label, generation, self.total, best, evaluations, elapsed, eta)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()
            self.bar = None


# --------------------------------------------------------------------------------------------
# the loop
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class OptimizeResult:
    """x (n,) the best point and f its cost; generations completed; evaluations made (all
    generations, also those before a resume); history: per generation arrays ``best`` (best cost
    so far), ``gen_best`` and ``gen_mean`` (that generation's best and mean), ``evaluations``
    (cumulative); resumed_from: the generation a resumed run started at (0: fresh); wall_s: this
    call's wall time (s)."""

    x: np.ndarray
    f: float
    generations: int
    evaluations: int
    history: dict[str, np.ndarray]
    resumed_from: int = 0
    wall_s: float = 0.0
    kind: str = ""
    extra: dict = field(default_factory=dict)


_HISTORY = ("best", "gen_best", "gen_mean", "evaluations")


def _fingerprint(objective) -> str:
    fp = getattr(objective, "fingerprint", None)
    return str(fp()) if callable(fp) else ""


def minimize(objective: Callable[[np.ndarray], float], optimizer_cls, config, *,
             evaluator: Evaluator | None = None, checkpoint: str | Path | None = None,
             resume: bool = False, progress: bool | None = None,
             label: str = "optimising") -> OptimizeResult:
    """Minimise ``objective`` with ``optimizer_cls(config)`` (an ``AskTell``).

    evaluator: how populations are evaluated (default: serial); checkpoint: file written after
    every generation; resume: continue from ``checkpoint`` if it exists (else start fresh);
    progress: True/False, or None for a bar only on a terminal.
    """
    t0 = time.perf_counter()
    own = evaluator is None
    evaluator = Evaluator(workers=1) if own else evaluator
    fingerprint = _fingerprint(objective)
    hist = {k: [] for k in _HISTORY}
    opt = None
    if resume and checkpoint is not None and Path(checkpoint).exists():
        state = read_checkpoint(checkpoint)
        where = str(checkpoint)
        if state.get("format") != CHECKPOINT_FORMAT or state.get("kind") != optimizer_cls.kind:
            raise UserError(where, f"checkpoint of kind {state.get('kind')!r} (format "
                            f"{state.get('format')!r}), expected {optimizer_cls.kind!r}",
                            "delete it, or run without --resume")
        if state.get("fingerprint", "") != fingerprint:
            raise UserError(where, "checkpoint was written for a different problem (trial, "
                            "targets or bounds differ)", "delete it, or run without --resume")
        opt = optimizer_cls.from_state(state["optimizer"], config)
        hist = {k: list(np.asarray(state["history"][k])) for k in _HISTORY}
        log.info("%s: resuming from %s at generation %d", label, checkpoint, opt.generation)
    elif resume and checkpoint is not None:
        log.info("%s: no checkpoint at %s; starting from scratch", label, checkpoint)
    if opt is None:
        opt = optimizer_cls(config)
    resumed_from = opt.generation
    evaluations = int(hist["evaluations"][-1]) if hist["evaluations"] else 0
    bar = _Progress(label, opt.max_generations, opt.generation, progress)
    try:
        while not opt.stop():
            X = opt.ask()
            f = evaluator.map(objective, X)
            opt.tell(X, f)
            evaluations += X.shape[0]
            finite = f[np.isfinite(f)]
            hist["best"].append(opt.best[1])
            hist["gen_best"].append(float(f.min()) if f.size else np.inf)
            hist["gen_mean"].append(float(finite.mean()) if finite.size else np.inf)
            hist["evaluations"].append(evaluations)
            if checkpoint is not None:
                write_checkpoint(checkpoint, {
                    "format": CHECKPOINT_FORMAT, "kind": opt.kind, "fingerprint": fingerprint,
                    "optimizer": opt.state_dict(),
                    "history": {"best": np.array(hist["best"], float),
                                "gen_best": np.array(hist["gen_best"], float),
                                "gen_mean": np.array(hist["gen_mean"], float),
                                "evaluations": np.array(hist["evaluations"], np.int64)}})
            bar.update(opt.generation, opt.best[1], evaluations)
    finally:
        bar.close()
        if own:
            evaluator.close()
    x, fbest = opt.best
    history = {k: np.array(hist[k], np.int64 if k == "evaluations" else float) for k in _HISTORY}
    return OptimizeResult(np.array(x, float), float(fbest), opt.generation, evaluations, history,
                          resumed_from, time.perf_counter() - t0, opt.kind)


# --------------------------------------------------------------------------------------------
# the genetic algorithm: pymoo's GA behind ask/tell
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class GAConfig:
    """pymoo GA settings: bounds lower/upper (n,), popsize, generations (ask/tell rounds, the
    initial random population included), seed; SBX crossover (eta_crossover, prob_crossover) and
    polynomial mutation (eta_mutation) as pymoo's defaults; binary tournament selection and
    (μ + λ) fitness survival (elitist)."""

    lower: Any
    upper: Any
    popsize: int = 100
    generations: int = 100
    seed: int = 0
    eta_crossover: float = 15.0
    prob_crossover: float = 0.9
    eta_mutation: float = 20.0

    def __post_init__(self):
        lo = np.array(self.lower, float).ravel()
        hi = np.array(self.upper, float).ravel()
        if lo.shape != hi.shape or lo.size == 0 or not np.all(hi > lo):
            raise ValueError("GAConfig: lower and upper must have the same size and lower < upper")
        for name in ("popsize", "generations", "seed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise UserError(name, f"must be an integer, got {v!r}")
        if self.popsize < 4:
            raise UserError("popsize", f"must be at least 4, got {self.popsize}")
        if self.generations < 1:
            raise UserError("generations", f"must be at least 1, got {self.generations}")
        if self.seed < 0:
            raise UserError("seed", f"must be >= 0, got {self.seed}")
        lo.setflags(write=False)
        hi.setflags(write=False)
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)


def _pymoo():
    from pymoo.config import Config
    Config.warnings["not_compiled"] = False
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.core.evaluator import Evaluator as PymooEvaluator
    from pymoo.core.population import Population
    from pymoo.core.problem import Problem
    from pymoo.core.termination import NoTermination
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.problems.static import StaticProblem
    return GA, PymooEvaluator, Population, Problem, NoTermination, SBX, PM, StaticProblem


class GeneticAlgorithm:
    """pymoo 0.6's ``GA`` driven through ask/tell, checkpointable without pickle.

    pymoo 0.6.2 draws every random number of the GA (sampling, tournament, SBX, PM) from one
    ``np.random.Generator`` (``algorithm.random_state``, seeded by ``setup(problem, seed=...)``)
    and the rest of its state is the current population (X, F, in order) and the generation
    counter. ``state_dict`` saves exactly that (the PCG64 state as JSON integers) and
    ``from_state`` rebuilds a GA with the same configuration and puts it back, so a resumed run
    continues bit-identically (checked by the tests). The cost is told through pymoo's
    ``StaticProblem``; termination is ours (``max_generations``), pymoo's is switched off.
    """

    kind = "ga"

    def __init__(self, config: GAConfig):
        GA, _, _, Problem, NoTermination, SBX, PM, _ = _pymoo()
        self.config = config
        self.max_generations = int(config.generations)
        self.generation = 0
        self._problem = Problem(n_var=config.lower.size, n_obj=1, xl=config.lower,
                                xu=config.upper, vtype=float)
        self._algo = GA(pop_size=config.popsize, eliminate_duplicates=True,
                        crossover=SBX(eta=config.eta_crossover, prob=config.prob_crossover),
                        mutation=PM(eta=config.eta_mutation))
        self._algo.setup(self._problem, seed=int(config.seed), termination=NoTermination(),
                         verbose=False)
        self._asked = None
        self._best_x = None
        self._best_f = np.inf

    # ---- ask / tell --------------------------------------------------------------------------
    def ask(self) -> np.ndarray:
        if self._asked is not None:
            raise RuntimeError("ask() called twice without tell()")
        pop = self._algo.ask()
        if pop is None or len(pop) == 0:   # pymoo could not make new (unique) offspring
            self._asked = None
            return np.empty((0, self.config.lower.size))
        self._asked = pop
        return np.array(pop.get("X"), dtype=np.float64)

    def tell(self, X: np.ndarray, f: np.ndarray) -> None:
        _, PymooEvaluator, _, _, _, _, _, StaticProblem = _pymoo()
        pop = self._asked
        f = np.asarray(f, dtype=np.float64).ravel()
        if pop is None:
            if len(X) == 0:        # nothing asked: count the (empty) generation and go on
                self.generation += 1
                return
            raise RuntimeError("tell() without ask()")
        if not np.array_equal(np.asarray(X), pop.get("X")) or f.shape != (len(pop),):
            raise ValueError("tell(X, f): X must be the population ask() returned, f one cost each")
        f = np.where(np.isfinite(f), f, np.inf)
        PymooEvaluator().eval(StaticProblem(self._problem, F=f[:, None]), pop)
        self._algo.tell(infills=pop)
        self._asked = None
        self.generation += 1
        i = int(np.argmin(f))
        if f[i] < self._best_f:
            self._best_f = float(f[i])
            self._best_x = np.array(X[i], dtype=np.float64)

    def stop(self) -> bool:
        return self.generation >= self.max_generations

    @property
    def best(self) -> tuple[np.ndarray, float]:
        return self._best_x, self._best_f

    # ---- checkpoints -------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        if self._asked is not None:
            raise RuntimeError("state_dict() between ask() and tell()")
        c = self.config
        state = {
            "config": {"popsize": c.popsize, "seed": c.seed, "eta_crossover": c.eta_crossover,
                       "prob_crossover": c.prob_crossover, "eta_mutation": c.eta_mutation,
                       "lower": np.array(c.lower), "upper": np.array(c.upper)},
            "generation": self.generation,
            "n_iter": self._algo.n_iter if self._algo.n_iter is not None else 0,
            "rng": self._algo.random_state.bit_generator.state,
            "best_f": self._best_f,
        }
        if self._best_x is not None:
            state["best_x"] = self._best_x.copy()
        if self._algo.is_initialized:
            X, F = self._algo.pop.get("X", "F")
            state["pop_X"] = np.array(X, np.float64)
            state["pop_F"] = np.array(F, np.float64).ravel()
        return state

    @classmethod
    def from_state(cls, state: dict, config: GAConfig) -> "GeneticAlgorithm":
        """Rebuild from ``state_dict()``; ``config`` must match it except for ``generations``."""
        _, PymooEvaluator, Population, _, _, _, _, StaticProblem = _pymoo()
        sc = state["config"]
        same = (sc["popsize"] == config.popsize and sc["seed"] == config.seed
                and sc["eta_crossover"] == config.eta_crossover
                and sc["prob_crossover"] == config.prob_crossover
                and sc["eta_mutation"] == config.eta_mutation
                and np.array_equal(sc["lower"], config.lower)
                and np.array_equal(sc["upper"], config.upper))
        if not same:
            raise UserError("checkpoint", "was written with other GA settings (seed, popsize or "
                            "bounds)", "use the same settings, or run without --resume")
        self = cls(config)
        algo = self._algo
        self.generation = int(state["generation"])
        algo.random_state.bit_generator.state = state["rng"]
        self._best_f = float(state["best_f"])
        self._best_x = np.array(state["best_x"], np.float64) if "best_x" in state else None
        if "pop_X" in state:
            pop = Population.new(X=np.array(state["pop_X"], np.float64))
            F = np.array(state["pop_F"], np.float64)[:, None]
            PymooEvaluator().eval(StaticProblem(self._problem, F=F), pop)
            algo.pop = pop
            algo.is_initialized = True
            algo.n_iter = int(state["n_iter"])
            algo._set_optimum()
        return self
