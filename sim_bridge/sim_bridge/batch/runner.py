"""The batch engine's learning loop: many runs, the registry's agents, one vectorised step.

``run_batch([(exp, seed), ...])`` runs experiments (resolved configs, see
`swarm_pso_node.learning.experiment`) to the end and returns one `BatchResult` per
run. Runs that share a profile, robot count and control period are advanced together
in one `BatchWorld` / `BatchCycle`; the others form further groups.

Per run the learning is synchronous rounds, like the in-process runner with no
faults: every robot asks its agent for the round's evaluations (robots with fewer
evaluations stand still until the round is over), then all robots share, each
absorbs its neighbours' messages (ring, global, closest_k and radius from the run's
poses at that moment), updates, and the next round begins. Exchanging costs
``learning.exchange_s`` of simulated time with the robots standing still. Python runs
once per evaluation and robot (ask/tell, random pose-randomisation speeds) and once
per exchange; the control steps are numpy over all robots of all runs.

After learning, every run selects its controller as `RobotLearner` does (the final
pool of the robots' personal bests, re-tested ``learning.pool_runs`` times each, spread
over the robots, in the batch engine; the best re-tested mean wins) and tests it
``final_runs`` times in the batch engine and, by default, in the PyBullet arena (the
reference physics; the numbers reported as the final test). Records and outputs are those of the other
engines (robot_<k>.jsonl, then ``collect`` writes summary.json, fitness.png,
best_controller.yaml).

Determinism: a run draws only from generators derived from its own seed (agents and
evaluation cycles as `RobotLearner`, world streams as `Arena`), and noise is drawn per
run and evaluation, so its records do not depend on the other runs of the batch.
"""
from __future__ import annotations

import importlib
import multiprocessing
import os
import time as wall_clock
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from functools import partial
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from swarm_pso_node.learning import experiment
from swarm_pso_node.learning.evaluation import steps_for
from swarm_pso_node.learning.faults import lie
from swarm_pso_node.learning.final_choice import (chosen, final_record, final_runs_of, plan_pool,
                                                  pool_choice, retest_message, runs_of)
from swarm_pso_node.learning.learner import pbest_diversity, robot_seeds
from swarm_pso_node.learning.neighbourhood import robot_neighbours
from swarm_pso_node.learning import plugins
from swarm_pso_node.learning.optimisers import make_agent
from swarm_pso_node.learning.protocol import ShareMessage
from swarm_pso_node.learning.results import RecordWriter
from swarm_pso_node.learning.run_folder import write_run
from swarm_pso_node.learning.robot_profile import RobotProfile, load_profile

from .cycle import KINDS, BatchCycle
from .per_robot import PerRobotCycle
from .world import ArenaSpec, BatchWorld

__all__ = ['BatchResult', 'run_batch', 'check_supported', 'BATCH_SUBSTEPS', 'BACKENDS',
           'backend_of', 'TIMINGS']

BACKENDS = ('numba', 'numpy')   # batch.backend: compiled (kernel.py) or the numpy reference
# Wall seconds of this process's batches by part (the bench prints the breakdown): set-up
# (worlds, agents), noise draws, stepping (the compiled kernel or the numpy loop), the
# exchanges (share, absorb, neighbourhoods, diversity, records), the final records; the
# rest of a batch's wall time is the per-evaluation Python (next_task, tell, phases).
TIMINGS = {'setup': 0.0, 'noise': 0.0, 'stepping': 0.0, 'exchange': 0.0, 'final': 0.0}
BATCH_SUBSTEPS = 1            # motion/contact substeps per control period (see world.py; the
                              # cross-check agrees as well with 1 as with 2)
ON_STEP_CHUNK = 8             # with an on_step hook: compiled steps per call at most


@dataclass
class BatchResult:
    """What one run produced (records as written to robot_<k>.jsonl)."""
    seed: int
    records: list[list[dict[str, Any]]]            # per robot: iteration records, then final
    best_position: list[float]
    best_estimate: float
    final_samples_batch: list[float]
    final_samples: list[float]                      # reference physics (PyBullet), or batch
    final_physics: str
    sim_time_s: float
    wall_time_s: float = 0.0


