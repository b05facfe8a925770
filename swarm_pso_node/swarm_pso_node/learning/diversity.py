"""Population diversity (Pugh & Martinoli 2009, Sec. 6).

* Euclidean diversity D_eu = 1 / (N (N - 1)) sum_a sum_{b != a} ||a - b||, the
  mean pairwise distance.
* Entropic diversity, the hierarchic social entropy (Balch): members within
  distance h are directly connected, clusters are the connected components,
  H(h) = -sum_i p_i log2 p_i with p_i = n_i / N, and D_en = int_0^inf H(h) dh.

Pugh prints "log" without a base; Balch's social entropy is Shannon entropy in
bits, so base 2 is the default (two points at distance d give D_en = d).

The clusters at threshold h are those of single-linkage clustering cut at h, so
H(h) is a step function that changes only at the N - 1 merge heights (the edge
lengths of the minimum spanning tree) and is 0 above the last one. The integral
is therefore the exact finite sum sum_k H_k (h_{k+1} - h_k).

Plain numpy (Prim's minimum spanning tree on the distance matrix), no scipy: the
learner node computes it every iteration and imports this module at start-up.
"""
from __future__ import annotations

import numpy as np


def _as_population(positions: np.ndarray) -> np.ndarray:
    x = np.asarray(positions, dtype=float)
    if x.ndim != 2:
        raise ValueError(f'positions must have shape (N, D), got {x.shape}')
    if not np.isfinite(x).all():
        raise ValueError('positions must be finite')
    return x


_BLOCK_ABOVE = 256   # larger populations: the matrix in blocks of _BLOCK rows, so the
_BLOCK = 64          # differences fit in the cache (each entry's arithmetic is unchanged)


def _distances(x: np.ndarray) -> np.ndarray:
    """(N, N) Euclidean distance matrix."""
    n = x.shape[0]
    if n <= _BLOCK_ABOVE:
        diff = x[:, None, :] - x[None, :, :]
        return np.sqrt(np.einsum('ijk,ijk->ij', diff, diff))
    out = np.empty((n, n))
    for a in range(0, n, _BLOCK):
        diff = x[a:a + _BLOCK, None, :] - x[None, :, :]
        out[a:a + _BLOCK] = np.sqrt(np.einsum('ijk,ijk->ij', diff, diff))
    return out


def _mst_heights(d: np.ndarray) -> list[tuple[float, int, int]]:
    """Edges (length, a, b) of a minimum spanning tree of the complete graph ``d`` (Prim)."""
    n = d.shape[0]
    if n <= _SMALL:
        return _mst_heights_small(d.tolist())
    in_tree = np.zeros(n, dtype=bool)
    in_tree[0] = True
    best = d[0].copy()
    parent = np.zeros(n, dtype=int)
    edges = []
    for _ in range(n - 1):
        cand = np.where(in_tree, np.inf, best)
        j = int(np.argmin(cand))
        edges.append((float(cand[j]), int(parent[j]), j))
        in_tree[j] = True
        closer = d[j] < best
        best = np.where(closer, d[j], best)
        parent = np.where(closer, j, parent)
    return sorted(edges)


def distances(positions: np.ndarray) -> np.ndarray:
    """(N, N) Euclidean distance matrix of positions, shape (N, D): pass it to both
    diversities of one population to compute it once (large populations)."""
    return _distances(_as_population(positions))


_SMALL = 64    # up to this many members Prim's steps run on Python lists (numpy's per-call
               # cost dominates there); the same comparisons, so the same edges


def _mst_heights_small(d: list[list[float]]) -> list[tuple[float, int, int]]:
    """`_mst_heights` on a nested list: the same first-minimum choice, the same edges."""
    n = len(d)
    inf = float('inf')
    in_tree = [False] * n
    in_tree[0] = True
    best = list(d[0])
    parent = [0] * n
    edges = []
    for _ in range(n - 1):
        j, low = 0, inf
        for i in range(n):
            c = inf if in_tree[i] else best[i]
            if c < low or (j == 0 and i == 0):      # np.argmin: the first minimum
                j, low = i, c
        edges.append((low, parent[j], j))
        in_tree[j] = True
        row = d[j]
        for i in range(n):
            if row[i] < best[i]:
                best[i] = row[i]
                parent[i] = j
    return sorted(edges)


def euclidean_diversity(positions: np.ndarray, *, dist: np.ndarray | None = None) -> float:
    """Mean pairwise Euclidean distance of positions, shape (N, D); 0 for N < 2.
    ``dist``: their `distances`, if already computed."""
    x = _as_population(positions)
    if x.shape[0] < 2:
        return 0.0
    d = _distances(x) if dist is None else dist
    return float(np.mean(d[np.triu_indices(x.shape[0], 1)]))


def social_entropy(positions: np.ndarray, *, base: float = 2.0,
                   dist: np.ndarray | None = None) -> float:
    """Hierarchic social entropy of positions, shape (N, D), computed exactly
    (``dist``: their `distances`, if already computed).

    Walks the single-linkage merges in order of height, tracking cluster sizes,
    and sums H(h) times the length of each interval where the partition is fixed.
    """
    x = _as_population(positions)
    n = x.shape[0]
    if n < 2:
        return 0.0
    if not base > 1:
        raise ValueError(f'base must be > 1, got {base}')
    # Single-linkage merges = the MST edges in increasing length (Kruskal, union-find).
    root = list(range(n))
    size = [1] * n

    def find(i: int) -> int:
        while root[i] != i:
            root[i] = root[root[i]]
            i = root[i]
        return i
    total = 0.0
    h_prev = 0.0
    entropy = np.log(n) / np.log(base)                      # all singletons below the first merge
    for height, a, b in _mst_heights(_distances(x) if dist is None else dist):
        total += entropy * (height - h_prev)
        h_prev = height
        ra, rb = find(a), find(b)
        # Update H incrementally: remove the two merged clusters, add the union.
        pa, pb = size[ra] / n, size[rb] / n
        pu = pa + pb
        entropy += (pa * np.log(pa) + pb * np.log(pb) - pu * np.log(pu)) / np.log(base)
        root[rb] = ra
        size[ra] += size[rb]
    return float(total)
