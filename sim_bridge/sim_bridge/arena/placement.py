"""Random non-overlapping initial poses in a square arena (pure numpy)."""
from __future__ import annotations

import math

import numpy as np

__all__ = ['random_poses', 'check_fits', 'PLACEMENT_GAP', 'WALL_MARGIN']

PLACEMENT_GAP = 0.02     # m, free space between two robots at reset
WALL_MARGIN = 0.01       # m, free space between a robot and a wall at reset

# Densest packing of equal discs in the plane; no placement can beat it.
_HEX_DENSITY = math.pi / (2.0 * math.sqrt(3.0))
_BATCH = 64          # candidates drawn at once per robot
_BATCHES = 40        # batches per robot before restarting the whole placement
_RESTARTS = 25
_GRID_ABOVE = 64     # more robots: test candidates against the placed ones nearby only


class _Grid:
    """The robots placed so far in square cells a bit wider than the minimum distance,
    so a candidate need only be tested against the 3 x 3 cells around it; the test and
    the candidate chosen (the first free one) are exactly those of the all-pairs test."""

    def __init__(self, half: float, min_d2: float) -> None:
        self.half = half
        self.min_d2 = min_d2
        self.cell = 1.01 * math.sqrt(min_d2)     # wider: rounding never hides a neighbour
        self.cells: dict[tuple[int, int], list[tuple[float, float]]] = {}

    def _key(self, x: float, y: float) -> tuple[int, int]:
        return int((x + self.half) // self.cell), int((y + self.half) // self.cell)

    def add(self, x: float, y: float) -> None:
        self.cells.setdefault(self._key(x, y), []).append((x, y))

    def first_free(self, cand: np.ndarray) -> int | None:
        """Index of the first candidate (rows x, y) at squared distance >= min_d2 from
        every placed robot, or None."""
        for i, (x, y) in enumerate(cand.tolist()):
            cx, cy = self._key(x, y)
            if all((x - px) * (x - px) + (y - py) * (y - py) >= self.min_d2
                   for gx in (cx - 1, cx, cx + 1) for gy in (cy - 1, cy, cy + 1)
                   for px, py in self.cells.get((gx, gy), ())):
                return i
        return None


def check_fits(n: int, radius: float, side: float, gap: float, margin: float) -> None:
    """Raise ValueError if n discs of `radius` (+ gap) cannot possibly fit in the arena."""
    free = side - 2.0 * (radius + margin)
    if free < 0.0:
        raise ValueError(f'arena side {side} m is too small for a robot of radius {radius} m '
                         f'with a wall margin of {margin} m')
    disc = math.pi * (radius + gap / 2.0) ** 2
    # Centres live in a square of side `free`; each disc of radius r + gap/2 around a
    # centre lies inside the square grown by r + gap/2 on every side.
    area = (free + 2.0 * radius + gap) ** 2
    if n * disc > _HEX_DENSITY * area:
        raise ValueError(f'{n} robots of radius {radius} m (gap {gap} m) cannot fit in a '
                         f'{side} m x {side} m arena; use fewer robots or a larger side')


def random_poses(rng: np.random.Generator, n: int, radius: float, side: float,
                 gap: float, margin: float) -> np.ndarray:
    """Uniform random poses, centres >= 2 radius + gap apart, bodies >= margin from walls.

    Returns an (n, 3) array of x, y, theta (theta uniform in [-pi, pi)). Raises
    ValueError if the robots cannot fit or random sequential placement fails (a very
    dense arena), with the numbers in the message.
    """
    check_fits(n, radius, side, gap, margin)
    half = side / 2.0 - radius - margin
    min_d2 = (2.0 * radius + gap) ** 2
    for _ in range(_RESTARTS):
        centres = np.empty((n, 2))
        placed = 0
        grid = _Grid(half, min_d2) if n > _GRID_ABOVE else None
        while placed < n:
            for _batch in range(_BATCHES):
                cand = rng.uniform(-half, half, size=(_BATCH, 2))
                if grid is not None:
                    first = grid.first_free(cand)
                    ok = np.arange(first, first + 1) if first is not None else np.arange(0)
                elif placed:
                    d2 = ((cand[:, None, :] - centres[None, :placed, :]) ** 2).sum(axis=2)
                    ok = np.flatnonzero((d2 >= min_d2).all(axis=1))
                else:
                    ok = np.arange(1)
                if ok.size:
                    centres[placed] = cand[ok[0]]
                    if grid is not None:
                        grid.add(float(cand[ok[0], 0]), float(cand[ok[0], 1]))
                    placed += 1
                    break
            else:
                break  # this robot found no room: restart the whole placement
        if placed == n:
            headings = rng.uniform(-math.pi, math.pi, size=n)
            return np.column_stack([centres, headings])
    raise ValueError(f'could not place {n} robots of radius {radius} m (gap {gap} m) at random '
                     f'in a {side} m arena after {_RESTARTS} attempts; the arena is too crowded')
