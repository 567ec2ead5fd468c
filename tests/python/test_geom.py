"""oakink.geom: reading and writing meshes, signed distance, closest points, watertight repair,
sampling and the topology report, with typed errors."""
import numpy as np
import pytest

import oakink
from oakink import geom


def box(s=0.05):
    V = np.array([[s * (i & 1), s * ((i >> 1) & 1), s * ((i >> 2) & 1)] for i in range(8)], dtype=float)
    F = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7],
                  [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]], dtype=np.int32)
    return V, F


def test_box_distances_and_topology(tmp_path):
    V, F = box()
    t = geom.topology(V, F)
    assert t["watertight"] and t["outward"] and t["components"] == 1
    assert abs(geom.volume(V, F) - 0.05 ** 3) < 1e-15
    P = np.array([[0.025, 0.025, 0.025], [0.025, 0.025, 0.08], [0.1, 0.025, 0.025]])
    d = geom.signed_distance(V, F, P)
    assert np.allclose(d, [-0.025, 0.03, 0.05], atol=1e-12)
    assert np.allclose(geom.signed_distance(V, F, P, sign="pseudonormal"), d, atol=1e-12)
    C, dist, faces = geom.closest_points(V, F, P)
    assert np.allclose(C[1], [0.025, 0.025, 0.05]) and np.allclose(dist, np.abs(d)) and (faces >= 0).all()
    path = str(tmp_path / "box.ply")
    geom.write_mesh(path, V, F)
    m = geom.read_mesh(path)
    assert np.allclose(m["V"], V) and (m["F"] == F).all()


def test_watertight_and_sampling():
    V, F = box()
    P, N, faces = geom.sample_surface(V, F, 200, seed=1)
    assert P.shape == (200, 3) and np.allclose(np.linalg.norm(N, axis=1), 1)
    assert np.abs(geom.signed_distance(V, F, P)).max() < 1e-9
    open_V, open_F = V, F[2:]  # the box without its bottom
    assert not geom.topology(open_V, open_F)["watertight"]
    W, WF = geom.make_watertight(open_V, open_F, pitch_m=0.004)
    assert geom.topology(W, WF)["watertight"]


def test_errors():
    V, F = box()
    with pytest.raises(oakink.InvalidInputError, match=r"points must have shape \(N, 3\)"):
        geom.signed_distance(V, F, np.zeros((4, 2)))
    with pytest.raises(oakink.InvalidInputError):
        geom.signed_distance(V, F + 10, np.zeros((1, 3)))
    with pytest.raises(oakink.IOError, match="nothing.obj"):
        geom.read_mesh("/nonexistent/nothing.obj")
