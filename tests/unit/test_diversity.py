"""Euclidean and entropic diversity (Pugh & Martinoli 2009, Sec. 6)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse.csgraph import connected_components
from scipy.spatial.distance import pdist, squareform

from swarm_pso_node.learning.diversity import euclidean_diversity, social_entropy


def brute_force_entropy(x: np.ndarray, h_max: float, steps: int) -> float:
    """Midpoint-rule integral of H(h) on [0, h_max]; clusters = connected components at h."""
    width = h_max / steps
    h_grid = (np.arange(steps) + 0.5) * width
    d = squareform(pdist(x))
    n = len(x)
    values = []
    for h in h_grid:
        _, labels = connected_components(d < h, directed=False)
        p = np.bincount(labels) / n
        values.append(float(-(p * np.log2(p)).sum()))
    return float(np.sum(values) * width)


def test_two_points_gives_distance():
    for d in (0.5, 3.0, 17.25):
        x = np.array([[0.0, 0.0, 0.0], [d, 0.0, 0.0]])
        assert social_entropy(x) == pytest.approx(d)      # H = 1 bit for h < d


def test_identical_points_and_small_populations():
    assert social_entropy(np.ones((6, 3))) == 0.0
    assert euclidean_diversity(np.ones((6, 3))) == 0.0
    assert social_entropy(np.zeros((1, 4))) == 0.0
    assert euclidean_diversity(np.zeros((1, 4))) == 0.0


def test_three_points_on_a_line_by_hand():
    # Gaps 1 and 3: H = log2(3) on [0, 1), then clusters {2, 1}: H = 0.918.. on [1, 3).
    x = np.array([[0.0], [1.0], [4.0]])
    h2 = -(2 / 3 * np.log2(2 / 3) + 1 / 3 * np.log2(1 / 3))
    assert social_entropy(x) == pytest.approx(np.log2(3) * 1 + h2 * 2)


def test_natural_log_base():
    x = np.array([[0.0], [2.0]])
    assert social_entropy(x, base=np.e) == pytest.approx(2 * np.log(2))


def test_against_brute_force_integration():
    rng = np.random.default_rng(42)
    for n, dim in [(5, 2), (12, 3), (20, 24)]:
        x = rng.normal(0, 1, (n, dim))
        d = pdist(x)
        h_max, steps = d.max() * 1.01, 1000
        exact = social_entropy(x)
        approx = brute_force_entropy(x, h_max, steps)
        # H is a step function with n - 1 jumps, each at most log2(n): the midpoint
        # rule errs by at most half a cell per jump.
        assert exact == pytest.approx(approx, abs=(n - 1) * np.log2(n) * h_max / steps / 2)
        assert exact > 0


def test_two_tight_clusters():
    # Two tight clusters far apart: entropy ~ 1 bit times the gap (Pugh's motivation).
    rng = np.random.default_rng(3)
    clustered = np.concatenate([rng.normal(0, 0.01, (5, 2)), rng.normal(10, 0.01, (5, 2))])
    # ~1 bit between the clusters over the ~14.14 gap, almost nothing inside them.
    assert social_entropy(clustered) == pytest.approx(np.sqrt(200.0), abs=0.3)
    # Euclidean diversity barely sees the clustering: half the pairs span the gap.
    assert euclidean_diversity(clustered) == pytest.approx(np.sqrt(200.0) * 50 / 90, abs=0.1)


def test_invariances():
    rng = np.random.default_rng(8)
    x = rng.normal(0, 2, (15, 4))
    perm = rng.permutation(15)
    shift = rng.normal(0, 100, 4)
    for f in (social_entropy, euclidean_diversity):
        assert f(x[perm]) == pytest.approx(f(x))
        assert f(x + shift) == pytest.approx(f(x))
        assert f(3.0 * x) == pytest.approx(3.0 * f(x))      # both scale with distance


def test_euclidean_matches_pugh_formula_and_pdist():
    rng = np.random.default_rng(1)
    x = rng.normal(0, 1, (9, 5))
    n = len(x)
    pairs = sum(np.linalg.norm(a - b) for i, a in enumerate(x) for j, b in enumerate(x) if i != j)
    pugh = pairs / (n * (n - 1))
    assert euclidean_diversity(x) == pytest.approx(pugh)
    assert euclidean_diversity(x) == pytest.approx(pdist(x).mean())


@pytest.mark.parametrize('bad', [np.zeros(3), np.zeros((2, 2, 2)),
                                 np.array([[0.0, np.nan], [1.0, 1.0]])])
def test_invalid(bad):
    with pytest.raises(ValueError):
        social_entropy(bad)
    with pytest.raises(ValueError):
        euclidean_diversity(bad)


def test_small_populations_take_the_same_spanning_tree(monkeypatch) -> None:
    """Up to _SMALL members Prim's steps run on lists: the same edges as numpy's, ties
    (duplicated members, rounded positions) included."""
    from swarm_pso_node.learning import diversity
    rng = np.random.default_rng(0)
    for t in range(60):
        n = int(rng.integers(2, diversity._SMALL + 1))
        x = rng.normal(size=(n, int(rng.integers(1, 25))))
        if t % 3 == 0:
            x[rng.integers(0, n, n // 2)] = x[0]
        if t % 5 == 0:
            x = np.round(x)
        d = diversity._distances(x)
        small = diversity._mst_heights(d)
        monkeypatch.setattr(diversity, '_SMALL', 0)
        assert diversity._mst_heights(d) == small
        monkeypatch.undo()


def test_large_populations_get_the_same_distances_in_blocks(monkeypatch) -> None:
    """Above _BLOCK_ABOVE members the matrix is computed in row blocks: the same numbers."""
    from swarm_pso_node.learning import diversity
    x = np.random.default_rng(1).uniform(-20, 20, (diversity._BLOCK_ABOVE + 77, 24))
    blocked = diversity._distances(x)
    monkeypatch.setattr(diversity, '_BLOCK_ABOVE', 10 ** 9)
    assert np.array_equal(blocked, diversity._distances(x))
