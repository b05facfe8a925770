"""Machinery shared by every per-robot optimiser: task queue, candidate book, messages.

The *candidate book* holds, for every candidate this robot knows, its position and
the latest report of every evaluator (this robot included) with that evaluator's
own cumulative samples. Merged statistics combine the evaluators in index order, so
a duplicated or re-sent message never double-counts samples and the result does not
depend on arrival order. Every algorithm derives from ``BookAgent``:

* ``_start_round()`` fills ``self._tasks`` (the evaluations of the current round);
* ``_close_round()`` runs once, when the round's evaluations are done (before sharing);
* ``_reports()`` lists what to broadcast;
* ``_end_round(inbox)`` digests the neighbours' messages; True when the iteration ends.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..protocol import CandidateId, CandidateReport, ShareMessage, validation_error
from ..stats import RunningStats
from .base import Agent, EvalTask, OptimiserConfig

Stamp = tuple[int, int, int]          # (epoch, iteration, round) of the message a report came in


class _Entry:
    """One candidate: its position (D,) and the latest stats per evaluator."""

    __slots__ = ('position', 'by')

    def __init__(self, position: np.ndarray):
        self.position = np.array(position, dtype=float)
        self.by: dict[int, tuple[Stamp, RunningStats]] = {}


def cid_to_list(cid: CandidateId | None) -> list[int] | None:
    return None if cid is None else [cid.particle, cid.born]


def cid_from_list(v: list[int] | None) -> CandidateId | None:
    return None if v is None else CandidateId(int(v[0]), int(v[1]))


def clip_to_bounds(x: np.ndarray, config: OptimiserConfig) -> np.ndarray:
    """Positions clipped to the configured box (like pyswarms' 'nearest'); x any shape."""
    if config.bounds_low is None:
        return x
    return np.clip(x, config.bounds_low, config.bounds_high)


STRUCTURAL_FIELDS = ('algorithm', 'dim', 'n_robots', 'population', 'homogeneous')


class BookAgent(Agent):
    """Common base: one task queue per round, the candidate book, validation, state."""

    def __init__(self, config: OptimiserConfig, robot_index: int, rng: np.random.Generator):
        super().__init__(config, robot_index, rng)
        if not 0 <= robot_index < config.n_robots:
            raise ValueError(f'robot_index must be in [0, {config.n_robots}), got {robot_index}')
        self.dim = config.dim
        self.ppr = config.particles_per_robot
        self.book: dict[CandidateId, _Entry] = {}
        self._tasks: list[EvalTask] = []
        self._cursor = 0
        self._closed = False
        self.rejected = 0                      # messages dropped by validation
        self.neighbours_used: list[int] = []   # senders absorbed in the last round
        self.samples: dict[int, list[float]] = {p: [] for p in self.particles}
        self._record: dict[str, Any] = {}

    # ------------------------------------------------------------------ book
    def _entry(self, cid: CandidateId, position: np.ndarray) -> _Entry:
        e = self.book.get(cid)
        if e is None:
            e = self.book[cid] = _Entry(position)
        return e

    def own_stats(self, cid: CandidateId) -> RunningStats:
        e = self.book.get(cid)
        if e is None or self.robot_index not in e.by:
            return RunningStats()
        return e.by[self.robot_index][1]

    def merged(self, cid: CandidateId) -> RunningStats:
        """Samples of ``cid`` over every evaluator heard from (self included)."""
        e = self.book.get(cid)
        if e is None:
            return RunningStats()
        if len(e.by) == 1:                 # the common case, as combine gives it
            (_stamp, st), = e.by.values()
            return st.copy() if st.n else RunningStats()
        return RunningStats.combine(e.by[k][1] for k in sorted(e.by))

    def _push_own(self, cid: CandidateId, position: np.ndarray, fitness: float) -> None:
        e = self._entry(cid, position)
        stamp, st = e.by.get(self.robot_index, ((self.epoch, self.iteration, self.round),
                                                RunningStats()))
        st = st.copy()
        st.push(float(fitness))
        e.by[self.robot_index] = ((self.epoch, self.iteration, self.round), st)

    def _store(self, sender: int, stamp: Stamp, rep: CandidateReport) -> None:
        e = self._entry(rep.id, rep.position)
        old = e.by.get(sender)
        # Latest report per (candidate, evaluator): an older or duplicated one changes nothing.
        if old is None or stamp >= old[0]:
            e.by[sender] = (stamp, rep.stats.copy())

    def _prune(self, keep: set[CandidateId]) -> None:
        for cid in [c for c in self.book if c not in keep]:
            del self.book[cid]

    # ------------------------------------------------------------------ protocol
    def next_task(self) -> EvalTask | None:
        if self._cursor < len(self._tasks):
            t = self._tasks[self._cursor]
            return EvalTask(t.id, t.position.copy())
        return None

    def tell(self, task: EvalTask, fitness: float) -> None:
        if self._cursor >= len(self._tasks):
            raise ValueError('tell: no evaluation pending in this round')
        expected = self._tasks[self._cursor]
        if task.id != expected.id:
            raise ValueError(f'tell: expected a sample of {expected.id}, got {task.id}')
        if not math.isfinite(fitness):
            raise ValueError(f'tell: fitness must be finite, got {fitness}')
        self._cursor += 1
        self.evaluations += 1
        self._push_own(expected.id, expected.position, fitness)
        if expected.id.particle in self.samples:
            self.samples[expected.id.particle].append(float(fitness))

    def share(self) -> ShareMessage:
        self._ensure_closed()
        return ShareMessage(self.robot_name, self.robot_index, self.epoch, self.iteration,
                            self.round, False, self._reports())

    def absorb(self, messages: list[ShareMessage]) -> bool:
        self._ensure_closed()
        inbox = self._ingest(messages)
        ended = self._end_round(inbox)
        self._closed = False
        self._tasks, self._cursor = [], 0
        if ended:
            self.round = 0
        else:
            self.round += 1
        self._start_round()
        return ended

    def _ensure_closed(self) -> None:
        if self._cursor < len(self._tasks):
            raise ValueError(f'{self._cursor}/{len(self._tasks)} evaluations of the round done; '
                             'finish them before share/absorb')
        if not self._closed:
            self._close_round()
            self._closed = True

    def _ingest(self, messages: list[ShareMessage]) -> list[ShareMessage]:
        """Valid messages of other robots, the latest per sender, their reports stored."""
        latest: dict[int, ShareMessage] = {}
        for m in messages:
            err = validation_error(m, dim=self.dim, n_robots=self.config.n_robots,
                                   n_particles=self.config.particles_total,
                                   iteration=self.iteration)
            if err is not None:
                self.rejected += 1          # never adopt an invalid claim
                continue
            if m.sender_index == self.robot_index:
                continue
            old = latest.get(m.sender_index)
            if old is None or (m.epoch, m.iteration, m.round) >= (old.epoch, old.iteration, old.round):
                latest[m.sender_index] = m
        inbox = [latest[k] for k in sorted(latest)]
        for m in inbox:
            for rep in m.reports:
                self._store(m.sender_index, (m.epoch, m.iteration, m.round), rep)
        self.neighbours_used = [m.sender_index for m in inbox]
        return inbox

    # ------------------------------------------------------------------ hooks
    def _start_round(self) -> None:
        raise NotImplementedError

    def _close_round(self) -> None:
        pass

    def _reports(self) -> list[CandidateReport]:
        raise NotImplementedError

    def _end_round(self, inbox: list[ShareMessage]) -> bool:
        raise NotImplementedError

    def record(self) -> dict[str, Any]:
        return self._record

    # ------------------------------------------------------------------ state
    def _base_state(self) -> dict[str, Any]:
        book = []
        for cid in sorted(self.book):
            e = self.book[cid]
            book.append({'id': cid_to_list(cid), 'position': e.position.tolist(),
                         'by': [[k, list(e.by[k][0]), e.by[k][1].to_dict()] for k in sorted(e.by)]})
        return {
            'algorithm': self.config.algorithm, 'config': self.config.to_dict(),
            'robot_index': self.robot_index, 'epoch': self.epoch, 'iteration': self.iteration,
            'round': self.round, 'evaluations': self.evaluations, 'rejected': self.rejected,
            'rng': self.rng.bit_generator.state, 'book': book,
            'tasks': [[cid_to_list(t.id), t.position.tolist()] for t in self._tasks],
            'cursor': self._cursor, 'closed': self._closed,
            'neighbours_used': list(self.neighbours_used),
            'samples': [[p, list(v)] for p, v in self.samples.items()],
            'record': self._record,
        }

    def _load_base_state(self, s: dict[str, Any]) -> None:
        # Only the shape of the swarm must match; tuning (w, budgets, iterations...) may
        # change between the saved run and this one, e.g. when moving to real robots.
        saved, mine = s.get('config') or {}, self.config.to_dict()
        changed = [k for k in STRUCTURAL_FIELDS if saved.get(k) != mine.get(k)]
        if changed or s.get('robot_index') != self.robot_index:
            what = f'different {", ".join(changed)}' if changed else 'another robot'
            raise ValueError(f'load_state_dict: the state belongs to {what}')
        self.epoch, self.iteration, self.round = int(s['epoch']), int(s['iteration']), int(s['round'])
        self.evaluations, self.rejected = int(s['evaluations']), int(s['rejected'])
        self.rng.bit_generator.state = s['rng']
        self.book = {}
        for item in s['book']:
            e = _Entry(np.asarray(item['position'], dtype=float))
            for k, stamp, st in item['by']:
                e.by[int(k)] = (tuple(int(v) for v in stamp), RunningStats.from_dict(st))
            self.book[cid_from_list(item['id'])] = e
        self._tasks = [EvalTask(cid_from_list(i), np.asarray(p, dtype=float)) for i, p in s['tasks']]
        self._cursor, self._closed = int(s['cursor']), bool(s['closed'])
        self.neighbours_used = [int(v) for v in s['neighbours_used']]
        self.samples = {int(p): [float(x) for x in v] for p, v in s['samples']}
        self._record = s['record']
