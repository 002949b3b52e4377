"""Point location equals a brute-force search on polyhedral partitions."""

from __future__ import annotations

import numpy as np
import pytest

from oculomotor.control.explicit import HyperplaneTree
from oculomotor.control.polytope import Polytope, region_vertices


def voronoi_partition(rng, n, d, half=1.0):
    """Voronoi cells of n random sites in [-half, half]^d (a partition of the box)."""
    sites = rng.uniform(-half, half, (n, d))
    regions = []
    for i in range(n):
        others = np.delete(sites, i, axis=0)
        A = others - sites[i]
        b = 0.5 * (np.sum(others**2, axis=1) - np.sum(sites[i] ** 2))
        box = Polytope.box(-half * np.ones(d), half * np.ones(d))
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
    verts[1] = np.zeros((0, d))  # as must one with an empty vertex list
    tree = HyperplaneTree(regions, verts, leaf_size=3, min_gain=0.95)
    stats = tree.depth_stats()
    assert stats["leaves"] > 1 and stats["max_depth"] >= 2
    for p in rng.uniform(-1.2, 1.2, (3000, d)):
        k = tree.locate(p)
        assert k == tree.locate_brute(p), p  # the lowest-indexed region holding p, or -1
        if k >= 0:
            A, b = regions[k]
            assert np.all(A @ p <= b + 1e-9)


@pytest.mark.parametrize("d", [2, 5])
def test_overlapping_partitions_give_the_lowest_index(d):
    """Stacked partitions (as the minimum-time selection stacks K_1, K_2, ...): a point in
    several regions gets the lowest-indexed one, exactly as the brute-force search."""
    rng = np.random.default_rng(3 + d)
    inner = voronoi_partition(rng, 25, d, half=0.5)
    outer = voronoi_partition(rng, 40, d)
    regions = inner + outer
    lo, hi = -np.ones(d), np.ones(d)
    tree = HyperplaneTree(regions, [region_vertices(A, b, lo, hi) for A, b in regions])
    hits_inner = 0
    for p in rng.uniform(-1.1, 1.1, (3000, d)):
        k = tree.locate(p)
        assert k == tree.locate_brute(p), p
        hits_inner += 0 <= k < len(inner)
    assert hits_inner > 50  # the test reaches the overlap


def test_hull_rows_of_a_partition_of_the_box():
    """The regions of a partition of the box have the box as their hull: its 2 d facets are
    the rows valid at every vertex; interior facets are not."""
    from oculomotor.control.explicit import hull_rows

    d = 3
    rng = np.random.default_rng(7)
    regions = voronoi_partition(rng, 30, d)
    lo, hi = -np.ones(d), np.ones(d)
    verts = np.vstack([region_vertices(A, b, lo, hi) for A, b in regions])
    H, h = hull_rows(np.vstack([A for A, _ in regions]),
                     np.concatenate([b for _, b in regions]), verts)
    assert H.shape == (2 * d, d)
    np.testing.assert_allclose(np.sort(np.abs(H).sum(axis=1)), np.ones(2 * d))
    np.testing.assert_allclose(h, np.ones(2 * d))
