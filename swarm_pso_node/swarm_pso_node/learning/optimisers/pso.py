"""Distributed PSO: standard (``pso``), noise-resistant (``pso_nr``), averaged (``pso_rep``).

Update (Di Mario & Martinoli 2014, Eq. 2), per particle i and dimension j::

    v_ij = w v_ij + pw r1_ij (x*_ij - x_ij) + nw r2_ij (x*_i'j - x_ij),  r ~ U[0, 1)
    |v_ij| <= vmax,   x_ij += v_ij      (then clipped to [bounds_low, bounds_high] if set)

With ``velocity_form = 'pugh'`` (Pugh & Martinoli 2006, Sec. 2) the inertia multiplies
the whole sum: v_ij = w (v_ij + pw r1_ij (x*_ij - x_ij) + nw r2_ij (x*_i'j - x_ij)).

Positions and velocities start uniform in [init_low, init_high] (velocities then
clamped to vmax). Per iteration each robot evaluates its particles' positions
once (``pso``), ``rep_k`` times averaged (``pso_rep``, lecture "PSO rep"), or once
plus ``reevaluations`` re-evaluations of the personal best (``pso_nr``, Di Mario
Fig. 2 / Pugh's noise-resistant PSO; from iteration 1 on, since at iteration 0
the personal best *is* the initial position). All samples of a personal best
are aggregated (mean of every sample ever taken); the new position replaces
the personal best if its estimate is higher than the aggregated mean. For
``pso`` the personal best keeps its single sample, i.e. "best single sample".

Neighbourhood best: the driver delivers only neighbours' messages; in ``ring``
mode the particle's social set is further restricted to its ring neighbours
``ring_particle_neighbours`` and itself, otherwise it is all own particles plus
every particle heard from (with ``own_particles_neighbours`` false: itself and every
particle heard from other robots, none of its robot's other particles). Estimates are
aggregated means; ties go to the lower particle index. With ``pugh_rule`` (Pugh & Martinoli 2006, Sec. 3.1) the
particle's social attractor x*_i' is a memory that is only replaced by the best
*other* particle of the neighbourhood when that one beats the particle's own
personal best; its own personal best is thus never its neighbourhood best
(the first attractor is the best other neighbour; a particle alone uses its
own personal best).

Claim confirmation (``confirm_runs`` > 0; not in the papers, off by default): a
neighbour's claimed personal best is a candidate attractor only once robots other
than its claimant have evaluated it, ranked by ``claims.confirmed_score`` (median of
the non-claimants' means) instead of the claim. A particle's neighbourhood is thus
its own candidates plus the neighbours' confirmed ones (per neighbour particle its
current claim once confirmed, else the last confirmed one). A claim that would have
been the attractor on its word (claimed mean above the adopted attractor's score;
with Pugh's rule, above the particle's own personal best) is pending; the robot
re-tests the best pending claim ``confirm_runs`` times in the next iteration (extra
evaluations, in ``evaluations`` and the record's ``confirm``), one candidate per
iteration. With nothing pending it re-tests its best foreign attractor (more
non-claimant samples of it) or else its best personal best: every robot then spends the
same number of evaluations per iteration, so the barriers line up and the ros and
in-process engines stay step for step alike (uneven loads would make a waiting robot's
start depend on when a message arrives).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..claims import claimant, confirmed_score
from ..neighbourhood import ring_particle_neighbours
from ..protocol import CandidateId, CandidateReport, ShareMessage
from .base import EvalTask, OptimiserConfig
from .common import BookAgent, cid_from_list, cid_to_list, clip_to_bounds


def pso_velocity_update(x: np.ndarray, v: np.ndarray, pbest: np.ndarray, nbest: np.ndarray,
                        config: OptimiserConfig, rng: np.random.Generator,
                        ) -> tuple[np.ndarray, np.ndarray]:
    """One Eq. 2 step for particles x, v, pbest, nbest of shape (N, D) -> (x', v').

    r1 is drawn before r2, each of shape (N, D), from ``rng``.
    """
    r1 = rng.random(x.shape)
    r2 = rng.random(x.shape)
    if config.velocity_form == 'pugh':
        v = config.w * (v + config.pw * r1 * (pbest - x) + config.nw * r2 * (nbest - x))
    else:
        v = config.w * v + config.pw * r1 * (pbest - x) + config.nw * r2 * (nbest - x)
    v = np.clip(v, -config.vmax, config.vmax)
    return clip_to_bounds(x + v, config), v


class PSOAgent(BookAgent):
    """``pso``, ``pso_nr`` and ``pso_rep`` (the algorithm name selects the sampling)."""

    def __init__(self, config: OptimiserConfig, robot_index: int, rng: np.random.Generator):
        super().__init__(config, robot_index, rng)
        shape = (self.ppr, self.dim)
        self.x = rng.uniform(config.init_low, config.init_high, shape)
        self.v = np.clip(rng.uniform(config.init_low, config.init_high, shape),
                         -config.vmax, config.vmax)
        self.pbest_pos = self.x.copy()
        self.pbest_id: list[CandidateId | None] = [None] * self.ppr
        self.attractor_pos = self.x.copy()                    # Pugh's rule memory
        self.attractor_id: list[CandidateId | None] = [None] * self.ppr
        # Claim confirmation (confirm_runs): neighbour particle -> its latest confirmed
        # candidate, and the would-be attractors to re-test in the coming iteration.
        self.confirmed: dict[int, CandidateId] = {}
        self.to_confirm: list[CandidateId] = []
        self._pending: list[CandidateId] = []        # for the record only
        self._start_round()

    # ------------------------------------------------------------ sampling
    def _position_samples(self) -> int:
        return self.config.rep_k if self.config.algorithm == 'pso_rep' else 1

    def _pbest_samples(self) -> int:
        return self.config.reevaluations if self.config.algorithm == 'pso_nr' else 0

    def _start_round(self) -> None:
        if self.round == 0:
            self.samples = {p: [] for p in self.particles}
        tasks = []
        for j, p in enumerate(self.particles):
            cid = CandidateId(p, self.iteration)
            self._entry(cid, self.x[j])
            tasks += [EvalTask(cid, self.x[j].copy()) for _ in range(self._position_samples())]
            if self.pbest_id[j] is not None:
                tasks += [EvalTask(self.pbest_id[j], self.pbest_pos[j].copy())
                          for _ in range(self._pbest_samples())]
        self._tasks = tasks + self._confirm_tasks()

    def _close_round(self) -> None:
        self._update_pbests()

    def _update_pbests(self) -> None:
        """New position replaces the personal best if its (merged) mean is higher."""
        for j, p in enumerate(self.particles):
            new = CandidateId(p, self.iteration)
            old = self.pbest_id[j]
            if old is None or self.merged(new).mean > self.merged(old).mean:
                self.pbest_id[j] = new
                self.pbest_pos[j] = self.x[j]

    def _reports(self) -> list[CandidateReport]:
        return [CandidateReport(cid, self.pbest_pos[j].copy(), self.own_stats(cid).copy(), True)
                for j, cid in enumerate(self.pbest_id)]

    # ------------------------------------------------------------ neighbourhood best
    def _heard_pbests(self, inbox: list[ShareMessage]) -> dict[int, CandidateId]:
        """particle -> its personal best as claimed by its owner (own particles included)."""
        out: dict[int, tuple[tuple[int, int, int], CandidateId]] = {}
        for m in inbox:
            stamp = (m.epoch, m.iteration, m.round)
            for rep in m.reports:
                if rep.is_pbest and rep.id.particle not in self.particles:
                    if rep.id.particle not in out or stamp >= out[rep.id.particle][0]:
                        out[rep.id.particle] = (stamp, rep.id)
        heard = {p: cid for p, (_, cid) in out.items()}
        heard.update({p: self.pbest_id[j] for j, p in enumerate(self.particles)})
        return heard

    def _options(self, inbox: list[ShareMessage]) -> dict[int, list[CandidateId]]:
        """particle -> candidates it may be attracted to (its personal best for PSO)."""
        return {p: [cid] for p, cid in self._heard_pbests(inbox).items()}

    def _allowed(self, p: int, available: set[int]) -> list[int]:
        if self.config.neighbourhood == 'ring':
            left, right = ring_particle_neighbours(p, self.config.particles_total)
            return sorted({p, left, right} & available)
        return sorted(available)

    # ------------------------------------------------------------ claim confirmation
    def _confirm_tasks(self) -> list[EvalTask]:
        """This iteration's re-tests of the would-be attractors queued at the last one's end."""
        return [EvalTask(c, self.book[c].position.copy()) for c in self.to_confirm
                for _ in range(self.config.confirm_runs)]

    def _owner(self, cid: CandidateId) -> int:
        return claimant(cid.particle, self.ppr)

    def _trusted(self, cid: CandidateId) -> float | None:
        """Own candidate: its merged mean; a neighbour's: the confirmed score, None while
        only its claimant has evaluated it."""
        if self._owner(cid) == self.robot_index:
            return self.merged(cid).mean
        e = self.book.get(cid)
        if e is None:
            return None
        return confirmed_score({k: st for k, (_stamp, st) in e.by.items()}, self._owner(cid))

    def _evaluators(self, cid: CandidateId | None) -> list[str]:
        """Who scored ``cid`` as an attractor (the record's ``nbest_by``)."""
        e = self.book.get(cid) if cid is not None else None
        if e is None:
            return []
        owner = self._owner(cid)
        return [f'robot_{k}' for k in sorted(e.by) if e.by[k][1].n > 0
                and (k != owner or owner == self.robot_index)]

    def _confirmed_options(self, claims: dict[int, list[CandidateId]],
                           ) -> tuple[dict[int, list[CandidateId]], dict[CandidateId, float]]:
        """The candidates that may be attractors (own ones and confirmed claims, per
        particle) and their trusted scores."""
        for c in self.to_confirm:                 # just re-tested: confirmed now
            known = self.confirmed.get(c.particle)
            if (self._owner(c) != self.robot_index and self._trusted(c) is not None
                    and (known is None or c.born >= known.born)):
                self.confirmed[c.particle] = c
        options: dict[int, list[CandidateId]] = {}
        means: dict[CandidateId, float] = {}
        for q, cids in claims.items():
            scored = [(c, v) for c in cids if (v := self._trusted(c)) is not None]
            if q not in self.particles:
                if scored:
                    self.confirmed[q] = max(scored, key=lambda t: (t[0].born, t[1]))[0]
                elif q in self.confirmed and (v := self._trusted(self.confirmed[q])) is not None:
                    scored = [(self.confirmed[q], v)]
            if scored:
                options[q] = [c for c, _v in scored]
                means.update(scored)
        return options, means

    def _queue_claims(self, claims: dict[int, list[CandidateId]], thresholds: list[float],
                      chosen: list[CandidateId | None], means: dict[CandidateId, float],
                      ) -> list[CandidateId]:
        """The next iteration's re-test (``to_confirm``, one candidate) and the pending
        claims: per own particle, the best unconfirmed claim of its neighbourhood whose
        claimed mean beats ``thresholds[j]`` (its attractor had it been taken on its word)."""
        ring = self.config.neighbourhood == 'ring'
        claimed = {c: self.merged(c).mean for cids in claims.values() for c in cids
                   if self._owner(c) != self.robot_index and self._trusted(c) is None}
        order = lambda c: (-claimed[c], c.particle, c.born)    # noqa: E731
        pending = set()
        for j, p in enumerate(self.particles):
            allowed = self._allowed(p, set(claims)) if ring else sorted(claims)
            best = min((c for q in allowed for c in claims[q] if c in claimed), key=order,
                       default=None)
            if best is not None and claimed[best] > thresholds[j]:
                pending.add(best)
        pending_list = sorted(pending, key=order)
        if pending_list:
            self.to_confirm = pending_list[:1]
        else:
            # Same load on every robot: re-test the best foreign attractor, else the own
            # best personal best.
            foreign = [c for c in chosen if c is not None and c in means
                       and self._owner(c) != self.robot_index]
            own = max(range(self.ppr), key=lambda j: (self.merged(self.pbest_id[j]).mean, -j))
            self.to_confirm = [min(foreign, key=lambda c: (-means[c], c.particle, c.born))
                               if foreign else self.pbest_id[own]]
        return pending_list

    def _social(self, inbox: list[ShareMessage]) -> tuple[np.ndarray, list[dict[str, Any]]]:
        """Social attractors (ppr, D) and what was used, per own particle."""
        options = self._options(inbox)
        confirm = self.config.confirm_runs > 0
        means: dict[CandidateId, float] = {}
        if confirm:
            claims = options
            options, means = self._confirmed_options(claims)
        else:
            for cids in options.values():
                for c in cids:
                    if c not in means:
                        means[c] = self.merged(c).mean
        available = set(options)
        # Best first: higher mean, then lower particle index, then older candidate.
        def ranked(particles: list[int]) -> list[CandidateId]:
            return sorted((c for q in particles for c in options[q]),
                          key=lambda c: (-means[c], c.particle, c.born))
        ring = self.config.neighbourhood == 'ring'
        apart = not ring and not self.config.own_particles_neighbours
        # Shared by all own particles unless each has its own set.
        everyone = None if ring or apart else ranked(sorted(available))
        out = np.empty_like(self.x)
        used = []
        thresholds = []
        chosen_ids: list[CandidateId | None] = []
        for j, p in enumerate(self.particles):
            if ring:
                allowed = self._allowed(p, available)
            elif apart:
                allowed = [q for q in sorted(available)
                           if q == p or claimant(q, self.ppr) != self.robot_index]
            else:
                allowed = None
            order = everyone if allowed is None else ranked(allowed)
            if self.config.pugh_rule:
                cand = next((c for c in order if c.particle != p), None)
                own_best = self.merged(self.pbest_id[j]).mean
                if cand is not None and (self.attractor_id[j] is None or means[cand] > own_best):
                    self.attractor_id[j], self.attractor_pos[j] = cand, self.book[cand].position
                elif self.attractor_id[j] is None:
                    self.attractor_pos[j] = self.pbest_pos[j]
                chosen = self.attractor_id[j] if self.attractor_id[j] is not None else self.pbest_id[j]
                out[j] = self.attractor_pos[j]
                thresholds.append(own_best)
            else:
                chosen = order[0]
                out[j] = self.book[chosen].position
                thresholds.append(means[chosen])
            used.append({'particle': p, 'nbest': cid_to_list(chosen), 'neighbourhood':
                         allowed if ring else len(allowed if apart else available)})
            chosen_ids.append(chosen)
            if confirm:
                used[-1]['nbest_by'] = self._evaluators(chosen)
        if confirm:
            self._pending = self._queue_claims(claims, thresholds, chosen_ids, means)
        return out, used

    def _end_round(self, inbox: list[ShareMessage]) -> bool:
        return self._end_iteration(inbox)

    def _end_iteration(self, inbox: list[ShareMessage]) -> bool:
        retested = list(self.to_confirm)
        nbest, used = self._social(inbox)
        evaluated = self.x.copy()
        self.x, self.v = pso_velocity_update(self.x, self.v, self.pbest_pos, nbest,
                                             self.config, self.rng)
        self._record = self._make_record(evaluated, used)
        if self.config.confirm_runs:
            self._record['confirm'] = {
                'retested': [cid_to_list(c) for c in retested],
                'evaluations': len(retested) * self.config.confirm_runs,
                'pending': [cid_to_list(c) for c in self._pending],
                'queued': [cid_to_list(c) for c in self.to_confirm]}
        self.iteration += 1
        self._prune(self._keep())
        return True

    def _keep(self) -> set[CandidateId]:
        return {c for c in self.pbest_id if c is not None} | self._confirm_keep()

    def _confirm_keep(self) -> set[CandidateId]:
        """Neighbours' candidates claim confirmation still needs (their samples included)."""
        return set(self.confirmed.values()) | set(self.to_confirm)

    def _make_record(self, evaluated: np.ndarray, used: list[dict[str, Any]]) -> dict[str, Any]:
        parts = []
        for j, p in enumerate(self.particles):
            st = self.merged(self.pbest_id[j])
            parts.append({
                'particle': p, 'position': evaluated[j].tolist(), 'next_position': self.x[j].tolist(),
                'velocity': self.v[j].tolist(), 'pbest_id': cid_to_list(self.pbest_id[j]),
                'pbest_position': self.pbest_pos[j].tolist(), 'pbest_mean': st.mean,
                'pbest_n': st.n, 'pbest_std': st.std, 'samples': list(self.samples[p]),
                **used[j]})
        return {'iteration': self.iteration, 'algorithm': self.config.algorithm,
                'robot_index': self.robot_index, 'particles': parts,
                'neighbours': list(self.neighbours_used), 'evaluations': self.evaluations}

    def best(self) -> tuple[np.ndarray, float, int]:
        known = [(self.merged(c).mean, -j, j) for j, c in enumerate(self.pbest_id) if c is not None]
        if not known:                           # before the first iteration ended
            return self.x[0].copy(), float('-inf'), 0
        _, _, j = max(known)
        st = self.merged(self.pbest_id[j])
        return self.pbest_pos[j].copy(), st.mean, st.n

    # ------------------------------------------------------------ state
    def state_dict(self) -> dict[str, Any]:
        s = self._base_state()
        s.update(x=self.x.tolist(), v=self.v.tolist(), pbest_pos=self.pbest_pos.tolist(),
                 pbest_id=[cid_to_list(c) for c in self.pbest_id],
                 attractor_pos=self.attractor_pos.tolist(),
                 attractor_id=[cid_to_list(c) for c in self.attractor_id],
                 confirmed=[[q, cid_to_list(c)] for q, c in sorted(self.confirmed.items())],
                 to_confirm=[cid_to_list(c) for c in self.to_confirm])
        return s

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self._load_base_state(state)
        shape = (self.ppr, self.dim)
        for name in ('x', 'v', 'pbest_pos', 'attractor_pos'):
            arr = np.asarray(state[name], dtype=float)
            if arr.shape != shape:
                raise ValueError(f'load_state_dict: {name} has shape {arr.shape}, expected {shape}')
            setattr(self, name, arr)
        self.pbest_id = [cid_from_list(c) for c in state['pbest_id']]
        self.attractor_id = [cid_from_list(c) for c in state['attractor_id']]
        # Checkpoints from before claim confirmation have neither (nothing to confirm).
        self.confirmed = {int(q): cid_from_list(c) for q, c in state.get('confirmed', [])}
        self.to_confirm = [cid_from_list(c) for c in state.get('to_confirm', [])]
