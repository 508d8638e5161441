"""The boundary's nearest points (`sim2d.world.geometry.nearest_on_segments`, compiled): against
shapely's, and the rule at a vertex."""

from __future__ import annotations

import numpy as np
import shapely

from sim2d.world.geometry import Polyline, nearest_on_segments


def random_polylines(rng: np.random.Generator, count: int):
    for _ in range(count):
        p = np.cumsum(rng.normal(size=(int(rng.integers(2, 8)), 2)) * 3.0, axis=0)
        x = rng.uniform(p.min(axis=0) - 3.0, p.max(axis=0) + 3.0, size=(300, 2))
        yield p, np.concatenate([x, p, p + rng.normal(size=p.shape) * 1e-9])


def test_nearest_points_and_distances_are_shapely_s():
    for p, x in random_polylines(np.random.default_rng(5), 100):
        line = Polyline(p)
        f, seg = line.nearest(x)
        _, _, d2 = nearest_on_segments(x, line.start, line.end)
        points = shapely.points(x)
        want = shapely.get_coordinates(shapely.line_interpolate_point(
            shapely.LineString(p), shapely.line_locate_point(shapely.LineString(p), points)))
        np.testing.assert_allclose(f, want, rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.sqrt(d2), shapely.distance(shapely.LineString(p), points), rtol=0,
                                   atol=1e-12)
        # f lies on its segment
        t = line.tangent[seg]
        rel = f - line.start[seg]
        assert np.abs(t[:, 0] * rel[:, 1] - t[:, 1] * rel[:, 0]).max() < 1e-12
        assert ((rel * t).sum(axis=1) >= -1e-12).all() and ((rel * t).sum(axis=1) <= line.length[seg] + 1e-12).all()


def test_at_a_vertex_the_segment_is_the_one_ahead():
    line = Polyline([(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)])
    # beyond the convex corners (4, 0) and (4, 4), and on each vertex itself
    x = np.array([[5.0, -1.0], [6.0, -0.5], [5.0, 5.0], [4.0, 0.0], [4.0, 4.0], [0.0, 0.0]])
    f, seg = line.nearest(x)
    np.testing.assert_array_equal(f, [[4, 0], [4, 0], [4, 4], [4, 0], [4, 4], [0, 0]])
    np.testing.assert_array_equal(seg, [1, 1, 2, 1, 2, 0])
    # equally near two segments that do not meet: the later one
    f, seg = line.nearest(np.array([[2.0, 2.0]]))
    assert seg[0] == 2 and np.array_equal(f[0], [2.0, 4.0])


def test_a_nan_position_has_no_nearest_point():
    line = Polyline([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)])
    f, seg, d2 = nearest_on_segments(np.array([[np.nan, 0.0], [0.5, 0.5]]), line.start, line.end)
    assert np.isnan(f[0]).all() and seg[0] == 1 and d2[0] == np.inf
    assert d2[1] == 0.25
