"""Connected components of a graph given as edge arrays, vectorised with numpy.

Hooking plus pointer jumping (Shiloach-Vishkin style): each round points every edge's larger root
at its smaller one and compresses paths, so it needs O(log n) rounds on the voxel and place graphs
here. Labels are numbered by their smallest node, so the result depends only on the graph.
"""

from __future__ import annotations

import numpy as np


def connected_components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Component label (0..C-1, ordered by smallest member) of nodes 0..n-1 joined by edges a[k]-b[k]."""
    parent = np.arange(n, dtype=np.int64)
    a = np.asarray(a, dtype=np.int64)
    b = np.asarray(b, dtype=np.int64)
    while len(a):
        ra, rb = parent[a], parent[b]
        differ = ra != rb
        if not differ.any():
            break
        a, b, ra, rb = a[differ], b[differ], ra[differ], rb[differ]
        np.minimum.at(parent, np.maximum(ra, rb), np.minimum(ra, rb))
        while True:
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand
    roots, labels = np.unique(parent, return_inverse=True)
    return labels.reshape(-1)
