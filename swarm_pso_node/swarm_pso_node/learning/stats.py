"""Online mean/variance that merge exactly (Welford's update, Chan's combination).

Samples of one candidate gathered by different robots combine into the same
statistics as if one robot had seen them all, which is what lets noise-resistant
PSO and distributed OCBA share evaluations.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable


@dataclass
class RunningStats:
    """Count, mean and sum of squared deviations (m2) of a stream of samples."""

    n: int = 0
    mean: float = 0.0
    m2: float = 0.0

    def push(self, x: float) -> None:
        """Add one sample (Welford)."""
        self.n += 1
        delta = x - self.mean
        self.mean += delta / self.n
        self.m2 += delta * (x - self.mean)

    def extend(self, xs: Iterable[float]) -> None:
        for x in xs:
            self.push(float(x))

    def merged(self, other: RunningStats) -> RunningStats:
        """Statistics of the union of both sample sets (Chan et al.)."""
        if other.n == 0:
            return self.copy()
        if self.n == 0:
            return other.copy()
        n = self.n + other.n
        delta = other.mean - self.mean
        mean = self.mean + delta * other.n / n
        m2 = self.m2 + other.m2 + delta * delta * self.n * other.n / n
        return RunningStats(n, mean, m2)

    @staticmethod
    def combine(parts: Iterable[RunningStats]) -> RunningStats:
        total = RunningStats()
        for part in parts:
            total = total.merged(part)
        return total

    @property
    def variance(self) -> float:
        """Sample variance (ddof = 1); 0 with fewer than two samples."""
        return self.m2 / (self.n - 1) if self.n > 1 else 0.0

    @property
    def std(self) -> float:
        return math.sqrt(max(self.variance, 0.0))

    def copy(self) -> RunningStats:
        return RunningStats(self.n, self.mean, self.m2)

    def is_valid(self) -> bool:
        """Finite, non-negative m2, and a count that matches the other fields."""
        if self.n < 0 or not (math.isfinite(self.mean) and math.isfinite(self.m2)):
            return False
        if self.n == 0:
            return self.mean == 0.0 and self.m2 == 0.0
        return self.m2 >= 0.0 and (self.n > 1 or self.m2 == 0.0)

    def to_dict(self) -> dict:
        return {'n': self.n, 'mean': self.mean, 'm2': self.m2}

    @classmethod
    def from_dict(cls, d: dict) -> RunningStats:
        return cls(int(d['n']), float(d['mean']), float(d['m2']))


def best_mean_index(stats: Iterable[RunningStats]) -> int | None:
    """Index of the highest mean among the statistics with samples (the first on ties);
    None when none has a sample."""
    best, best_mean = None, -math.inf
    for j, st in enumerate(stats):
        if st.n > 0 and (best is None or st.mean > best_mean):
            best, best_mean = j, st.mean
    return best