def check_supported(exp: dict[str, Any]) -> None:
    """ValueError (one line) for experiments the batch engine cannot run."""
    if exp.get('world', 'sim') != 'sim':
        raise ValueError(f"the batch engine simulates; world {exp['world']!r} needs --engine ros")
    if exp['learning']['sync'] != 'barrier':
        raise ValueError('the batch engine runs synchronous rounds: learning.sync must be barrier')
    kind = exp.get('controller', {}).get('kind', 'recurrent')
    task = exp.get('learning', {}).get('task', 'obstacle_avoidance')
    if plugins.is_plugin('learning.task', task) and plugins.needs_range_and_bearing(task):
        raise ValueError(f'learning.task {task!r} needs range and bearing, which the batch '
                         'engine does not give a plug-in; use --engine inprocess or ros')
    if kind not in KINDS and not plugins.is_plugin('controller.kind', kind):
        raise ValueError(f'the batch engine has the {", ".join(KINDS)} controllers; '
                         f'controller.kind {kind!r} needs --engine inprocess or ros')
    backend_of(exp)


class _Run:
    """One run's agents and schedule; Python only at evaluation boundaries."""

    def __init__(self, exp: dict[str, Any], profile: RobotProfile,
                 on_record: Callable[[int, dict], None] | None) -> None:
        check_supported(exp)
        self.exp = exp
        self.n = n = exp['robots']
        self.seed = exp['seed']
        learn = exp['learning']
        self.period = period = exp['arena']['control_period']
        self.change = experiment.wheel_change_per_step(profile.max_acceleration,
                                                       profile.max_speed, period)
        # One validated config per run: the robots' configs differ only in robot_index,
        # which nothing here reads (the agents take their index apart), and it is frozen.
        self.config = experiment.learner_config(exp, 0, profile.n_sensors,
                                                max_wheel_change=self.change)
        self.agents = []
        self.cycle_rngs = []
        for k, seq in enumerate(robot_seeds(self.seed, n)):
            seq_agent, seq_cycle = seq.spawn(2)
            self.agents.append(make_agent(self.config.optimiser, k,
                                          np.random.default_rng(seq_agent)))
            self.cycle_rngs.append(np.random.default_rng(seq_cycle))
        self.randomise_steps = steps_for(learn['randomise_s'], period)
        self.eval_steps = max(1, steps_for(learn['eval_s'], period))
        self.final_steps = max(1, steps_for(learn['final_eval_s'], period))
        self.exchange_steps = steps_for(learn['exchange_s'], period)
        self.iterations = learn['iterations']
        # arena.scatter_s: every evaluation starts on a fresh random placement (the learners
        # align their evaluations with the arena's re-placements the same way).
        self.scatter = experiment.scatter_steps(exp) > 0
        # Hybrid simulate-and-transfer: the world changes after this many iterations.
        self.transfer_at = exp['transfer']['iteration']
        self.transfer_done = False
        self.transfer_due = False           # the world is to change before the next evaluation
        self.model = self.config.optimiser.neighbourhood
        self.on_record = on_record
        self.records: list[list[dict]] = [[] for _ in range(n)]
        self.phase = 'learning'
        self.round_done = [False] * n
        self.tasks: list[Any] = [None] * n
        self.samples: list[list[float]] = [[] for _ in range(n)]
        self.last_msgs: dict[int, ShareMessage] = {}
        self.steps = 0                      # control steps of simulated time so far
        self.fitness_measured = learn['fitness_sensing'] == 'measured'
        self.dim = self.config.optimiser.dim
        # Final-pool selection (lecture W11), then the final test: as RobotLearner.
        self.pool: list = []
        self.pool_slots: list[list[int | None]] = [[] for _ in range(n)]
        self.pool_samples: list[dict[int, list[float]]] = [{} for _ in range(n)]
        self.pool_choice: dict[str, Any] | None = None
        self.in_run_best: dict[str, Any] = {}
        self.best: tuple[list[float], float] | None = None
        self.final_left = [0] * n
        self.final_batch: list[list[float]] = [[] for _ in range(n)]

    @property
    def sim_time(self) -> float:
        return self.steps * self.period

    def next_slot(self, positions: Callable[[], np.ndarray]
                  ) -> tuple[int, list[tuple[int, np.ndarray]]]:
        """(evaluation steps, [(robot, weights), ...]) to evaluate next; no robots: done.
        ``positions()``: the robots' (N, 2) positions now (asked for at an exchange only)."""
        while self.phase == 'learning':
            slot = []
            for k, agent in enumerate(self.agents):
                if not self.round_done[k]:
                    task = agent.next_task() if agent.iteration < self.iterations else None
                    if task is None:
                        self.round_done[k] = True
                    else:
                        self.tasks[k] = task
                        slot.append((k, task.position))
            if slot:
                return self.eval_steps, slot
            self._exchange(positions)
        if self.phase == 'pool':
            turn = [(k, slots[0]) for k, slots in enumerate(self.pool_slots) if slots]
            slot = [(k, np.asarray(self.pool[c][3].position)) for k, c in turn if c is not None]
            if slot:
                return self.final_steps, slot
            self._choose_from_pool()
        if self.phase == 'final':
            slot = [(k, np.asarray(self.best[0])) for k in range(self.n) if self.final_left[k] > 0]
            if slot:
                return self.final_steps, slot
            self.phase = 'done'
        return 0, []

    def end_slot(self, fitness: dict[int, float], slot_steps: int) -> None:
        self.steps += slot_steps
        if self.phase == 'pool':
            for k, slots in enumerate(self.pool_slots):
                if slots:
                    c = slots.pop(0)                      # None: the robot stood still
                    if c is not None:
                        self.pool_samples[k].setdefault(c, []).append(fitness[k])
            return
        for k, f in fitness.items():
            if self.phase == 'learning':
                self.agents[k].tell(self.tasks[k], f)
                self.samples[k].append(f)
                self.tasks[k] = None
            else:
                self.final_batch[k].append(f)
                self.final_left[k] -= 1

    def _exchange(self, positions: Callable[[], np.ndarray]) -> None:
        t0 = wall_clock.perf_counter()
        try:
            self._exchange_now(positions)
        finally:
            TIMINGS['exchange'] += wall_clock.perf_counter() - t0

    def _exchange_now(self, positions: Callable[[], np.ndarray]) -> None:
        self.steps += self.exchange_steps
        positions = positions()
        msgs = {}
        for k, agent in enumerate(self.agents):
            msg = agent.share()
            msg.epoch = 0
            msgs[k] = self._lie(msg)
        c0 = self.config
        diversity = pbest_diversity(msgs, self.dim)
        for k, agent in enumerate(self.agents):
            neighbours = robot_neighbours(self.model, k, positions, n_robots=self.n,
                                          k=c0.neighbourhood_k, radius=c0.neighbourhood_radius)
            iteration = agent.iteration
            if agent.absorb([msgs[j] for j in neighbours]):
                self._record(k, iteration, neighbours, diversity)
        self.last_msgs = msgs
        self.round_done = [False] * self.n
        if self.transfer_at and not self.transfer_done \
                and all(a.iteration >= self.transfer_at for a in self.agents):
            self.transfer_done = self.transfer_due = True
        if all(a.iteration >= self.iterations for a in self.agents):
            self._start_final()

    def _lie(self, msg: ShareMessage, pool_result: bool = False) -> ShareMessage:
        """A liar's message (fault injection, learning/faults.py), as RobotLearner sends it."""
        c = self.config
        if msg.sender_index not in c.liars:
            return msg
        return lie(msg, c.lie, set(c.liars), c.optimiser.particles_per_robot, pool_result)

    def _record(self, k: int, iteration: int, neighbours: list[int],
                diversity: dict[str, Any]) -> None:
        agent = self.agents[k]
        record = agent.record()
        record.update({
            'type': 'iteration', 'robot': f'robot_{k}', 'epoch': 0, 'iteration': iteration,
            'step': self.steps, 'sim_time': self.sim_time, 'wall_time': wall_clock.time(),
            'evaluations': agent.evaluations, 'fitness_samples': self.samples[k],
            'neighbours': [f'robot_{j}' for j in neighbours], 'stale': [],
            'messages_rejected': 0, 'swarm_diversity': diversity, 'engine': 'batch'})
        if self.transfer_at:
            record['transferred'] = iteration >= self.transfer_at
        _pos, best_est, best_n = agent.best()
        record['best_estimate'] = best_est
        record['best_samples'] = best_n
        self.samples[k] = []
        self.records[k].append(record)
        if self.on_record is not None:
            self.on_record(k, record)

    def _start_final(self) -> None:
        """Re-test the final pool (spread over the robots), or go to the final test."""
        learn = self.exp['learning']
        plan = plan_pool(self.last_msgs, learn['pool_size'], learn['pool_runs'], self.n,
                         self.agents[0].best())
        self.in_run_best, self.pool = plan.in_run_best, plan.pool
        if not plan.slots:
            self._start_final_test(self.in_run_best['position'], self.in_run_best['estimate'])
            return
        self.pool_slots = plan.slots
        self.phase = 'pool'

    def _choose_from_pool(self) -> None:
        results = {k: self._lie(retest_message(k, 0, self.iterations, self.pool,
                                               self.pool_samples[k]), pool_result=True)
                   for k in range(self.n)}
        self.pool_choice = pool_choice(self.pool, results, self.n)
        self._start_final_test(*chosen(self.pool, self.pool_choice))

    def _start_final_test(self, position: list[float], estimate: float) -> None:
        self.best = (position, estimate)
        runs = self.exp['learning']['final_runs']
        self.final_left = [final_runs_of(k, runs, self.n) for k in range(self.n)]
        self.phase = 'final'

    def final_record(self, k: int, samples: list[float], physics: str) -> dict[str, Any]:
        """Robot k's final record, as `RobotLearner.final_record` writes it."""
        record = final_record(f'robot_{k}', 0, self.best, self.pool_choice, self.in_run_best,
                              self.pool_samples[k], samples, self.exp['learning']['final_eval_s'],
                              self.steps, self.sim_time)
        record.update(physics=physics, batch_samples=self.final_batch[k])
        return record


