"""Obstacle-avoidance fitness of Floreano & Mondada as used by Di Mario and Pugh.

Per control step f = V (1 - sqrt(dv)) (1 - i), all three factors in [0, 1]:
V the mean absolute wheel speed, dv the absolute wheel-speed difference (normalised
by its maximum of 2), i the most active proximity sensor. F is the mean of f over
the evaluation. Wheel speeds are the commanded ones, normalised to [-1, 1]; i uses
the true (unbiased) activations when the robots are heterogeneous.
"""
from __future__ import annotations

import math

import numpy as np

# Every task's F lies here (obstacle avoidance: a product of factors in [0, 1];
# aggregation: a fraction of the robots). A shared mean outside it is a lie.
FITNESS_RANGE = (0.0, 1.0)


def step_fitness(left: float, right: float, proximity: np.ndarray) -> float:
    v = (abs(left) + abs(right)) / 2.0
    dv = abs(left - right) / 2.0
    i = float(np.max(proximity)) if len(proximity) else 0.0
    return v * (1.0 - math.sqrt(dv)) * (1.0 - min(1.0, max(0.0, i)))


class FitnessAccumulator:
    """Running mean of the per-step fitness over one evaluation."""

    def __init__(self) -> None:
        self.total = 0.0
        self.steps = 0

    def add(self, left: float, right: float, proximity: np.ndarray) -> None:
        self.total += step_fitness(left, right, proximity)
        self.steps += 1

    @property
    def value(self) -> float:
        return self.total / self.steps if self.steps else 0.0


def aggregation_fitness(robots_in_range: int, total_robots: int) -> float:
    """Pugh 2006 aggregation task: F(i) = robRP(i) / robtot, the other robots within
    range-and-bearing range over the total number of robots (so at most (N - 1) / N)."""
    return robots_in_range / total_robots if total_robots else 0.0
