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


def test_sdf_grid_against_the_exact_distance():
    V, F = box()
    g = geom.SdfGrid(V, F, pitch_m=0.0025, padding_m=0.01)
    nx, ny, nz = g.shape
    assert g.values.shape == (nz, ny, nx) and abs(g.pitch - 0.0025) < 1e-15
    assert np.allclose(g.origin, [-0.01, -0.01, -0.01])
    i, j, k = 3, 5, 7  # node (i, j, k) is values[k, j, i] at origin + pitch * (i, j, k)
    node = np.array(g.origin) + g.pitch * np.array([i, j, k])
    assert abs(g.values[k, j, i] - geom.signed_distance(V, F, node[None])[0]) < 1e-12
    rng = np.random.default_rng(0)
    P = rng.uniform(-0.005, 0.055, (500, 3))
    exact = geom.signed_distance(V, F, P)
    assert np.abs(g.value(P) - exact).max() < 0.0025  # trilinear error below one pitch
    d, grad = g.value_and_gradient(P)
    assert np.allclose(d, g.value(P))
    # Just inside the face x = 0, away from the edges: the distance grows inwards along +x, so the
    # gradient of the signed distance is (-1, 0, 0).
    Q = np.column_stack([rng.uniform(0.004, 0.012, 50), rng.uniform(0.02, 0.03, (50, 2))])
    _, gq = g.value_and_gradient(Q)
    assert np.allclose(gq, [-1, 0, 0], atol=1e-6)
    far = g.value(np.array([[0.5, 0.025, 0.025]]))[0]  # outside the box: value + distance to the box
    assert far > 0.4
    with pytest.raises(oakink.InvalidInputError, match="pitch_m"):
        geom.SdfGrid(V, F, pitch_m=0)
    with pytest.raises(oakink.InvalidInputError, match="2\\^28"):
        geom.SdfGrid(V * 1000, F, pitch_m=0.0001)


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