def _group_key(exp: dict[str, Any]) -> tuple:
    return (str(exp['arena']['profile']), exp['robots'], exp['arena']['control_period'],
            exp['controller']['kind'], exp['learning']['task'], backend_of(exp))


def backend_of(exp: dict[str, Any]) -> str:
    """'numba' or 'numpy': the experiment's batch.backend, auto resolved; ValueError (one
    line) when numba is asked for and cannot be imported."""
    name = exp.get('batch', {}).get('backend', 'auto')
    if name not in BACKENDS + ('auto',):
        raise ValueError(f"batch.backend must be one of {list(BACKENDS + ('auto',))}, got {name!r}")
    if name == 'numpy':
        return name
    if compiled_available():
        return 'numba'
    if name == 'numba':
        raise ValueError('batch.backend=numba needs the Python package numba '
                         '(pip install -r requirements.txt), or use batch.backend=numpy')
    return 'numpy'


def compiled_available() -> bool:
    """Whether the compiled backend (numba) can be imported here."""
    try:
        importlib.import_module(f'{__package__}.kernel')
    except ImportError:
        return False
    return True


def _arena_spec(exp: dict[str, Any], profile: RobotProfile) -> ArenaSpec:
    a = exp['arena']
    return ArenaSpec(side=a['side'], seed=exp['seed'],
                     sensor_noise=profile.ir_noise if a['sensor_noise'] is None else a['sensor_noise'],
                     wheel_slip=profile.wheel_slip if a['wheel_slip'] is None else a['wheel_slip'],
                     heterogeneity=a['heterogeneity'], heterogeneity_sigma=a['heterogeneity_sigma'])


