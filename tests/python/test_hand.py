"""oakink.hand and oakink.torch: shapes, dtypes, modes, errors, agreement with the C++
program, and the analytic backward pass against torch.autograd.gradcheck."""
import json
import os
import subprocess

import numpy as np
import pytest

import oakink
from oakink import hand


@pytest.fixture(scope="module")
def layer():
    return hand.HandLayer("open")


def random_pose(B, seed=0, scale=0.3):
    return np.random.default_rng(seed).normal(0, scale, (B, 48))


def test_version_and_model(layer):
    assert oakink.__version__.count(".") == 2
    m = layer.model
    assert m.side == "right" and m.num_vertices == m.v_template.shape[0]
    assert m.faces.shape[1] == 3 and m.faces.dtype == np.int32
    assert hand.load_model("open-left").side == "left"


def test_shapes_dtypes_and_batch_equals_single(layer):
    pose = random_pose(5)
    shape = np.random.default_rng(1).normal(0, 1, (5, layer.model.num_shape))
    tsl = np.random.default_rng(2).normal(0, 0.1, (5, 3))
    out = layer(pose, shape, tsl)
    V = layer.model.num_vertices
    assert out.verts.shape == (5, V, 3) and out.joints.shape == (5, 21, 3) and out.verts.dtype == np.float64
    for b in range(5):
        one = layer(pose[b], shape[b], tsl[b])
        assert np.abs(one.verts[0] - out.verts[b]).max() < 1e-12
    f32 = layer(pose.astype(np.float32), shape, tsl)
    assert f32.verts.dtype == np.float32 and np.abs(f32.verts - out.verts).max() < 1e-5
    # float32 poses are computed in float32: against float64 on the same (rounded) poses the
    # difference is float32 rounding, not zero and below a micrometre.
    ref = layer(pose.astype(np.float32).astype(np.float64), shape, tsl)
    d = np.abs(f32.verts.astype(np.float64) - ref.verts).max()
    assert 0 < d < 1e-6, d
    assert np.abs(f32.joints.astype(np.float64) - ref.joints).max() < 1e-6


def test_rest_pose_is_the_template(layer):
    out = layer(np.zeros(48))
    assert np.abs(out.verts[0] - layer.model.v_template).max() < 1e-12


def test_quat_and_pca_modes_agree_with_axis_angle(layer):
    pose = random_pose(3, seed=4)
    ref = layer(pose).verts
    # Quaternions (w, x, y, z) of the same rotations.
    aa = pose.reshape(3, 16, 3)
    angle = np.linalg.norm(aa, axis=-1, keepdims=True)
    q = np.concatenate([np.cos(angle / 2), np.sin(angle / 2) * aa / angle], axis=-1)
    quat = hand.HandLayer(layer.model, rot_mode="quat")
    assert np.abs(quat(q).verts - ref).max() < 1e-10
    pca = hand.HandLayer(layer.model, use_pca=True, ncomps=6)
    coeffs = np.random.default_rng(5).normal(0, 0.5, (2, 9))
    full = np.concatenate([coeffs[:, :3], coeffs[:, 3:] @ layer.model.hands_components[:6]], axis=1)
    assert np.abs(pca(coeffs).verts - layer(full).verts).max() < 1e-12


def test_center_idx_and_tsl(layer):
    pose = random_pose(2, seed=6)
    c = hand.HandLayer(layer.model, center_idx=9)(pose, tsl=np.array([0.1, 0.2, 0.3]))
    assert np.abs(c.joints[:, 9] - [0.1, 0.2, 0.3]).max() < 1e-12
    assert c.center_joint.shape == (2, 1, 3)


def test_errors_are_typed_with_messages(layer):
    with pytest.raises(oakink.InvalidInputError, match=r"pose must have shape \(B, 48\)"):
        layer(np.zeros((2, 47)))
    with pytest.raises(ValueError):  # InvalidInputError is a ValueError
        layer(np.zeros(48), shape=np.zeros(3))
    with pytest.raises(oakink.IOError) as e:
        hand.load_model("/nonexistent/MANO_RIGHT.pkl")
    assert isinstance(e.value, OSError) and "MANO_RIGHT.pkl" in str(e.value)
    with pytest.raises(oakink.InvalidInputError, match="rot_mode"):
        hand.HandLayer("open", rot_mode="euler")


def test_equals_the_program(layer, tmp_path):
    """The Python layer gives what `oakink hand forward` prints (the C++ layer)."""
    exe = os.environ.get("OAKINK_EXE")
    if not exe:
        pytest.skip("OAKINK_EXE not set (ctest sets it)")
    pose = random_pose(1, seed=7)[0]
    params = tmp_path / "p.json"
    params.write_text(json.dumps([{"pose": pose.tolist(), "shape": [0.5] + [0.0] * 9, "tsl": [0.01, 0.02, 0.03]}]))
    result = tmp_path / "out.json"
    subprocess.run([exe, "hand", "forward", "--model", "open", "--params", str(params), "--out", str(result)],
                   capture_output=True, text=True, check=True)
    ref = json.loads(result.read_text())[0]
    shape = np.zeros(layer.model.num_shape)
    shape[0] = 0.5
    out = layer(pose, shape, [0.01, 0.02, 0.03])
    assert np.abs(np.asarray(ref["joints21_m"]) - out.joints[0]).max() < 1e-9
    assert np.abs(np.asarray(ref["verts_m"]) - out.verts[0]).max() < 1e-9


