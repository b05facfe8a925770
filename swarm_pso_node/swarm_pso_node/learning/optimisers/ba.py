"""Bat algorithm (``ba``; Yang 2010) in the distributed form of Fan et al. (WSC 2017).

Each robot holds ``ppr`` bats. Per iteration a bat proposes a new solution,
the robot evaluates it once, and (Fan Eq. 2-3, Yang's rules)::

    f = fmin + (fmax - fmin) beta,        beta ~ U[0, 1]
    v = v + (x* - x) f,  |v| <= vmax,     x_new = x + v
    if rand > r_i:  x_new = x* + eps * mean(A),  eps ~ U[-1, 1]^D   (random walk near x*)
    accept x_new if it improves the bat's fitness and rand < A_i; then
    A_i = alpha A_i,  r_i = r0 (1 - exp(-gamma t))

x* is "the global best information obtained so far" *in the communication
neighbourhood*: the best of the robot's remembered x*, its own bats' best
solutions and the bests its neighbours share this iteration (each robot shares
the best solution of each of its bats, ``is_pbest=True``). Iteration 0 only
evaluates the initial positions (velocities 0).

Choices (Fan gives no numbers): fmin = 0, fmax = 2, A0 = 1, r0 = 0.5,
alpha = gamma = 0.9 (Yang's defaults, the config's ``ba_*`` keys). The attraction
is a documented switch, ``ba_attraction``: ``toward`` (default) writes (x* - x);
``printed`` uses Fan's Eq. 2 (and Yang's) as printed, (x - x*), which accumulated in
v pushes bats away from x*, the well-known sign slip. ``vmax`` clamps the velocity
as in PSO.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..protocol import CandidateId, CandidateReport, ShareMessage
from .base import EvalTask, OptimiserConfig
from .common import BookAgent, cid_from_list, cid_to_list, clip_to_bounds


class BatAgent(BookAgent):
    def __init__(self, config: OptimiserConfig, robot_index: int, rng: np.random.Generator):
        super().__init__(config, robot_index, rng)
        shape = (self.ppr, self.dim)
        self.x = rng.uniform(config.init_low, config.init_high, shape)   # accepted positions
        self.v = np.zeros(shape)
        self.fit = np.full(self.ppr, -np.inf)                            # fitness of x
        self.loud = np.full(self.ppr, float(config.ba_loudness))
        self.pulse = np.full(self.ppr, float(config.ba_pulse_rate))
        self.proposal = self.x.copy()                                    # evaluated this iteration
        self.best_id: list[CandidateId | None] = [None] * self.ppr       # each bat's best
        self.best_pos = self.x.copy()
        self.gbest_id: CandidateId | None = None                         # x* and its estimate
        self.gbest_pos = self.x[0].copy()
        self.gbest_val = -math.inf
        self._start_round()

    def _start_round(self) -> None:
        self.samples = {p: [] for p in self.particles}
        self._tasks = []
        for j, p in enumerate(self.particles):
            cid = CandidateId(p, self.iteration)
            self._entry(cid, self.proposal[j])
            self._tasks.append(EvalTask(cid, self.proposal[j].copy()))

    def _close_round(self) -> None:
        c = self.config
        for j, p in enumerate(self.particles):
            cid = CandidateId(p, self.iteration)
            f_new = self.own_stats(cid).mean
            if self.iteration == 0:
                self.fit[j] = f_new
            elif f_new > self.fit[j] and self.rng.random() < self.loud[j]:
                self.x[j], self.fit[j] = self.proposal[j], f_new
                self.loud[j] *= c.ba_alpha
                self.pulse[j] = c.ba_pulse_rate * (1.0 - math.exp(-c.ba_gamma * self.iteration))
            old = self.best_id[j]
            if old is None or f_new > self.merged(old).mean:
                self.best_id[j], self.best_pos[j] = cid, self.proposal[j]
            self._offer(cid, f_new)

    def _offer(self, cid: CandidateId, value: float) -> None:
        if value > self.gbest_val or self.gbest_id is None:
            self.gbest_id, self.gbest_val = cid, value
            self.gbest_pos = self.book[cid].position.copy()

    def _reports(self) -> list[CandidateReport]:
        return [CandidateReport(c, self.best_pos[j].copy(), self.own_stats(c).copy(), True)
                for j, c in enumerate(self.best_id)]

    def _end_round(self, inbox: list[ShareMessage]) -> bool:
        for m in inbox:
            for rep in m.reports:
                if rep.is_pbest:
                    self._offer(rep.id, self.merged(rep.id).mean)
        c = self.config
        evaluated = self.proposal.copy()
        freq = c.ba_fmin + (c.ba_fmax - c.ba_fmin) * self.rng.random(self.ppr)
        pull = self.gbest_pos - self.x if c.ba_attraction == 'toward' else self.x - self.gbest_pos
        self.v = np.clip(self.v + pull * freq[:, None], -c.vmax, c.vmax)
        prop = self.x + self.v
        walk = self.rng.random(self.ppr) > self.pulse
        eps = self.rng.uniform(-1.0, 1.0, (self.ppr, self.dim))
        prop[walk] = self.gbest_pos + eps[walk] * float(self.loud.mean())
        self.proposal = clip_to_bounds(prop, c)
        self._record = self._make_record(evaluated)
        self.iteration += 1
        keep = {b for b in self.best_id if b is not None}
        if self.gbest_id is not None and self.gbest_id in self.book:
            keep.add(self.gbest_id)
        self._prune(keep)
        return True

    def _make_record(self, evaluated: np.ndarray) -> dict[str, Any]:
        parts = []
        for j, p in enumerate(self.particles):
            st = self.merged(self.best_id[j])
            parts.append({'particle': p, 'position': evaluated[j].tolist(),
                          'next_position': self.proposal[j].tolist(),
                          'pbest_id': cid_to_list(self.best_id[j]),
                          'pbest_position': self.best_pos[j].tolist(), 'pbest_mean': st.mean,
                          'pbest_n': st.n, 'pbest_std': st.std, 'loudness': float(self.loud[j]),
                          'pulse_rate': float(self.pulse[j]), 'samples': list(self.samples[p])})
        return {'iteration': self.iteration, 'algorithm': 'ba', 'robot_index': self.robot_index,
                'particles': parts, 'gbest_id': cid_to_list(self.gbest_id),
                'gbest_value': self.gbest_val, 'neighbours': list(self.neighbours_used),
                'evaluations': self.evaluations}

    def best(self) -> tuple[np.ndarray, float, int]:
        known = [(self.merged(c).mean, -j, j) for j, c in enumerate(self.best_id) if c is not None]
        if not known:
            return self.x[0].copy(), float('-inf'), 0
        j = max(known)[2]
        st = self.merged(self.best_id[j])
        return self.best_pos[j].copy(), st.mean, st.n

    _ARRAYS = ('x', 'v', 'fit', 'loud', 'pulse', 'proposal', 'best_pos', 'gbest_pos')

    def state_dict(self) -> dict[str, Any]:
        s = self._base_state()
        for name in self._ARRAYS:
            s[name] = [float(v) if math.isfinite(v) else None
                       for v in np.asarray(getattr(self, name)).ravel()]
        s.update(best_id=[cid_to_list(c) for c in self.best_id], gbest_id=cid_to_list(self.gbest_id),
                 gbest_val=self.gbest_val if math.isfinite(self.gbest_val) else None)
        return s

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self._load_base_state(state)
        for name in self._ARRAYS:
            shape = np.shape(getattr(self, name))
            vals = [-np.inf if v is None else v for v in state[name]]
            setattr(self, name, np.asarray(vals, dtype=float).reshape(shape))
        self.best_id = [cid_from_list(c) for c in state['best_id']]
        self.gbest_id = cid_from_list(state['gbest_id'])
        self.gbest_val = -math.inf if state['gbest_val'] is None else float(state['gbest_val'])
