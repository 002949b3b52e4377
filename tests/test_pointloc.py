"""Point location equals a brute-force search on polyhedral partitions."""

from __future__ import annotations

import numpy as np
import pytest

from oculomotor.control.pointloc import HyperplaneTree, region_vertices
from oculomotor.control.polytope import Polytope


def voronoi_partition(rng, n, d):
    """Voronoi cells of n random sites in [-1, 1]^d (a partition of the box)."""
    sites = rng.uniform(-1, 1, (n, d))
    regions = []
    for i in range(n):
        others = np.delete(sites, i, axis=0)
        A = others - sites[i]
        b = 0.5 * (np.sum(others**2, axis=1) - np.sum(sites[i] ** 2))
        box = Polytope.box(-np.ones(d), np.ones(d))
        regions.append((np.vstack([A, box.H]), np.concatenate([b, box.h])))
    return regions


def test_empty_partition_and_outside_points():
    tree = HyperplaneTree([], [])
    assert tree.locate(np.zeros(2)) == -1
    A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    b = np.array([0.5, 0.5, 0.5, 0.5])
    tree = HyperplaneTree([(A, b)], [region_vertices(A, b, -np.ones(2), np.ones(2))])
    assert tree.locate(np.zeros(2)) == 0
    assert tree.locate(np.array([0.9, 0.0])) == -1


@pytest.mark.parametrize("d,n", [(2, 80), (4, 60), (5, 60)])
def test_hyperplane_tree_matches_brute_force(d, n):
    rng = np.random.default_rng(10 + d)
    regions = voronoi_partition(rng, n, d)
    lo, hi = -np.ones(d), np.ones(d)
    verts = [region_vertices(A, b, lo, hi) for A, b in regions]
    verts[0] = None  # a region without vertices must still be found (it goes to every leaf)
    tree = HyperplaneTree(regions, verts, leaf_size=3, min_gain=0.95)
    stats = tree.depth_stats()
    assert stats["leaves"] > 1 and stats["max_depth"] >= 2
    for p in rng.uniform(-1.2, 1.2, (3000, d)):
        k = tree.locate(p)
        ref = tree.locate_brute(p)
        assert (k == -1) == (ref == -1), (p, k, ref)
        if k >= 0:
            A, b = regions[k]
            assert np.all(A @ p <= b + 1e-9)
