"""Plain data exchanged between learners, and its validation.

These are the ROS-free twins of swarm_msgs/PersonalBests and swarm_msgs/Candidate;
the learner node converts between the two, the in-process runner passes them as is.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .stats import RunningStats


@dataclass(frozen=True, order=True)
class CandidateId:
    """A candidate solution: global particle index and the iteration it was generated in."""

    particle: int
    born: int


@dataclass
class CandidateReport:
    """One candidate with the *sender's own* cumulative samples of it.

    Receivers keep the latest report per (candidate, evaluator) and merge over
    evaluators, so a duplicated or re-sent message never double-counts samples.
    """

    id: CandidateId
    position: np.ndarray          # shape (D,)
    stats: RunningStats
    is_pbest: bool = False        # the sender owns the particle and this is its personal best


@dataclass
class ShareMessage:
    sender: str
    sender_index: int
    epoch: int
    iteration: int
    round: int
    final: bool                   # the sender's last message: learning done, final bests
    reports: list[CandidateReport] = field(default_factory=list)


def validation_error(msg: ShareMessage, *, dim: int, n_robots: int, n_particles: int,
                     iteration: int, max_lag: int = 1_000_000,
                     fitness_range: tuple[float, float] | None = None) -> str | None:
    """Why ``msg`` must be dropped, or None when it is acceptable.

    ``iteration`` is the receiver's current iteration; messages from the far future
    (more than ``max_lag`` ahead) are treated as lies; so are means outside
    ``fitness_range`` (when given: the learner's tasks, fitness.FITNESS_RANGE).
    """
    if not (0 <= msg.sender_index < n_robots) or msg.sender != f'robot_{msg.sender_index}':
        return f'unknown sender {msg.sender!r} (index {msg.sender_index})'
    if msg.iteration < 0 or msg.round < 0 or msg.epoch < 0:
        return 'negative iteration, round or epoch'
    if msg.iteration > iteration + max_lag:
        return f'iteration {msg.iteration} implausibly far ahead of {iteration}'
    for rep in msg.reports:
        if not (0 <= rep.id.particle < n_particles) or rep.id.born < 0:
            return f'candidate {rep.id} out of range'
        if rep.is_pbest and rep.id.particle // max(n_particles // n_robots, 1) != msg.sender_index:
            return f'personal best {rep.id} claimed for a particle of another robot'
        if rep.id.born > msg.iteration:
            return f'candidate {rep.id} born after the message iteration {msg.iteration}'
        pos = np.asarray(rep.position, dtype=float)
        if pos.shape != (dim,):
            return f'candidate {rep.id} has {pos.size} coordinates, expected {dim}'
        if not np.all(np.isfinite(pos)):
            return f'candidate {rep.id} has a non-finite position'
        if not rep.stats.is_valid() or rep.stats.n > 1_000_000:
            return f'candidate {rep.id} has invalid statistics {rep.stats}'
        if rep.stats.n == 0 and rep.is_pbest:
            return f'personal best {rep.id} without samples'
        if not math.isfinite(rep.stats.mean):
            return f'candidate {rep.id} has a non-finite mean'
        if (fitness_range is not None and rep.stats.n > 0
                and not fitness_range[0] <= rep.stats.mean <= fitness_range[1]):
            return f'candidate {rep.id} has a mean {rep.stats.mean} outside {fitness_range}'
    return None
