"""The per-robot optimiser interface shared by every algorithm.

One ``Agent`` is the optimiser state of one robot (one or more particles). The
same calls drive it inside the ROS learner node and in the in-process runner::

    while not finished:
        while (task := agent.next_task()) is not None:      # evaluations of this round
            agent.tell(task, evaluate(task.position))
        msg = agent.share()                                 # broadcast to neighbours
        inbox = <neighbours' messages for (agent.iteration, agent.round)>
        if agent.absorb(inbox):                             # True: iteration finished,
            record = agent.record()                         # positions already updated

Fitness is always *maximised*. All randomness comes from the injected generator.
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import InitVar, asdict, dataclass, fields
from typing import Any

import numpy as np

from ..protocol import CandidateId, ShareMessage
from ..schema import (BA_ATTRACTIONS, CONFIRM_ALGORITHMS, NEIGHBOURHOODS,  # noqa: F401
                      KEY, VELOCITY_FORMS, check_fields, key, optimiser_rule_broken)


@dataclass
class EvalTask:
    id: CandidateId
    position: np.ndarray          # shape (D,)


@dataclass(frozen=True)
class OptimiserConfig:
    """Algorithm parameters (names follow Di Mario Table I/II and the lecture). A field
    declared with ``key`` holds that experiment key (default, range: the schema)."""

    algorithm: str = key('optimiser.algorithm')
    dim: int = 24
    n_robots: int = key('robots')
    population: int = key('optimiser.population')   # Np; 0: max(dim, n_robots) (Di Mario Eq. 6)
    w: float = key('optimiser.w')                    # inertia
    pw: float = key('optimiser.pw')                  # personal weight
    nw: float = key('optimiser.nw')                  # neighbourhood weight
    vmax: float = key('optimiser.vmax')
    init_low: float = key('optimiser.init_low')
    init_high: float = key('optimiser.init_high')
    neighbourhood: str = key('optimiser.neighbourhood')
    pugh_rule: bool = key('optimiser.pugh_rule')     # neighbour best replaces own only if better
    own_particles_neighbours: bool = key('optimiser.own_particles_neighbours')
    reevaluations: int = key('optimiser.reevaluations')   # pso_nr: per iteration
    rep_k: int = key('optimiser.rep_k')              # pso_rep: samples averaged per evaluation
    ocba_n0: int = key('optimiser.ocba_n0')          # pso_ocba: initial samples of a new position
    ocba_delta: int = key('optimiser.ocba_delta')    # samples allocated per OCBA step
    ocba_budget: int = key('optimiser.ocba_budget')  # evaluations per particle per iteration
    ga_crossover: float = key('optimiser.ga_crossover')
    ga_mutation: float = key('optimiser.ga_mutation')
    ga_mutation_range: float = key('optimiser.ga_mutation_range')
    ba_fmin: float = key('optimiser.ba_fmin')
    ba_fmax: float = key('optimiser.ba_fmax')
    ba_alpha: float = key('optimiser.ba_alpha')
    ba_gamma: float = key('optimiser.ba_gamma')
    ba_loudness: float = key('optimiser.ba_loudness')
    ba_pulse_rate: float = key('optimiser.ba_pulse_rate')
    ba_attraction: str = key('optimiser.ba_attraction')
    gwo_a0: float = key('optimiser.gwo_a0')
    velocity_form: str = key('optimiser.velocity_form')
    homogeneous: bool = key('optimiser.homogeneous')   # all robots evaluate the same candidate
    # --- added by the optimiser library (defaults keep the original behaviour) ---
    bounds_low: float | None = None   # positions clipped to [bounds_low, bounds_high] after a move
    bounds_high: float | None = None  # (None: unbounded, Di Mario's robot set-up)
    # gwo: a decreases linearly 2 -> 0 over this many (Fan: 50; the schema's 0, "the run's
    # iterations", is resolved by experiment.optimiser_config)
    gwo_iterations: int = key('optimiser.gwo_iterations', 50)
    shared_seed: int | None = None    # homogeneous: seed of the replicated optimiser (run seed)
    confirm_runs: int = key('optimiser.confirm_runs')   # re-tests of a would-be attractor
    # True only from experiment.build: its validate has checked every key field already.
    keys_checked: InitVar[bool] = False

    def __post_init__(self, keys_checked: bool) -> None:
        self._check(keys=not keys_checked)

    @property
    def particles_total(self) -> int:
        return self.particles_per_robot * self.n_robots

    @property
    def particles_per_robot(self) -> int:
        np_ = self.population or max(self.dim, self.n_robots)
        return math.ceil(np_ / self.n_robots)

    @property
    def evaluations_per_iteration(self) -> int:
        """Evaluations one particle costs per iteration (its first iteration aside).

        The lecture's (W11) budget accounting: pso 1, pso_nr 1 + N_re, pso_rep k,
        pso_ocba its iteration budget; the GA re-evaluates kept parents like pso_nr.
        """
        if self.algorithm in ('pso_nr', 'ga_nr'):
            return 1 + self.reevaluations
        if self.algorithm == 'pso_rep':
            return self.rep_k
        if self.algorithm in ('pso_ocba', 'pso_ocba_central'):
            return self.ocba_budget
        return 1

    def validate(self) -> None:
        """Raise ValueError with a readable message for any out-of-range field (a config
        checks itself when it is made; this checks it again)."""
        self._check(keys=True)

    def _check(self, keys: bool) -> None:
        """``keys``: check the key fields and the rules between them too (not needed when
        experiment.validate has: ``keys_checked``)."""
        def need(cond: bool, text: str) -> None:
            if not cond:
                raise ValueError(f'optimiser config: {text}')
        if keys:
            check_fields(self)
            broken = optimiser_rule_broken(asdict(self))
            need(broken is None, str(broken))
        need(self.dim >= 1, f'dim must be >= 1, got {self.dim}')
        need((self.bounds_low is None) == (self.bounds_high is None),
             'bounds_low and bounds_high must both be set or both be None')
        if self.bounds_low is not None:
            need(math.isfinite(self.bounds_low) and math.isfinite(self.bounds_high)
                 and self.bounds_low < self.bounds_high, 'bounds_low must be < bounds_high (finite)')
        need(self.gwo_iterations >= 1, 'gwo_iterations must be >= 1')
        need(self.shared_seed is None or self.shared_seed >= 0, 'shared_seed must be None or >= 0')
        for f in fields(self):
            v = getattr(self, f.name)
            if KEY not in f.metadata and isinstance(v, float):   # keys: by check_fields
                need(math.isfinite(v), f'{f.name} must be finite')

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> OptimiserConfig:
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f'optimiser config: unknown keys {sorted(unknown)}')
        return cls(**d)


class Agent(ABC):
    """Optimiser state of one robot. See the module docstring for the call protocol."""

    def __init__(self, config: OptimiserConfig, robot_index: int, rng: np.random.Generator):
        self.config = config
        self.robot_index = robot_index
        self.robot_name = f'robot_{robot_index}'
        self.rng = rng
        self.epoch = 0
        self.iteration = 0
        self.round = 0
        self.evaluations = 0

    @property
    def particles(self) -> list[int]:
        """Global indices of the particles this robot holds."""
        ppr = self.config.particles_per_robot
        return list(range(self.robot_index * ppr, (self.robot_index + 1) * ppr))

    @abstractmethod
    def next_task(self) -> EvalTask | None:
        """The next evaluation of the current round, or None when the round's are done."""

    @abstractmethod
    def tell(self, task: EvalTask, fitness: float) -> None:
        """Report one fitness sample of ``task`` (maximised)."""

    @abstractmethod
    def share(self) -> ShareMessage:
        """The message to broadcast once the round's evaluations are done."""

    @abstractmethod
    def absorb(self, messages: list[ShareMessage]) -> bool:
        """Take neighbours' messages of this round; advance. True when the iteration ended."""

    @abstractmethod
    def best(self) -> tuple[np.ndarray, float, int]:
        """Best personal best of this robot: position (D,), fitness estimate, sample count."""

    @abstractmethod
    def record(self) -> dict[str, Any]:
        """JSON-serialisable record of the iteration that just ended."""

    @abstractmethod
    def state_dict(self) -> dict[str, Any]:
        """JSON-serialisable full state, including the generator's state."""

    @abstractmethod
    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what ``state_dict`` returned."""