def _run_group(runs: list, substeps: int, on_step: Callable | None = None) -> None:
    """Advance runs of one shape (profile, robots, control period) together to the end.

    A run is a `_Run` (learning) or a `_TestRun` (fixed controllers): anything with
    ``exp``, the step counts, ``change``, ``cycle_rngs``, ``next_slot`` and ``end_slot``.
    ``on_step(step, world, runs)``: after every step (compiled: every ON_STEP_CHUNK steps
    at most; splitting the calls changes no result).
    """
    t_setup = wall_clock.perf_counter()
    exps = [r.exp for r in runs]
    profile = load_profile(exps[0]['arena']['profile'])
    n, s = exps[0]['robots'], profile.n_sensors
    world = BatchWorld(profile, n, [_arena_spec(e, profile) for e in exps],
                       exps[0]['arena']['control_period'], substeps)
    TIMINGS['setup'] += wall_clock.perf_counter() - t_setup
    kind, task = exps[0]['controller']['kind'], exps[0]['learning']['task']
    if plugins.uses_plugins(exps[0]):      # no vectorised form: the per-robot path
        cycle = PerRobotCycle(world.m, s, runs[0].change, kind, n_robots=n, task=task)
    else:
        cycle = BatchCycle(world.m, s, runs[0].change, kind, n_robots=n)
    # Noise ring buffers indexed by the global step: a run writes its next evaluation's
    # draws into its own arena's block when the evaluation starts, every step reads one
    # slice. (arena, step % ring, robot, ...): a run's block is contiguous, so the draws go
    # straight into it (numpy's generators release the GIL: several runs draw at once).
    ring = max(r.randomise_steps + max(r.eval_steps, r.final_steps) for r in runs)
    ir_noise = np.zeros((len(runs), ring, n, s))
    slip = np.ones((len(runs), ring, n, 2))
    never = np.iinfo(np.int64).max
    event = np.full(len(runs), never)          # global step of each run's next phase change
    scoring_at = np.zeros(len(runs), dtype=np.int64)
    ends_at = np.zeros(len(runs), dtype=np.int64)
    begun = np.zeros(len(runs), dtype=np.int64)
    slot_rows: list[list[int]] = [[] for _ in runs]
    step = 0
    # Plug-ins run on the per-robot path (no compiled form).
    compiled = backend_of(exps[0]) == 'numba' and not plugins.uses_plugins(exps[0])
    drawers = _noise_threads(compiled) if len(runs) > 1 else 1
    pool = ThreadPoolExecutor(drawers) if drawers > 1 else None

    def draw(item: tuple[int, int]) -> None:
        i, length = item
        at = step % ring
        first = min(length, ring - at)           # the rest wraps to the ring's start
        world.draw_noise_into(i, ir_noise[i, at:at + first], slip[i, at:at + first])
        if first < length:
            world.draw_noise_into(i, ir_noise[i, :length - first], slip[i, :length - first])

    def begin(ids: list[int]) -> None:
        """The runs ``ids`` start their next evaluations (all at this step)."""
        starts = []
        for i in ids:
            run = runs[i]
            if run.transfer_due:
                world.reconfigure(i, _arena_spec(experiment.transferred(run.exp), profile))
                run.transfer_due = False
            if run.scatter:
                world.place(i)
            eval_steps, tasks = run.next_slot(partial(_centres, world, i))
            slot_rows[i] = [i * n + k for k, _w in tasks]
            if not tasks:
                event[i] = never
                continue
            starts.append((i, tasks, run.randomise_steps + eval_steps))
        if not starts:
            return
        items = [(i, length) for i, _t, length in starts]
        t0 = wall_clock.perf_counter()
        if pool is not None and len(items) > 1:
            # One task per thread (a task per run costs more than its draw).
            list(pool.map(lambda part: [draw(item) for item in part],
                          [items[t::drawers] for t in range(drawers)]))
        else:
            for item in items:
                draw(item)
        TIMINGS['noise'] += wall_clock.perf_counter() - t0
        rows, weights, wheels, at_once = [], [], [], []
        for i, tasks, length in starts:
            run = runs[i]
            rows += slot_rows[i]
            weights += [w for _k, w in tasks]
            # The random wheel speeds from each robot's own generator, as EvaluationCycle.start.
            wheels += [run.cycle_rngs[k].uniform(-1.0, 1.0, 2) for k, _w in tasks]
            begun[i], scoring_at[i], ends_at[i] = step, step + run.randomise_steps, step + length
            event[i] = scoring_at[i]
            if run.randomise_steps == 0:
                at_once.append(i)
        cycle.start(rows, np.array(weights), np.array(wheels))
        if at_once:
            phase(at_once)

    def phase(ids: list[int]) -> None:
        """The runs' next phase changes: randomisation -> scoring, or evaluation done."""
        scoring = [i for i in ids if event[i] == scoring_at[i]]
        ending = [i for i in ids if event[i] != scoring_at[i]]
        if scoring:
            cycle.score([row for i in scoring for row in slot_rows[i]])
            event[scoring] = ends_at[scoring]
        if not ending:
            return
        rows = [row for i in ending for row in slot_rows[i]]
        fitness = cycle.fitness_of(rows).tolist()
        cycle.stop(rows)
        at = 0
        for i in ending:
            mine = slot_rows[i]
            runs[i].end_slot({row - i * n: f for row, f in zip(mine, fitness[at:at + len(mine)])},
                             step - int(begun[i]))
            at += len(mine)
        begin(ending)

    # The fitness term i from what the robots measure, or from the true readings.
    by_measured = np.repeat([r.fitness_measured for r in runs], n)[:, None]
    try:
        begin(list(range(len(runs))))
        if compiled:
            from .kernel import CompiledStepper
            stepper = CompiledStepper(world, cycle, by_measured)
            while (next_event := int(event.min())) < never:
                # All arenas to the next phase change in one compiled call (a hook: chunks).
                t0 = wall_clock.perf_counter()
                while step < next_event:
                    k = next_event - step if on_step is None else min(ON_STEP_CHUNK,
                                                                      next_event - step)
                    stepper.advance(step, k, ir_noise, slip)
                    step += k
                    if on_step is not None:
                        on_step(step, world, runs)
                TIMINGS['stepping'] += wall_clock.perf_counter() - t0
                phase(np.flatnonzero(event == step).tolist())
            return
        fitness_input = ('measured' if by_measured.all() else 'true' if not by_measured.any()
                         else 'mixed')
        # Rays parallel to a wall and rays missing a disc give inf/nan that minima discard.
        with np.errstate(divide='ignore', invalid='ignore'):
            while (next_event := int(event.min())) < never:
                t0 = wall_clock.perf_counter()
                while step < next_event:
                    at = step % ring
                    measured, true = world.sense(ir_noise[:, at].reshape(world.m, s))
                    fit = (measured if fitness_input == 'measured'
                           else true if fitness_input == 'true'
                           else np.where(by_measured, measured, true))
                    rab = world.range_and_bearing() if task == 'aggregation' else (None, None)
                    world.step(cycle.step(measured, fit, *rab), slip[:, at].reshape(world.m, 2))
                    step += 1
                    if on_step is not None:
                        on_step(step, world, runs)
                TIMINGS['stepping'] += wall_clock.perf_counter() - t0
                phase(np.flatnonzero(event == step).tolist())
    finally:
        if pool is not None:
            pool.shutdown()


