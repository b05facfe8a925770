"""One robot's learning process as a per-control-step state machine (ROS-free).

``RobotLearner.on_reading`` is called once per proximity reading and returns the wheel
command; messages for the neighbours accumulate in ``outbox``; received messages go
to ``on_message``; tracking poses to ``on_poses``. The ROS learner node and the
in-process runner both drive this class, so given the same seeds and the same
message timing (lockstep, no faults) they produce the same records.

Phases: evaluating (randomise + candidate), waiting (barrier after each round),
final_wait (every robot's final personal bests in), pool_test (re-test the final pool),
pool_wait (every robot's re-test results in), final_test (the chosen controller), done;
or deploy (run fixed weights, no learning).

Final-pool selection and the final test (lecture W11) follow the one rule of
``final_choice``: rank the swarm's personal bests, re-test the pool spread over the robots
other than each claimant, choose by the robust re-test score, test the choice. With
``optimiser.homogeneous`` nothing is re-tested: the replicas' personal bests are not on the
wire, and every robot tests its replica's best (the same on all).

Barrier timing is in control steps so it is deterministic: after sharing, a robot
waits at least ``exchange_s`` and then until every expected neighbour's message for
the round is there, or ``barrier_timeout_s`` has passed (then the silent neighbours
are marked stale and no longer waited for until they speak again).
"""
from __future__ import annotations

import time as wall_clock
from dataclasses import InitVar, asdict, dataclass, field, fields, replace
from typing import Any, Callable

import numpy as np

from .controller import controller_dimension
from .diversity import distances, euclidean_diversity, social_entropy
from .evaluation import EvaluationCycle, steps_for
from .faults import lie
from .final_choice import (chosen, final_record, final_runs_of, plan_pool, pool_choice,
                           rank_pool, retest_message)
from .fitness import FITNESS_RANGE
from .neighbourhood import robot_neighbours
from .optimisers import make_agent
from .optimisers.base import EvalTask, OptimiserConfig
from .protocol import CandidateReport, ShareMessage, validation_error
from .schema import check_fields, key, learning_rule_broken

PHASES = ('evaluating', 'waiting', 'final_wait', 'pool_test', 'pool_wait', 'final_test', 'done',
          'deploy')   # see above
WAIT_PHASES = ('waiting', 'final_wait', 'pool_wait')   # waiting for the neighbours' messages


