"""PSO with Optimal Computing Budget Allocation (lecture W11, Approaches 3 and 4).

``pso_ocba`` (distributed, "Distributed PSO OCBA"), per iteration t and robot:

* round 0: sample each own new position ``ocba_n0`` times (personal bests keep
  their earlier samples; at t = 0 there are only positions), share;
* rounds 1..R-1: over the candidate set (own and heard-of new positions and
  personal bests of the neighbourhood particles), first give every candidate
  with fewer than two merged samples the samples it lacks, then allocate the
  rest with ``ocba_allocate`` on the merged statistics; evaluate the allocated
  candidates (possibly neighbours'), share the robot's own cumulative samples
  of every candidate it sampled, absorb;
* after the last round: personal best update on merged means, neighbourhood
  best = best merged mean among the neighbourhood's candidates (or Pugh's rule),
  Eq. 2 move.

Each allocation round hands out ``ocba_delta * ppr`` samples (every particle of
the robot does "its own" Delta step, pooled over the robot's candidate set) and
the last round the remainder, so a robot spends exactly ``ocba_budget * ppr``
evaluations per iteration in R = 1 + ceil((budget - n0) / delta) rounds: R
depends only on the configuration, so every robot's barriers line up.

``pso_ocba_central`` ("Centralized PSO OCBA"): one manager holding the whole
population (``n_robots`` must be 1; to run it on a swarm use
``homogeneous=True``, which replicates the manager on every robot, or
``pso_ocba`` with the global neighbourhood, its distributed equivalent). One
round per iteration: all new positions n0 times, then steps of Delta samples
over all positions and personal bests, allocated lazily in ``next_task`` from
the samples told so far, until ``ocba_budget * Np`` evaluations are spent.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..ocba import ocba_allocate
from ..protocol import CandidateId, CandidateReport, ShareMessage
from .base import EvalTask, OptimiserConfig
from .common import cid_from_list, cid_to_list
from .pso import PSOAgent


class OCBAPSOAgent(PSOAgent):
    """Distributed PSO-OCBA (``pso_ocba``)."""

    def __init__(self, config: OptimiserConfig, robot_index: int, rng: np.random.Generator):
        self.candidates: list[CandidateId] = []
        self._heard: dict[int, CandidateId] = {}        # neighbour particle -> its pbest
        super().__init__(config, robot_index, rng)

    @property
    def n_rounds(self) -> int:
        c = self.config
        return 1 + math.ceil((c.ocba_budget - c.ocba_n0) / c.ocba_delta)

    def _round_budget(self, r: int) -> int:
        c = self.config
        left = c.ocba_budget - c.ocba_n0 - (r - 1) * c.ocba_delta
        return min(c.ocba_delta, left) * self.ppr

    # ------------------------------------------------------------ candidates
    def _own_candidates(self) -> list[CandidateId]:
        out = [CandidateId(p, self.iteration) for p in self.particles]
        return out + [c for c in self.pbest_id if c is not None]

    def _refresh_candidates(self, inbox: list[ShareMessage]) -> None:
        """Own candidates + neighbourhood particles' new positions and personal bests."""
        for p, cid in self._heard_pbests(inbox).items():
            if p not in self.particles:
                self._heard[p] = cid
        cands = set(self._own_candidates()) | set(self.candidates)
        allowed = self._neighbourhood_particles({m_rep.id.particle for m in inbox
                                                 for m_rep in m.reports})
        for m in inbox:
            for rep in m.reports:
                q = rep.id.particle
                if q in allowed and (rep.id.born == self.iteration or self._heard.get(q) == rep.id):
                    cands.add(rep.id)
        self.candidates = sorted(cands)

    def _neighbourhood_particles(self, heard: set[int]) -> set[int]:
        if self.config.neighbourhood != 'ring':
            return heard | set(self.particles)
        out = set(self.particles)
        for p in self.particles:
            out.update(self._allowed(p, heard | set(self.particles)))
        return out

    def _allocate(self, budget: int, cands: list[CandidateId]) -> list[EvalTask]:
        """``budget`` samples over ``cands``: missing ones first, then OCBA."""
        stats = [self.merged(c) for c in cands]
        extra = np.zeros(len(cands), dtype=np.int64)
        left = budget
        for i, st in enumerate(stats):            # a variance needs two samples
            give = min(max(0, 2 - st.n), left)
            extra[i] += give
            left -= give
        if left > 0:
            # Real counts: ocba_allocate treats candidates with < 2 samples as of unknown
            # variance; counting the scheduled top-ups would make them look certain.
            extra += ocba_allocate(np.array([s.mean for s in stats]),
                                   np.array([s.std for s in stats]),
                                   np.array([s.n for s in stats]), left, maximise=True)
        tasks = []
        for c, k in zip(cands, extra):
            pos = self.book[c].position
            tasks += [EvalTask(c, pos.copy()) for _ in range(int(k))]
        return tasks

    # ------------------------------------------------------------ rounds
    def _start_round(self) -> None:
        if self.round == 0:
            self.samples = {p: [] for p in self.particles}
            self._heard = {}
            tasks = []
            for j, p in enumerate(self.particles):
                cid = CandidateId(p, self.iteration)
                self._entry(cid, self.x[j])
                tasks += [EvalTask(cid, self.x[j].copy()) for _ in range(self.config.ocba_n0)]
            self._tasks = tasks + self._confirm_tasks()
            self.candidates = self._own_candidates()
        else:
            self._tasks = self._allocate(self._round_budget(self.round), self.candidates)

    def _close_round(self) -> None:
        pass                                   # personal bests change after the last round

    def _reports(self) -> list[CandidateReport]:
        own = set(self._own_candidates())
        pbests = {c for c in self.pbest_id if c is not None}
        out = []
        for cid in sorted(self.book):
            st = self.own_stats(cid)
            if cid in own or st.n > 0:
                out.append(CandidateReport(cid, self.book[cid].position.copy(), st.copy(),
                                           cid in pbests))
        return out

    def _end_round(self, inbox: list[ShareMessage]) -> bool:
        self._refresh_candidates(inbox)
        if self.round + 1 < self.n_rounds:
            return False
        self._update_pbests()
        return self._end_iteration(inbox)

    def _options(self, inbox: list[ShareMessage]) -> dict[int, list[CandidateId]]:
        """particle -> its candidates (new position and personal best) known to this robot."""
        out: dict[int, list[CandidateId]] = {}
        for c in self.candidates:
            out.setdefault(c.particle, []).append(c)
        for j, p in enumerate(self.particles):     # the freshly updated own personal bests
            if self.pbest_id[j] not in out[p]:
                out[p].append(self.pbest_id[j])
        return out

    def _keep(self) -> set[CandidateId]:
        # Candidates of the iteration just ended may be someone's personal best now.
        return (set(self.candidates) | {c for c in self.pbest_id if c is not None}
                | self._confirm_keep())

    # ------------------------------------------------------------ state
    def state_dict(self) -> dict[str, Any]:
        s = super().state_dict()
        s['candidates'] = [cid_to_list(c) for c in self.candidates]
        s['heard'] = [[p, cid_to_list(c)] for p, c in sorted(self._heard.items())]
        return s

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self.candidates = [cid_from_list(c) for c in state['candidates']]
        self._heard = {int(p): cid_from_list(c) for p, c in state['heard']}