def test_left_mano_shapedirs_convention(tmp_path):
    """A left MANO file (a MANO-sized random one from the C++ tests' fixture generator): the
    file's shapedirs by default (manotorch), shapedirs[:, 0, :] negated with 'smplx'."""
    import subprocess
    import sys
    gen = os.path.join(os.path.dirname(__file__), "..", "hand", "fixtures", "make_fixtures.py")
    subprocess.run([sys.executable, gen, "mano", "--out", str(tmp_path)], check=True, capture_output=True)
    path = str(tmp_path / "MANO_LEFT.pkl")
    a, b = hand.load_model(path), hand.load_model(path, left_shapedirs="smplx")
    sa, sb = a.shapedirs.reshape(-1, 3, a.num_shape), b.shapedirs.reshape(-1, 3, b.num_shape)
    assert np.array_equal(sa[:, 0], -sb[:, 0]) and np.array_equal(sa[:, 1:], sb[:, 1:]) and np.abs(sa[:, 0]).max() > 0
    beta = np.linspace(-1, 1, a.num_shape)
    va = hand.HandLayer(a)(np.zeros(48), beta).verts[0]  # rest pose: v_template + shapedirs beta
    assert np.abs(va - (a.v_template + (a.shapedirs @ beta).reshape(-1, 3))).max() < 1e-12
    with pytest.raises(oakink.InvalidInputError, match="smplx"):
        hand.load_model(path, left_shapedirs="mano")


def test_reverse_pass_equals_jacobian_contraction(layer):
    """The tape's reverse pass (the torch backward) against the layer's Jacobians."""
    from oakink import _oakink
    rng = np.random.default_rng(4)
    B, S, V = 3, layer.model.num_shape, layer.model.num_vertices
    pose, shape = rng.normal(0, 0.4, (B, 48)), rng.normal(0, 1, (B, S))
    gv, gj = rng.normal(size=(B, V, 3)), rng.normal(size=(B, 21, 3))
    _, _, _, dv, dj = _oakink.hand.forward(layer.model, pose, shape, None, True, 1)
    want = np.einsum("bi,bip->bp", gv.reshape(B, -1), dv) + np.einsum("bi,bip->bp", gj.reshape(B, -1), dj)
    _, _, _, tape = _oakink.hand.forward_tape(layer.model, pose, shape, None, 2)
    got = tape.vjp(gv, gj, None, 2)
    assert np.abs(got - want).max() < 1e-10 * max(1.0, np.abs(want).max())
    assert np.abs(tape.vjp(None, gj) - np.einsum("bi,bip->bp", gj.reshape(B, -1), dj)).max() < 1e-10
    with pytest.raises(oakink.InvalidInputError, match="grad_verts"):
        tape.vjp(gv[:, :10])


def test_torch_layer_gradcheck_and_agreement(layer):
    torch = pytest.importorskip("torch")
    from oakink.torch import ManoLayer
    m = ManoLayer(layer.model)
    g = torch.Generator().manual_seed(0)
    pose = (0.3 * torch.randn(2, 48, generator=g, dtype=torch.float64)).requires_grad_()
    betas = (0.5 * torch.randn(2, layer.model.num_shape, generator=g, dtype=torch.float64)).requires_grad_()
    tsl = (0.1 * torch.randn(2, 3, generator=g, dtype=torch.float64)).requires_grad_()
    out = m(pose, betas, tsl)
    ref = layer(pose.detach().numpy(), betas.detach().numpy(), tsl.detach().numpy())
    assert np.abs(out.verts.detach().numpy() - ref.verts).max() < 1e-12
    assert np.abs(out.anchors.detach().numpy() - ref.anchors).max() < 1e-12

    def fn(p, b, t):
        o = m(p, b, t)
        return o.verts[:, ::50], o.joints, o.anchors
    assert torch.autograd.gradcheck(fn, (pose, betas, tsl), eps=1e-6, atol=1e-6)
    # Each output alone (the others' gradients are None in the backward pass), and with center_idx.
    for k in range(3):
        assert torch.autograd.gradcheck(lambda p, b: fn(p, b, tsl)[k], (pose, betas), eps=1e-6, atol=1e-6)
    c = ManoLayer(layer.model, center_idx=9)
    assert torch.autograd.gradcheck(lambda p: c(p, betas).verts[:, ::40], (pose,), eps=1e-6, atol=1e-6)
    # Through the quaternion and PCA conversions too (torch differentiates those).
    q = ManoLayer(layer.model, rot_mode="quat")
    quat = torch.nn.functional.normalize(torch.randn(1, 16, 4, generator=g, dtype=torch.float64) + torch.tensor(
        [3.0, 0, 0, 0], dtype=torch.float64), dim=-1).requires_grad_()
    assert torch.autograd.gradcheck(lambda x: q(x).joints, (quat,), eps=1e-6, atol=1e-6)
    # float32 in, float32 out, gradients flow.
    p32 = pose.detach().float().requires_grad_()
    m(p32).joints.sum().backward()
    assert p32.grad is not None and p32.grad.dtype == torch.float32
