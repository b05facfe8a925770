"""The evaluation cycle of `swarm_pso_node.learning.evaluation`, vectorised over robots.

Row m of every array is one robot of the batch. Per row the semantics are exactly
those of `EvaluationCycle` + `NeuralController` + the obstacle-avoidance fitness:
``randomise`` steps of the row's random wheel speeds (not scored), then ``evaluate``
steps of the recurrent two-neuron controller, commands rate-limited against the
row's motor state, F = mean over the evaluation of V (1 - sqrt(dv)) (1 - i). A row
that is not started (an idle robot) commands 0 and leaves its motor state alone, as
a waiting `RobotLearner` does. With the same readings, a row gives the same fitness
as the scalar cycle (tests/unit/test_batch.py checks 1e-12).
"""
from __future__ import annotations

import numpy as np

from swarm_pso_node.learning.controller import controller_dimension

__all__ = ['BatchCycle']


class BatchCycle:
    def __init__(self, rows: int, n_sensors: int, max_wheel_change: np.ndarray | float) -> None:
        self.rows = rows
        self.n_sensors = s = n_sensors
        self.dim = controller_dimension(n_sensors)
        # Neuron k's weights over the inputs x = [sensors, 1, previous left, previous
        # right]: both neurons' recurrent and lateral weights put on the right speed.
        self.weights = np.zeros((rows, 2, s + 3))
        self.inputs = np.zeros((rows, s + 3))
        self.inputs[:, s] = 1.0
        self.motor = np.zeros((rows, 2))            # last command (the motors' state)
        self.random_wheels = np.zeros((rows, 2))
        change = np.broadcast_to(np.asarray(max_wheel_change, dtype=float), (rows,))
        self.change = change[:, None].copy()
        self.limited = bool((change > 0.0).all())
        if (change > 0.0).any() and not self.limited:
            raise ValueError('max_wheel_change must be > 0 for all rows or for none')
        self.total = np.zeros(rows)
        self.t = np.zeros(rows, dtype=np.int64)
        self.randomise = np.zeros(rows, dtype=np.int64)
        self.length = np.zeros(rows, dtype=np.int64)
        self.active = np.zeros(rows, dtype=bool)

    def start(self, row: int, weights: np.ndarray, random_wheels: np.ndarray,
              randomise_steps: int, eval_steps: int) -> None:
        """Begin an evaluation of ``weights`` on ``row`` (Python once per evaluation)."""
        w = np.asarray(weights, dtype=float)
        s = self.n_sensors
        if w.shape != (self.dim,) or not np.isfinite(w).all():
            raise ValueError(f'expected {self.dim} finite weights, got shape {w.shape}')
        neurons = w.reshape(2, s + 3)
        self.weights[row, :, :s + 1] = neurons[:, :s + 1]
        self.weights[row, 0, s + 1:] = neurons[0, s + 1], neurons[0, s + 2]
        self.weights[row, 1, s + 1:] = neurons[1, s + 2], neurons[1, s + 1]
        self.inputs[row, s + 1:] = 0.0             # the recurrent state starts at rest
        self.random_wheels[row] = random_wheels
        self.total[row] = 0.0
        self.t[row] = 0
        self.randomise[row] = randomise_steps
        self.length[row] = randomise_steps + max(1, eval_steps)
        self.active[row] = True

    def fitness(self, row: int) -> float:
        """F of the row's finished evaluation."""
        return float(self.total[row] / (self.length[row] - self.randomise[row]))

    def step(self, proximity: np.ndarray, true_proximity: np.ndarray) -> np.ndarray:
        """(rows, 2) wheel commands for these readings (rows done with ``t == length``)."""
        s = self.n_sensors
        active = self.active
        randomising = self.t < self.randomise
        evaluating = active & ~randomising
        x = self.inputs
        x[:, :s] = proximity
        a = np.einsum('mki,mi->mk', self.weights, x, optimize=False)
        # Sigmoid mapped to [-1, 1]: 2 / (1 + e^-a) - 1 == tanh(a / 2).
        speeds = np.tanh(0.5 * a)
        x[:, s + 1:] = np.where(evaluating[:, None], speeds, x[:, s + 1:])
        cmd = np.where(randomising[:, None], self.random_wheels, speeds)
        if self.limited:
            cmd = np.minimum(self.motor + self.change, np.maximum(self.motor - self.change, cmd))
        cmd = np.where(active[:, None], cmd, 0.0)
        self.motor = np.where(active[:, None], cmd, self.motor)
        # Obstacle-avoidance fitness V (1 - sqrt(dv)) (1 - i), as learning.fitness.
        left, right = cmd[:, 0], cmd[:, 1]
        v = (np.abs(left) + np.abs(right)) / 2.0
        dv = np.abs(left - right) / 2.0
        i = np.minimum(np.maximum(true_proximity.max(axis=1), 0.0), 1.0)
        self.total += np.where(evaluating, v * (1.0 - np.sqrt(dv)) * (1.0 - i), 0.0)
        self.t += active
        self.active = active & (self.t < self.length)
        return cmd