class CentralOCBAPSOAgent(OCBAPSOAgent):
    """Centralised PSO-OCBA (``pso_ocba_central``): one agent holds all particles."""

    def __init__(self, config: OptimiserConfig, robot_index: int, rng: np.random.Generator):
        if config.n_robots != 1:
            raise ValueError('pso_ocba_central is a single manager: n_robots must be 1 '
                             '(use homogeneous=True to replicate it on a swarm, or pso_ocba '
                             'with the global neighbourhood)')
        self._left = 0
        super().__init__(config, robot_index, rng)

    @property
    def n_rounds(self) -> int:
        return 1

    def _start_round(self) -> None:
        super()._start_round()                          # round 0: positions n0 times
        self._left = (self.config.ocba_budget - self.config.ocba_n0) * self.ppr

    def next_task(self) -> EvalTask | None:
        if self._cursor == len(self._tasks) and self._left > 0:
            # Lazy OCBA step on the samples told so far (lecture: lines 7-12).
            step = min(self.config.ocba_delta, self._left)
            self._left -= step
            self._tasks += self._allocate(step, self.candidates)
        return super().next_task()

    def _ensure_closed(self) -> None:
        if self._left > 0:
            raise ValueError(f'{self._left} OCBA samples of the iteration still to take')
        super()._ensure_closed()

    def state_dict(self) -> dict[str, Any]:
        s = super().state_dict()
        s['left'] = self._left
        return s

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self._left = int(state['left'])