def _centres(world: BatchWorld, i: int) -> np.ndarray:
    """(N, 2) positions of arena i's robots."""
    centres = world.pos[i * world.n:(i + 1) * world.n]
    return np.column_stack([centres.real, centres.imag])


def _noise_threads(compiled: bool) -> int:
    """Threads drawing the runs' noise: as many as the compiled backend's."""
    if not compiled:
        return 1
    import numba
    return numba.get_num_threads()


def run_batch(items: list[tuple[dict[str, Any], int]], *, final_physics: str = 'pybullet',
              out_dirs: list[str | Path | None] | None = None, substeps: int = BATCH_SUBSTEPS,
              on_iteration: Callable[[int, dict], None] | None = None,
              workers: int = 1, threads: int | None = None,
              on_step: Callable[[int, Any, list[int], list], None] | None = None
              ) -> list[BatchResult]:
    """Run every (resolved experiment, seed) to the end; one BatchResult each, in order.

    ``final_physics``: 'pybullet' (default, reference physics) or 'batch' for the
    reported final test; the batch engine's own final test is always recorded.
    ``out_dirs``: per run a folder for the usual outputs (or None). ``on_iteration``:
    called with (run index, record) for every robot's iteration record (with
    ``workers`` > 1: in this process, once a worker's share of the runs is done).
    ``workers``: processes to spread the runs over (each advances its share as one
    batch); the records do not depend on it. ``threads``: the compiled backend's threads
    per process (default: the cores, shared out between the workers); nor on this.
    ``on_step(step, world, members, runs)`` (e.g. the live view, workers=1 only): after
    the control steps of a group of runs, with its `BatchWorld` (arena j of it is run
    ``members[j]``: rows j*robots to (j+1)*robots) and its runs (``.phase``).
    """
    if final_physics not in ('pybullet', 'batch'):
        raise ValueError(f"final_physics must be 'pybullet' or 'batch', got {final_physics!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f'workers must be an integer >= 1, got {workers!r}')
    exps = []
    for exp, seed in items:
        e = experiment.validate({k: v for k, v in exp.items() if k not in ('dimension', 'particles')})
        e['seed'] = experiment.PARAMETERS['']['seed'].check('seed', seed)
        check_supported(e)
        exps.append(e)
    out_dirs = list(out_dirs) if out_dirs is not None else [None] * len(exps)
    if len(out_dirs) != len(exps):
        raise ValueError('out_dirs must have one entry per run')
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):
        raise ValueError(f'threads must be an integer >= 1, got {threads!r}')
    if on_step is not None and workers > 1:
        raise ValueError('on_step watches the runs in this process: it needs workers=1')
    if workers > 1 and len(exps) > 1:
        return _run_parallel(exps, out_dirs, final_physics, substeps, on_iteration, workers,
                             threads)
    if threads is not None and any(backend_of(e) == 'numba' for e in exps):
        import numba
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    writers: dict[tuple[int, int], RecordWriter] = {}
    for i, (exp, out) in enumerate(zip(exps, out_dirs)):
        if out is not None:
            write_run(exp, out)
            for k in range(exp['robots']):
                writers[i, k] = RecordWriter(Path(out) / f'robot_{k}.jsonl')

    def on_record(i: int, k: int, record: dict) -> None:
        if (i, k) in writers:
            writers[i, k].write(record)
        if on_iteration is not None:
            on_iteration(i, record)

    groups: dict[tuple, list[int]] = {}
    for i, exp in enumerate(exps):
        groups.setdefault(_group_key(exp), []).append(i)
    results: list[BatchResult | None] = [None] * len(exps)
    try:
        for members in groups.values():
            start = wall_clock.perf_counter()
            profile = load_profile(exps[members[0]]['arena']['profile'])
            runs = [_Run(exps[i], profile, partial(on_record, i)) for i in members]
            TIMINGS['setup'] += wall_clock.perf_counter() - start
            _run_group(runs, substeps, None if on_step is None else
                       partial(_watch, on_step, members))
            learn_wall = (wall_clock.perf_counter() - start) / len(members)
            for j, run in enumerate(runs):
                i = members[j]
                t0 = wall_clock.perf_counter()
                results[i] = _finish(run, final_physics, writers, i)
                TIMINGS['final'] += wall_clock.perf_counter() - t0
                results[i].wall_time_s = learn_wall + wall_clock.perf_counter() - t0
    finally:
        for w in writers.values():
            w.close()
    return results