@dataclass(frozen=True)
class LearnerConfig:
    """One robot's learning process. A field declared with ``key`` holds that experiment
    key (default, range: the schema); the others are derived (experiment.learner_config)."""

    robot_index: int = 0
    n_robots: int = key('robots')
    n_sensors: int = 9
    control_period: float = key('arena.control_period')
    iterations: int = key('learning.iterations')
    eval_s: float = key('learning.eval_s')
    randomise_s: float = key('learning.randomise_s')
    sync: str = key('learning.sync')                    # 'barrier' or 'async'
    exchange_s: float = key('learning.exchange_s')      # minimum wait after sharing (deterministic)
    barrier_timeout_s: float = key('learning.barrier_timeout_s')   # simulated/robot seconds
    final_runs: int = key('learning.final_runs')        # runs of the best solution, split over robots
    final_eval_s: float = key('learning.final_eval_s')
    pool_size: int = key('learning.pool_size')          # personal bests re-tested (0: all)
    pool_runs: int = key('learning.pool_runs')          # re-test runs per candidate (0: no re-test)
    neighbourhood_k: int = key('learning.neighbourhood_k')
    neighbourhood_radius: float = key('learning.neighbourhood_radius')
    fitness_sensing: str = key('learning.fitness_sensing')   # proximity term i (Pugh 2009)
    controller: str = key('controller.kind')            # see controller.py
    task: str = key('learning.task')                    # fitness and range-and-bearing input
    scatter_steps: int = 0                # the arena re-places the robots every this many steps;
                                          # evaluations then start on those steps (0: never)
    seed: int = key('seed', 0)
    max_wheel_change: float = 0.0         # motor rate limit per step, fraction of full speed
    deploy: bool = False
    deploy_weights: list[float] | None = None
    liars: list[int] = key('faults.liars')   # fault injection (faults.py)
    lie: str = key('faults.lie')
    optimiser: OptimiserConfig = field(default_factory=OptimiserConfig)
    # True only from experiment.build: its validate has checked every key field already.
    keys_checked: InitVar[bool] = False

    def __post_init__(self, keys_checked: bool) -> None:
        self._check(keys=not keys_checked)

    def validate(self) -> None:
        """Raise ValueError for any bad field (a config checks itself when it is made;
        this checks it again)."""
        self._check(keys=True)
        self.optimiser.validate()

    def _check(self, keys: bool) -> None:
        """``keys``: check the key fields and the rules between them too (not needed when
        experiment.validate has: ``keys_checked``)."""
        def need(cond: bool, text: str) -> None:
            if not cond:
                raise ValueError(f'learner config: {text}')
        if keys:
            check_fields(self)
            broken = learning_rule_broken(asdict(self), self.control_period)
            need(broken is None, str(broken))
            need(all(k < self.n_robots for k in self.liars), 'liars must be robot indices')
        need(0 <= self.robot_index < self.n_robots,
             f'robot_index {self.robot_index} not in [0, {self.n_robots})')
        need(self.n_sensors >= 1, 'n_sensors must be >= 1')
        need(self.scatter_steps >= 0, 'scatter_steps must be >= 0')
        need(0.0 <= self.max_wheel_change <= 2.0, 'max_wheel_change must be in [0, 2]')
        if self.deploy:
            need(self.deploy_weights is not None and len(self.deploy_weights) == self.dimension,
                 f'deploy mode needs {self.dimension} weights')
        need(self.optimiser.dim == self.dimension,
             f'optimiser dim {self.optimiser.dim} != controller dimension {self.dimension}')
        need(self.optimiser.n_robots == self.n_robots, 'optimiser n_robots != n_robots')

    @property
    def dimension(self) -> int:
        return controller_dimension(self.n_sensors, self.controller)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> LearnerConfig:
        d = dict(d)
        unknown = set(d) - {f.name for f in fields(cls)}
        if unknown:
            raise ValueError(f'learner config: unknown keys {sorted(unknown)}')
        opt = d.pop('optimiser', {})
        return cls(optimiser=opt if isinstance(opt, OptimiserConfig)
                   else OptimiserConfig.from_dict(opt), **d)


def robot_seeds(seed: int, n_robots: int) -> list[np.random.SeedSequence]:
    """Per-robot seed sequences of a run (the same in every runner)."""
    return np.random.SeedSequence(seed).spawn(n_robots)


def pbest_diversity(messages: dict[int, ShareMessage], dim: int) -> dict[str, Any]:
    """Diversity of the personal bests in these messages (Pugh & Martinoli 2009, Sec. 6):
    Euclidean and hierarchic social entropy; ``pbests`` and ``robots`` say how many
    went in."""
    pbests = [np.asarray(rep.position) for _, m in sorted(messages.items())
              for rep in m.reports if rep.is_pbest]
    x = np.array(pbests) if pbests else np.zeros((0, dim))
    d = distances(x) if len(x) > 1 else None          # once for both measures
    return {'euclidean': euclidean_diversity(x, dist=d), 'entropic': social_entropy(x, dist=d),
            'pbests': len(pbests), 'robots': len(messages)}


