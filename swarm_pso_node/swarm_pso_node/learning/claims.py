"""Claims confirmed by others: the one rule for trusting what a robot says of its own
candidates (ROS-free; docs/architecture.md section 9.1).

A robot with a valid key can still lie about fitness (learning/faults.py), so a
candidate's claimant (the robot that owns its particle) never scores it alone: its
score is ``robust_score`` (the median) of the means of the *other* evaluators that have
samples of it. Two places use the rule:

* the final-pool re-test (``learner.pool_choice``): each evaluator's re-test mean;
* during learning, with ``optimiser.confirm_runs`` > 0 (``optimisers/pso.py``): a
  neighbour's personal best becomes a social attractor only once robots other than its
  claimant (the receiver's own re-tests, or others' shared evaluations in pso_ocba) have
  evaluated it, and it is ranked by this score, not by the claim.
"""
from __future__ import annotations

import statistics
from collections.abc import Mapping

from .stats import RunningStats


def claimant(particle: int, particles_per_robot: int) -> int:
    """The robot that owns ``particle`` (robot k holds particles k ppr .. (k + 1) ppr - 1)."""
    return particle // max(particles_per_robot, 1)


def robust_score(means: list[float]) -> float:
    """The merge of several evaluators' means: their median. With three or more
    evaluators one liar among them (too high or too low) decides nothing; with two (a
    three-robot swarm) it is their mean, so a liar who reports an honest candidate at 0
    halves it but cannot sink it to the poison's true ~0 (the poison's own evaluators are
    honest: its claimant never re-tests it). Two colluding liars among two evaluators
    would win; that needs pool_runs >= 3 and N >= 4 to be ruled out."""
    return float(statistics.median(means))


def confirmers(by: Mapping[int, RunningStats], owner: int,
               alone: bool = False) -> dict[int, RunningStats]:
    """The evaluators (index -> stats) that may confirm a candidate of ``owner``: those
    with samples, the owner left out (unless ``alone``: a one-robot swarm has no other)."""
    return {i: st for i, st in sorted(by.items()) if st.n > 0 and (i != owner or alone)}


def confirmed_score(by: Mapping[int, RunningStats], owner: int,
                    alone: bool = False) -> float | None:
    """``robust_score`` of the confirmers' means; None while nobody but the owner has
    evaluated the candidate (an unconfirmed claim)."""
    evals = confirmers(by, owner, alone)
    return robust_score([st.mean for st in evals.values()]) if evals else None