def _watch(on_step: Callable, members: list[int], step: int, world: Any, runs: list) -> None:
    on_step(step, world, members, runs)


def _run_parallel(exps: list[dict[str, Any]], out_dirs: list, final_physics: str,
                  substeps: int, on_iteration, workers: int,
                  threads: int | None) -> list[BatchResult]:
    """Split the runs (grouped by shape) into contiguous shares, one batch per process."""
    order = [i for key in dict.fromkeys(_group_key(e) for e in exps)
             for i in range(len(exps)) if _group_key(exps[i]) == key]
    shares = [order[w::workers] for w in range(workers)]
    shares = [sorted(sh) for sh in shares if sh]
    # fork: workers inherit the imported modules; but a process whose compiled backend
    # has started its thread pool cannot be forked safely, so then spawn.
    compiled = any(backend_of(e) == 'numba' for e in exps)
    context = multiprocessing.get_context('spawn' if compiled else 'fork')
    if threads is None and compiled:
        threads = max(1, (os.cpu_count() or 1) // len(shares))
    results: list[BatchResult | None] = [None] * len(exps)
    with ProcessPoolExecutor(max_workers=len(shares), mp_context=context) as pool:
        futures = [pool.submit(run_batch, [(exps[i], exps[i]['seed']) for i in sh],
                               final_physics=final_physics, substeps=substeps,
                               out_dirs=[out_dirs[i] for i in sh], threads=threads)
                   for sh in shares]
        for sh, future in zip(shares, futures):
            for i, result in zip(sh, future.result()):
                results[i] = result
                if on_iteration is not None:
                    for records in result.records:
                        for record in records:
                            if record['type'] == 'iteration':
                                on_iteration(i, record)
    return results


def _finish(run: _Run, final_physics: str, writers: dict, i: int) -> BatchResult:
    exp = run.exp
    n = run.n
    # In final-run order: run r was robot r % n's (r // n)-th evaluation.
    batch_samples = [run.final_batch[r % n][r // n] for r in range(exp['learning']['final_runs'])]
    if final_physics == 'pybullet' and exp['learning']['final_runs'] > 0:
        samples = reference_final_test(experiment.transferred(exp), run.best[0])
    else:
        samples = batch_samples
    for k in range(n):
        record = run.final_record(k, runs_of(list(samples), k, n), final_physics)
        run.records[k].append(record)
        if (i, k) in writers:
            writers[i, k].write(record)
    return BatchResult(seed=exp['seed'], records=run.records, best_position=run.best[0],
                       best_estimate=run.best[1], final_samples_batch=batch_samples,
                       final_samples=list(samples), final_physics=final_physics,
                       sim_time_s=run.sim_time)


class _TestRun:
    """A run that only tests a fixed controller: every robot runs it, ``runs`` times."""

    def __init__(self, exp: dict[str, Any], weights: np.ndarray, runs: int, profile: RobotProfile):
        self.exp = exp
        self.n = exp['robots']
        learn = exp['learning']
        period = exp['arena']['control_period']
        self.change = experiment.wheel_change_per_step(profile.max_acceleration,
                                                       profile.max_speed, period)
        self.randomise_steps = steps_for(learn['randomise_s'], period)
        self.eval_steps = self.final_steps = max(1, steps_for(learn['final_eval_s'], period))
        seqs = np.random.SeedSequence([exp['seed'], 0x7E57]).spawn(self.n)
        self.cycle_rngs = [np.random.default_rng(q) for q in seqs]
        self.weights = np.asarray(weights, dtype=float)
        self.fitness_measured = learn['fitness_sensing'] == 'measured'
        self.scatter = experiment.scatter_steps(exp) > 0
        self.transfer_due = False           # a fixed controller's test stays in one world
        self.left = runs
        self.samples: list[float] = []

    def next_slot(self, _positions: Callable[[], np.ndarray]
                  ) -> tuple[int, list[tuple[int, np.ndarray]]]:
        return self.eval_steps, [(k, self.weights) for k in range(min(self.n, self.left))]

    def end_slot(self, fitness: dict[int, float], _steps: int) -> None:
        self.samples.extend(fitness[k] for k in sorted(fitness))
        self.left -= len(fitness)


def evaluate_controllers(exp: dict[str, Any], controllers: list[np.ndarray], runs: int,
                         seeds: list[int] | None = None,
                         substeps: int = BATCH_SUBSTEPS) -> list[list[float]]:
    """Fitness samples of each controller: ``runs`` evaluations in the batch engine.

    Like the final test: all robots of an arena run the controller at once (pose
    randomisation, then ``final_eval_s``); one arena per controller, seeded with
    ``seeds[i]`` (default: the experiment's seed) for placement and noise.
    """
    profile = load_profile(exp['arena']['profile'])
    seeds = seeds if seeds is not None else [exp['seed']] * len(controllers)
    tests = [_TestRun(dict(exp, seed=seed), w, runs, profile)
             for w, seed in zip(controllers, seeds)]
    _run_group(tests, substeps)
    return [t.samples for t in tests]


def reference_final_test(exp: dict[str, Any], weights: list[float]) -> list[float]:
    """The final test of ``weights`` in the PyBullet arena with the run's arena settings."""
    from ..analyse import final_test
    from ..inprocess import arena_config
    learn = exp['learning']
    samples = final_test(lambda run, rng: weights, config=arena_config(exp),
                         runs=learn['final_runs'], eval_s=learn['final_eval_s'],
                         randomise_s=learn['randomise_s'], seed=exp['seed'],
                         fitness_sensing=learn['fitness_sensing'],
                         kind=exp['controller']['kind'], task=learn['task'])
    return [float(s) for s in samples]


