"""oakink.metrics: the grasp metrics of posed hands on one object, equal to `oakink metrics
grasp` (the C++ program) on the same grasps."""
import json
import os
import subprocess

import numpy as np
import pytest

import oakink
from oakink import geom, hand, metrics


def box(s=0.06):
    V = np.array([[s * (i & 1), s * ((i >> 1) & 1), s * ((i >> 2) & 1)] for i in range(8)], dtype=float) - s / 2
    F = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7],
                  [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]], dtype=np.int32)
    return V, F


@pytest.fixture(scope="module")
def grasps():
    layer = hand.HandLayer("open")
    rng = np.random.default_rng(3)
    poses = rng.normal(0, 0.2, (3, 48))
    tsls = np.array([[0.3, 0.0, 0.0], [0.0, 0.0, 0.0], [0.02, 0.01, 0.0]])  # far, through, touching
    return layer, poses, tsls, layer(poses, tsl=tsls)


def test_metrics_of_a_batch(grasps):
    layer, poses, tsls, out = grasps
    V, F = box()
    ev = metrics.GraspEvaluator(V, F, simulate=False)
    m = ev(out.verts, layer.model.faces)
    assert set(m) >= {"penetration_depth_cm", "intersection_volume_cm3", "sim_displacement_cm", "in_contact"}
    assert m["penetration_depth_cm"][0] == 0 and not m["in_contact"][0]
    assert m["penetration_depth_cm"][1] > 0.5 and m["intersection_volume_cm3"][1] > 1
    assert np.isnan(m["sim_displacement_cm"]).all()
    one = ev(out.verts[1], layer.model.faces)
    assert one["penetration_depth_cm"][0] == m["penetration_depth_cm"][1]
    with pytest.raises(oakink.InvalidInputError, match="hand_verts"):
        ev(out.verts[:, :, :2], layer.model.faces)


def test_equals_the_program(grasps, tmp_path):
    exe = os.environ.get("OAKINK_EXE")
    if not exe:
        pytest.skip("OAKINK_EXE not set (ctest sets it)")
    layer, poses, tsls, out = grasps
    V, F = box()
    geom.write_mesh(str(tmp_path / "box.obj"), V, F)
    params = [{"pose": p.tolist(), "shape": [0.0] * 10, "tsl": t.tolist()} for p, t in zip(poses, tsls)]
    (tmp_path / "p.json").write_text(json.dumps(params))
    run = subprocess.run([exe, "metrics", "grasp", "--object", str(tmp_path / "box.obj"), "--model", "open",
                          "--params", str(tmp_path / "p.json"), "--json", "--gravity", "0,0,-9.8"],
                         capture_output=True, text=True, check=True)
    ref = json.loads(run.stdout)
    ref = ref["grasps"] if isinstance(ref, dict) else ref
    m = metrics.GraspEvaluator(V, F, simulate=True)(out.verts, layer.model.faces)
    for b in range(3):
        assert abs(ref[b]["penetration_depth_cm"] - m["penetration_depth_cm"][b]) < 1e-9
        assert abs(ref[b]["intersection_volume_cm3"] - m["intersection_volume_cm3"][b]) < 1e-9
        if ref[b]["sim_displacement_cm"] is not None:
            assert abs(ref[b]["sim_displacement_cm"] - m["sim_displacement_cm"][b]) < 1e-6
        assert ref[b]["in_contact"] == bool(m["in_contact"][b])