class RobotLearner:
    def __init__(self, config: LearnerConfig,
                 on_iteration: Callable[[dict], None] | None = None) -> None:
        self.config = config          # frozen, checked when it was made
        self.index = config.robot_index
        self.name = f'robot_{self.index}'
        seq_agent, seq_cycle = robot_seeds(config.seed, config.n_robots)[self.index].spawn(2)
        self.agent = make_agent(config.optimiser, self.index, np.random.default_rng(seq_agent))
        self.cycle_rng = np.random.default_rng(seq_cycle)
        self.cycle = EvaluationCycle(config.n_sensors, config.control_period,
                                     config.randomise_s, config.eval_s, self.cycle_rng,
                                     config.max_wheel_change, config.controller, config.task,
                                     config.n_robots)
        self.on_iteration = on_iteration
        self.epoch = 0
        self.outbox: list[ShareMessage] = []
        # Latest validated message of every sender, and those of the round being waited for.
        self.latest: dict[int, ShareMessage] = {}
        self.round_msgs: dict[tuple[int, int], dict[int, ShareMessage]] = {}
        self.stale: set[int] = set()
        self.waits_completed = 0       # waits for the neighbours this object saw end
        self.rejected = 0
        self.poses: dict[float, np.ndarray] = {}   # time -> (N, 2) positions
        self.wait_start_time = 0.0
        self.step = -1
        self.time = 0.0
        self.task: EvalTask | None = None
        self.wait_start_step = 0
        self.neighbours: list[int] = []
        self.iteration_samples: list[float] = []
        self.last_share: ShareMessage | None = None
        self.final_best: tuple[list[float], float] | None = None
        self.final_samples: list[float] = []
        self.final_left = 0
        self.pool: list[tuple[float, int, int, CandidateReport]] = []   # (estimate, n, sender, report)
        self.pool_slots: list[int | None] = []     # my re-test slots: pool index, None = idle
        self.pool_samples: dict[int, list[float]] = {}
        self.pool_results: dict[int, ShareMessage] = {}
        self.pool_choice: dict[str, Any] | None = None
        self.in_run_best: dict[str, Any] | None = None
        self._idle_left = 0
        self._idle_fresh = False
        if config.deploy:
            self.phase = 'deploy'
            self.deploy_cycle = EvaluationCycle(config.n_sensors, config.control_period,
                                                0.0, config.eval_s, self.cycle_rng,
                                                config.max_wheel_change, config.controller,
                                                config.task, config.n_robots)
            self.deploy_samples: list[float] = []
        else:
            self.phase = 'evaluating'
            self._start_next_task()

    # ----------------------------------------------------------------- inputs
    def on_poses(self, time: float, positions: np.ndarray) -> None:
        """Tracking poses: positions (N, 2) of all robots (NaN rows: unknown) at ``time``."""
        self.poses[time] = np.asarray(positions, dtype=float)
        if len(self.poses) > 64:
            del self.poses[min(self.poses)]

    def on_message(self, msg: ShareMessage) -> bool:
        """Validate and store a neighbour's message; False (and counted) if rejected."""
        if msg.sender_index == self.index:
            return True
        opt = self.config.optimiser
        err = validation_error(msg, dim=opt.dim, n_robots=self.config.n_robots,
                               n_particles=opt.particles_total, iteration=self.agent.iteration,
                               max_lag=self.config.iterations + 1, fitness_range=FITNESS_RANGE)
        if err is not None:
            self.rejected += 1
            return False
        prev = self.latest.get(msg.sender_index)
        if prev is not None and msg.epoch < prev.epoch:
            self.rejected += 1          # from an incarnation that has since restarted
            return False
        if self._is_pool_result(msg):
            self.pool_results[msg.sender_index] = msg
            self.stale.discard(msg.sender_index)
            return True
        if prev is None or (msg.epoch, msg.iteration, msg.round) >= (prev.epoch, prev.iteration, prev.round):
            self.latest[msg.sender_index] = msg
        self.round_msgs.setdefault((msg.iteration, msg.round), {})[msg.sender_index] = msg
        # A stale robot rejoins the barrier only once it has caught up: a message of the
        # round being worked on (or later) counts; an older one (a robot behind after a
        # freeze or a restart) only updates what we know of it, so nobody waits for it.
        if (msg.sender_index in self.stale
                and (msg.iteration, msg.round) >= (self.agent.iteration, self.agent.round)):
            self.stale.discard(msg.sender_index)
        return True

    def on_reading(self, step: int, time: float, proximity: np.ndarray,
                   true_proximity: np.ndarray | None = None,
                   rab: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[float, float]:
        """One control step; returns the wheel command (left, right) in [-1, 1].

        ``rab``: (ranges, bearings) of the robots in range-and-bearing range at this step
        (the aggregation task needs it every step).
        """
        self.step, self.time = step, time
        prox = np.asarray(proximity, dtype=float)
        # The fitness term i: what the robot measures, unless the experiment asks for the
        # true (unbiased) activations and the world provides them (Pugh 2009, Sec. 4.1).
        true = prox if (self.config.fitness_sensing == 'measured' or true_proximity is None
                        or len(true_proximity) == 0) \
            else np.asarray(true_proximity, dtype=float)
        if self.phase == 'deploy':
            return self._deploy_step(prox, true, rab)
        if self.phase == 'waiting':
            if not self._barrier_ready():
                return 0.0, 0.0
            self.waits_completed += 1
            self._finish_round()
        if self.phase == 'final_wait':
            if not self._final_ready():
                return 0.0, 0.0
            self.waits_completed += 1
            self._start_pool()
        if self.phase == 'pool_test' and self._idle_left > 0:
            if self._idle_fresh and self._off_grid():
                return 0.0, 0.0          # an idle slot starts on the grid like a run
            self._idle_fresh = False
            self._idle_left -= 1
            if self._idle_left == 0:
                self._next_pool_slot()
            return 0.0, 0.0
        if self.phase == 'pool_wait':
            if not self._pool_ready():
                return 0.0, 0.0
            self.waits_completed += 1
            self._choose_from_pool()
        if self.phase in ('evaluating', 'pool_test', 'final_test'):
            if self.cycle.fresh and self._off_grid():
                return 0.0, 0.0          # stand still until the arena re-places the robots
            left, right, fitness = self.cycle.step(prox, true, rab)
            if fitness is not None:
                self._evaluation_done(fitness)
            return left, right
        return 0.0, 0.0

    def _off_grid(self) -> bool:
        """With re-placements (``scatter_steps``), evaluations start only on their steps."""
        every = self.config.scatter_steps
        return bool(every) and self.step % every != 0

    # ------------------------------------------------------------- learning
    def _start_next_task(self) -> None:
        """Start the next evaluation of the round, or share and wait when none is left."""
        task = self.agent.next_task()
        if task is None:
            msg = self.agent.share()
            msg.epoch = self.epoch
            self.last_share = self._emit(msg)
            self.wait_start_step = self.step
            self.wait_start_time = self.time
            self.neighbours = []
            self.phase = 'waiting'
            return
        self.task = task
        self.cycle.start(task.position)
        self.phase = 'evaluating'

    def _emit(self, msg: ShareMessage, pool_result: bool = False) -> ShareMessage:
        """Send ``msg`` (a liar of the fault injection sends its lie instead, and keeps to
        it, so that every robot, the liar too, sees the same messages)."""
        c = self.config
        if self.index in c.liars:
            msg = lie(msg, c.lie, set(c.liars), c.optimiser.particles_per_robot, pool_result)
        self.outbox.append(msg)
        return msg

    def _evaluation_done(self, fitness: float) -> None:
        if self.phase == 'pool_test':
            self.pool_samples.setdefault(self.pool_slots[0], []).append(fitness)
            self.pool_slots.pop(0)
            self._next_pool_slot()
            return
        if self.phase == 'final_test':
            self.final_samples.append(fitness)
            self.final_left -= 1
            if self.final_left > 0:
                self.cycle.start(np.asarray(self.final_best[0]))
            else:
                self.phase = 'done'
            return
        assert self.task is not None
        self.agent.tell(self.task, fitness)
        self.iteration_samples.append(fitness)
        self.task = None
        self._start_next_task()

    def _expected_neighbours(self) -> list[int]:
        c = self.config
        model = c.optimiser.neighbourhood
        positions = None
        if model in ('closest_k', 'radius'):
            # Poses of the moment we shared (half a period of slack for stamp rounding).
            limit = self.wait_start_time + c.control_period / 2
            times = [t for t in self.poses if t <= limit] or list(self.poses)
            if not times:
                return []      # no tracking yet: learn alone rather than block
            positions = self.poses[max(times)]
        alive = [i not in self.stale for i in range(c.n_robots)]
        alive[self.index] = True
        return robot_neighbours(model, self.index, positions, n_robots=c.n_robots,
                                k=c.neighbourhood_k, radius=c.neighbourhood_radius, alive=alive)

    def _waited_steps(self) -> int:
        return self.step - self.wait_start_step

    def overdue_steps(self) -> int:
        """Steps a wait for neighbours has lasted beyond the exchange time (0 when not
        waiting, or not yet that long): how far behind the others' messages are."""
        if self.phase not in WAIT_PHASES:
            return 0
        c = self.config
        return max(0, self._waited_steps() - steps_for(c.exchange_s, c.control_period))

    def _have_round_message(self, sender: int, key: tuple[int, int]) -> bool:
        if sender in self.round_msgs.get(key, {}):
            return True
        latest = self.latest.get(sender)
        # A neighbour already past this round (e.g. we resumed late) counts as answered.
        return latest is not None and (latest.iteration, latest.round) > key

    def _barrier_ready(self) -> bool:
        c = self.config
        if self._waited_steps() < steps_for(c.exchange_s, c.control_period):
            return False
        if not self.neighbours:
            self.neighbours = self._expected_neighbours()
        if c.sync == 'async':
            return True
        key = (self.agent.iteration, self.agent.round)
        missing = [n for n in self.neighbours if not self._have_round_message(n, key)]
        if not missing:
            return True
        if self._waited_steps() >= steps_for(c.barrier_timeout_s, c.control_period):
            self.stale.update(missing)
            return True
        return False

    def _round_inbox(self) -> list[ShareMessage]:
        key = (self.agent.iteration, self.agent.round)
        this_round = self.round_msgs.get(key, {})
        inbox = []
        for n in self.neighbours:
            msg = this_round.get(n)
            if msg is None and n in self.latest and (self.config.sync == 'async' or
                                                     self._have_round_message(n, key)):
                msg = self.latest[n]
            if msg is not None:
                inbox.append(msg)
        return inbox

    def swarm_diversity(self, key: tuple[int, int]) -> dict[str, Any]:
        """Diversity of the swarm's personal bests in this round's messages of every robot
        heard on /swarm/pbest (not only the neighbours) and the own one; see
        ``pbest_diversity``. ``key`` = (iteration, round)."""
        msgs = dict(self.round_msgs.get(key, {}))
        if self.last_share is not None:
            msgs[self.index] = self.last_share
        return pbest_diversity(msgs, self.config.optimiser.dim)

    def _finish_round(self) -> None:
        iteration = self.agent.iteration
        this_round = (iteration, self.agent.round)
        inbox = self._round_inbox()
        finished = self.agent.absorb(inbox)
        for key in [k for k in self.round_msgs if k[0] < iteration - 1]:
            del self.round_msgs[key]      # rounds of older iterations are no longer needed
        if not finished:
            self._start_next_task()
            return
        record = self.agent.record()
        record.update({
            'type': 'iteration', 'robot': self.name, 'epoch': self.epoch,
            'iteration': iteration, 'step': self.step, 'sim_time': self.time,
            'wall_time': wall_clock.time(),
            'evaluations': self.agent.evaluations, 'fitness_samples': self.iteration_samples,
            'neighbours': [f'robot_{n}' for n in self.neighbours],
            'stale': sorted(f'robot_{n}' for n in self.stale),
            'messages_rejected': self.rejected,
            'swarm_diversity': self.swarm_diversity(this_round),
        })
        best_pos, best_est, best_n = self.agent.best()
        record['best_estimate'] = best_est
        record['best_samples'] = best_n
        self.iteration_samples = []
        if self.on_iteration is not None:
            self.on_iteration(record)
        if self.agent.iteration >= self.config.iterations:
            self._announce_final()
            self.phase = 'final_wait'
        else:
            self._start_next_task()

    # ------------------------------------------------------------ final test
    def _announce_final(self) -> None:
        """Re-send the last message flagged final: "these are my personal bests, I am done"."""
        self.wait_start_step = self.step
        if self.last_share is not None:
            self.outbox.append(replace(self.last_share, final=True, epoch=self.epoch))

    def _final_ready(self) -> bool:
        """Wait for every live robot's final message so all agree on the best."""
        c = self.config
        if self._waited_steps() < steps_for(c.exchange_s, c.control_period):
            return False
        missing = [i for i in range(c.n_robots) if i != self.index and i not in self.stale
                   and not (i in self.latest and self.latest[i].final)
                   and i not in self.pool_results]    # re-test results: it was done too
        if missing and self._waited_steps() < steps_for(c.barrier_timeout_s, c.control_period):
            return False
        self.stale.update(missing)
        return True

    def _final_messages(self) -> dict[int, ShareMessage]:
        """Every robot's last learning message (own included), by robot index."""
        messages = dict(self.latest)
        if self.last_share is not None:
            messages[self.index] = self.last_share
        return messages

    def final_pool(self) -> list[tuple[float, int, int, CandidateReport]]:
        """The swarm's personal bests in every robot's last message (see ``rank_pool``)."""
        return rank_pool(self._final_messages())

    def swarm_best(self) -> tuple[np.ndarray, float]:
        """Best personal best in the robots' last messages (own included), by estimate.

        The agent's own view is the fallback when nobody shared personal bests.
        """
        pool = self.final_pool()
        if not pool:
            pos, est, _ = self.agent.best()
            return np.asarray(pos), float(est)
        return np.asarray(pool[0][3].position), float(pool[0][0])

    # ------------------------------------------------------- final-pool selection
    def _is_pool_result(self, msg: ShareMessage) -> bool:
        return msg.final and msg.iteration >= self.config.iterations

    def _start_pool(self) -> None:
        c = self.config
        pos, est, _ = self.agent.best()       # the in-run best if nobody shared personal bests
        plan = plan_pool(self._final_messages(), c.pool_size, c.pool_runs, c.n_robots,
                         (pos, est, 0))
        self.in_run_best = plan.in_run_best
        self.pool = plan.pool
        if not plan.slots:
            self._start_final_test(plan.in_run_best['position'], plan.in_run_best['estimate'])
            return
        self.pool_slots = plan.slots[self.index]
        self.pool_samples = {}
        self.cycle.set_eval_s(c.final_eval_s)    # same cycle: the motors do not reset
        self.phase = 'pool_test'
        self._next_pool_slot()

    def _next_pool_slot(self) -> None:
        if not self.pool_slots:
            self._share_pool_results()
            return
        slot = self.pool_slots[0]
        if slot is None:
            # Stand still for as long as a run takes: every robot ends in the same step.
            self.pool_slots.pop(0)
            self._idle_left = self.cycle.randomise_steps + self.cycle.eval_steps
            self._idle_fresh = True
            return
        self.cycle.start(np.asarray(self.pool[slot][3].position))

    def _share_pool_results(self) -> None:
        msg = retest_message(self.index, self.epoch, self.config.iterations, self.pool,
                             self.pool_samples)
        self.pool_results[self.index] = self._emit(msg, pool_result=True)
        self.wait_start_step = self.step
        self.phase = 'pool_wait'

    def _pool_ready(self) -> bool:
        c = self.config
        if self._waited_steps() < steps_for(c.exchange_s, c.control_period):
            return False
        missing = [i for i in range(c.n_robots) if i not in self.pool_results and i not in self.stale]
        if missing and self._waited_steps() < steps_for(c.barrier_timeout_s, c.control_period):
            return False
        self.stale.update(missing)
        return True

    def _choose_from_pool(self) -> None:
        self.pool_choice = pool_choice(self.pool, self.pool_results, self.config.n_robots)
        self._start_final_test(*chosen(self.pool, self.pool_choice))

    def _start_final_test(self, pos: list[float], est: float) -> None:
        self.final_best = ([float(v) for v in pos], est)
        c = self.config
        self.final_left = final_runs_of(self.index, c.final_runs, c.n_robots)
        if self.final_left == 0:
            self.phase = 'done'
            return
        self.cycle.set_eval_s(c.final_eval_s)    # same cycle: the motors do not reset
        self.cycle.start(np.asarray(pos))
        self.phase = 'final_test'

    def final_record(self) -> dict[str, Any]:
        """The final test: what was tested (``best_*``), how it was chosen, its samples.

        ``in_run_best`` is the highest personal-best estimate at the end of learning (the
        "best fitness" of Fan et al. 2017, Table 1); ``selection`` says whether the tested
        controller was chosen by re-test of the final pool or by that estimate.
        """
        assert self.final_best is not None
        return final_record(self.name, self.epoch, self.final_best, self.pool_choice,
                            self.in_run_best, self.pool_samples, self.final_samples,
                            self.config.final_eval_s, self.step, self.time)

    # --------------------------------------------------------------- deploy
    def _deploy_step(self, prox: np.ndarray, true: np.ndarray,
                     rab: tuple[np.ndarray, np.ndarray] | None) -> tuple[float, float]:
        if not self.deploy_cycle.active:
            self.deploy_cycle.start(np.asarray(self.config.deploy_weights))
        left, right, fitness = self.deploy_cycle.step(prox, true, rab)
        if fitness is not None:
            self.deploy_samples.append(fitness)
            if self.on_iteration is not None:
                self.on_iteration({'type': 'deploy', 'robot': self.name, 'window': len(self.deploy_samples) - 1,
                                   'fitness': fitness, 'eval_s': self.config.eval_s,
                                   'step': self.step, 'sim_time': self.time,
                                   'wall_time': wall_clock.time()})
        return left, right

    # ----------------------------------------------------------- checkpoints
    def checkpoint(self) -> dict[str, Any]:
        """State at an iteration boundary (call from on_iteration)."""
        return {'format': 1, 'robot': self.name, 'epoch': self.epoch,
                'config': self.config.to_dict(), 'agent': self.agent.state_dict(),
                'cycle_rng': self.cycle_rng.bit_generator.state,
                'stale': sorted(self.stale)}

    def restore(self, state: dict[str, Any]) -> None:
        """Continue from a checkpoint as a new incarnation (epoch + 1)."""
        if state.get('format') != 1 or state.get('robot') != self.name:
            raise ValueError(f'checkpoint is not a format-1 checkpoint of {self.name}')
        self.agent.load_state_dict(state['agent'])
        self.cycle_rng.bit_generator.state = state['cycle_rng']
        self.epoch = int(state['epoch']) + 1
        self.outbox.clear()
        self.iteration_samples = []
        if self.agent.iteration >= self.config.iterations:
            self.phase = 'final_wait'
        else:
            self.phase = 'evaluating'
            self._start_next_task()
        # A learner that restarts after its last iteration has nothing to re-announce;
        # the others time out on it once, which is what they do for a dead robot anyway.

    @property
    def finished(self) -> bool:
        return self.phase == 'done'

