"""Grey wolf optimiser (``gwo``; Mirjalili 2014) in the distributed form of Fan et al. 2017.

Each robot holds ``ppr`` wolves, evaluates each wolf's position once per
iteration and shares them (``is_pbest=True``: the sender's current wolves).
Alpha, beta and delta are the three best distinct candidates *known in the
robot's communication neighbourhood*: the robot keeps its leaders (best so
far, as in Mirjalili's reference code) and updates them with its own wolves
and the wolves its neighbours share. Then (Fan Eq. 4-5)::

    X_L = x_L - (2 a r1 - a) |2 r2 x_L - x|,   L in {alpha, beta, delta}
    x   = (X_alpha + X_beta + X_delta) / 3

with r1, r2 ~ U[0, 1]^D and a decreasing linearly from ``gwo_a0`` (Mirjalili, Fan:
2) to 0 over ``gwo_iterations`` (the run's iterations unless set; Fan: 50). With fewer than three known candidates the best
ones are repeated. Positions are clipped to the bounds when configured.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..protocol import CandidateId, CandidateReport, ShareMessage
from .base import EvalTask, OptimiserConfig
from .common import BookAgent, cid_from_list, cid_to_list, clip_to_bounds


class GreyWolfAgent(BookAgent):
    def __init__(self, config: OptimiserConfig, robot_index: int, rng: np.random.Generator):
        super().__init__(config, robot_index, rng)
        self.x = rng.uniform(config.init_low, config.init_high, (self.ppr, self.dim))
        # Leaders: (value, id, position), best first; remembered across iterations.
        self.leaders: list[tuple[float, CandidateId, np.ndarray]] = []
        self._start_round()

    def _ids(self) -> list[CandidateId]:
        return [CandidateId(p, self.iteration) for p in self.particles]

    def _start_round(self) -> None:
        self.samples = {p: [] for p in self.particles}
        self._tasks = []
        for j, cid in enumerate(self._ids()):
            self._entry(cid, self.x[j])
            self._tasks.append(EvalTask(cid, self.x[j].copy()))

    def _reports(self) -> list[CandidateReport]:
        return [CandidateReport(c, self.x[j].copy(), self.own_stats(c).copy(), True)
                for j, c in enumerate(self._ids())]

    def _end_round(self, inbox: list[ShareMessage]) -> bool:
        offers = {c: (v, c, p) for v, c, p in self.leaders}
        for c in self._ids() + [r.id for m in inbox for r in m.reports if r.is_pbest]:
            offers[c] = (self.merged(c).mean, c, self.book[c].position.copy())
        # Best first; ties to the lower particle index, then the older candidate.
        self.leaders = sorted(offers.values(), key=lambda t: (-t[0], t[1].particle, t[1].born))[:3]
        lead = [self.leaders[min(i, len(self.leaders) - 1)][2] for i in range(3)]
        a = self.config.gwo_a0 * max(0.0, 1.0 - self.iteration / self.config.gwo_iterations)
        evaluated = self.x.copy()
        moves = []
        for xl in lead:
            r1 = self.rng.random(self.x.shape)
            r2 = self.rng.random(self.x.shape)
            moves.append(xl - (2.0 * a * r1 - a) * np.abs(2.0 * r2 * xl - self.x))
        self.x = clip_to_bounds(sum(moves) / 3.0, self.config)
        self._record = self._make_record(evaluated, a)
        self.iteration += 1
        self._prune(set())
        return True

    def _make_record(self, evaluated: np.ndarray, a: float) -> dict[str, Any]:
        parts = []
        for j, (p, cid) in enumerate(zip(self.particles, self._ids())):
            st = self.merged(cid)
            parts.append({'particle': p, 'position': evaluated[j].tolist(),
                          'next_position': self.x[j].tolist(), 'pbest_position': evaluated[j].tolist(),
                          'pbest_mean': st.mean, 'pbest_n': st.n, 'pbest_std': st.std,
                          'samples': list(self.samples[p])})
        return {'iteration': self.iteration, 'algorithm': 'gwo', 'robot_index': self.robot_index,
                'particles': parts, 'a': a,
                'leaders': [{'id': cid_to_list(c), 'value': v} for v, c, _ in self.leaders],
                'neighbours': list(self.neighbours_used), 'evaluations': self.evaluations}

    def best(self) -> tuple[np.ndarray, float, int]:
        """The alpha: the best candidate this robot knows (its own or a neighbour's)."""
        if not self.leaders:
            return self.x[0].copy(), float('-inf'), 0
        v, c, pos = self.leaders[0]
        return pos.copy(), v, max(1, self.merged(c).n)

    def state_dict(self) -> dict[str, Any]:
        s = self._base_state()
        s.update(x=self.x.tolist(),
                 leaders=[[v, cid_to_list(c), p.tolist()] for v, c, p in self.leaders])
        return s

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self._load_base_state(state)
        self.x = np.asarray(state['x'], dtype=float).reshape(self.ppr, self.dim)
        self.leaders = [(float(v), cid_from_list(c), np.asarray(p, dtype=float))
                        for v, c, p in state['leaders']]
