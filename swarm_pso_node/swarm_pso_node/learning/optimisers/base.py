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
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from ..protocol import CandidateId, ShareMessage


@dataclass
class EvalTask:
    id: CandidateId
    position: np.ndarray          # shape (D,)


NEIGHBOURHOODS = ('ring', 'global', 'closest_k', 'radius')
VELOCITY_FORMS = ('standard', 'pugh')
BA_ATTRACTIONS = ('toward', 'printed')
# Algorithms whose social attractors can wait for confirmation (optimisers/pso.py).
CONFIRM_ALGORITHMS = ('pso', 'pso_nr', 'pso_rep', 'pso_ocba', 'pso_ocba_central')


def pair_rule_broken(o: dict[str, Any]) -> str | None:
    """The first broken rule between optimiser keys, or None: the one owner of these rules
    for experiment.validate (YAML and --set) and OptimiserConfig.validate."""
    if o['init_low'] >= o['init_high']:
        return 'optimiser.init_low must be < optimiser.init_high'
    if o['ba_fmin'] > o['ba_fmax']:
        return 'optimiser.ba_fmin must be <= optimiser.ba_fmax'
    if o['ocba_budget'] < o['ocba_n0']:
        return 'optimiser.ocba_budget must be >= optimiser.ocba_n0'
    if o['confirm_runs'] and (o['homogeneous'] or o['algorithm'] not in CONFIRM_ALGORITHMS):
        what = 'homogeneous' if o['homogeneous'] else o['algorithm']
        return (f'optimiser.confirm_runs (claim confirmation) works with '
                f'{", ".join(CONFIRM_ALGORITHMS)}, not homogeneous; got {what}')
    return None


@dataclass
class OptimiserConfig:
    """Algorithm parameters (names follow Di Mario Table I/II and the lecture)."""

    algorithm: str = 'pso_nr'
    dim: int = 24
    n_robots: int = 4
    population: int = 0               # Np; 0 means max(dim, n_robots) (Di Mario Eq. 6)
    w: float = 0.8                    # inertia
    pw: float = 2.0                   # personal weight
    nw: float = 2.0                   # neighbourhood weight
    vmax: float = 20.0
    init_low: float = -20.0
    init_high: float = 20.0
    neighbourhood: str = 'ring'
    pugh_rule: bool = False           # neighbour best only replaces own best if better (Pugh 2006)
    reevaluations: int = 1            # pso_nr: re-evaluations of the personal best per iteration
    rep_k: int = 3                    # pso_rep: samples averaged per evaluation
    ocba_n0: int = 2                  # pso_ocba: initial samples of each new position
    ocba_delta: int = 4               # samples allocated per OCBA step
    ocba_budget: int = 10             # evaluations per particle per iteration
    ga_crossover: float = 0.6         # Pugh 2006 Table 1 (2009: 0.2)
    ga_mutation: float = 0.15         # per-gene mutation probability (Pugh 2006, 2009)
    ga_mutation_range: float = 5.0    # uniform mutation in [-r, r] (Pugh 2006: 5; 2009: 20)
    ba_fmin: float = 0.0              # Yang 2010 (his reference code: Qmin = 0, Qmax = 2)
    ba_fmax: float = 2.0
    ba_alpha: float = 0.9             # loudness decay (Yang: alpha = gamma = 0.9)
    ba_gamma: float = 0.9             # pulse-rate growth
    ba_loudness: float = 1.0          # A0
    ba_pulse_rate: float = 0.5        # r0
    ba_attraction: str = 'toward'     # 'toward': v += (x* - x) f; 'printed': v += (x - x*) f (repels)
    gwo_a0: float = 2.0               # gwo: a decreases linearly from gwo_a0 to 0
    velocity_form: str = 'standard'   # pso: 'standard' (Di Mario Eq. 2) or 'pugh' (Pugh 2006)
    homogeneous: bool = False         # all robots evaluate the same candidate; group fitness
    # --- added by the optimiser library (defaults keep the original behaviour) ---
    bounds_low: float | None = None   # positions clipped to [bounds_low, bounds_high] after a move
    bounds_high: float | None = None  # (None: unbounded, Di Mario's robot set-up)
    gwo_iterations: int = 50          # gwo: a decreases linearly 2 -> 0 over this many (Fan: 50)
    shared_seed: int | None = None    # homogeneous: seed of the replicated optimiser (run seed)
    confirm_runs: int = 0             # re-tests of a would-be social attractor before it is
                                      # adopted (claims.py; 0: claims taken on their word)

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
        """Raise ValueError with a readable message for any out-of-range field."""
        from ..experiment import check_config     # (experiment imports this module)
        check_config(self, 'optimiser', {'n_robots': 'robots'})

        def need(cond: bool, text: str) -> None:
            if not cond:
                raise ValueError(f'optimiser config: {text}')
        need(self.dim >= 1, f'dim must be >= 1, got {self.dim}')
        broken = pair_rule_broken(asdict(self))
        need(broken is None, str(broken))
        need((self.bounds_low is None) == (self.bounds_high is None),
             'bounds_low and bounds_high must both be set or both be None')
        if self.bounds_low is not None:
            need(math.isfinite(self.bounds_low) and math.isfinite(self.bounds_high)
                 and self.bounds_low < self.bounds_high, 'bounds_low must be < bounds_high (finite)')
        # 0 in the schema means learning.iterations, resolved by experiment.learner_config.
        need(self.gwo_iterations >= 1, 'gwo_iterations must be >= 1')
        need(self.shared_seed is None or self.shared_seed >= 0, 'shared_seed must be None or >= 0')
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float):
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
        config.validate()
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
