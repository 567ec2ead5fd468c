#!/usr/bin/env python3
"""The hand layer through Python (docs/python.md, docs/benchmarks.md), side by side in one
process with the same MANO formula written here, vectorised:
  forward:          oakink.hand.HandLayer vs numpy, batch 1 and 1,024, float64 and float32
  forward+backward: oakink.torch.ManoLayer vs plain torch ops (manotorch's formula, autograd),
                    batch 1 and 256, one thread each (torch.set_num_threads(1), threads=1)
Both peers are checked against oakink's output first (max vertex difference printed).
  PYTHONPATH=build/python /usr/bin/python3 bench/bench_python_hand.py [--model open] [--repeat 20]
"""
import argparse
import os
import time

# One thread everywhere (the peers' BLAS too: a multi-threaded OpenBLAS spinning on a loaded
# machine made single timings swing by 10x).
for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402

import oakink  # noqa: E402
from oakink import hand  # noqa: E402

KP = [0, 13, 14, 15, 16, 1, 2, 3, 17, 4, 5, 6, 18, 10, 11, 12, 19, 7, 8, 9, 20]


def rodrigues_np(r):
    theta = np.linalg.norm(r, axis=-1, keepdims=True)
    k = r / np.maximum(theta, 1e-12)
    K = np.zeros(r.shape[:-1] + (3, 3), r.dtype)
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = k[..., 2], -k[..., 1], k[..., 0]
    s, c = np.sin(theta)[..., None], np.cos(theta)[..., None]
    return np.eye(3, dtype=r.dtype) + s * K + (1 - c) * (K @ K)


class NumpyMano:
    def __init__(self, m, dtype):
        self.dtype = dtype
        self.vt = m.v_template.astype(dtype)
        V, S = self.vt.shape[0], m.num_shape
        self.sd = m.shapedirs.reshape(V, 3, S).astype(dtype)
        self.pd = m.posedirs.astype(dtype)
        self.Jr = m.J_regressor.astype(dtype)
        self.W = m.weights.astype(dtype)
        self.parents = m.parents
        self.tips = m.tip_vertex_ids

    def __call__(self, pose, betas):
        B = pose.shape[0]
        vs = self.vt[None] + np.einsum("vcs,bs->bvc", self.sd, betas)
        J = np.einsum("jv,bvc->bjc", self.Jr, vs)
        R = rodrigues_np(pose.reshape(B, 16, 3))
        feat = (R[:, 1:] - np.eye(3, dtype=self.dtype)).reshape(B, 135)
        vp = vs + (feat @ self.pd.T).reshape(B, -1, 3)
        G = np.zeros((B, 16, 4, 4), self.dtype)
        G[:, :, 3, 3] = 1
        for j in range(16):
            local = np.zeros((B, 4, 4), self.dtype)
            local[:, :3, :3] = R[:, j]
            local[:, 3, 3] = 1
            p = self.parents[j]
            local[:, :3, 3] = J[:, j] - (J[:, p] if p >= 0 else 0)
            G[:, j] = local if p < 0 else G[:, p] @ local
        A = G.copy()
        A[:, :, :3, 3] -= np.einsum("bjmn,bjn->bjm", G[:, :, :3, :3], J)
        T = np.einsum("vj,bjmn->bvmn", self.W, A)
        v = np.einsum("bvmn,bvn->bvm", T[:, :, :3, :3], vp) + T[:, :, :3, 3]
        joints = np.concatenate([G[:, :, :3, 3], v[:, self.tips]], axis=1)[:, KP]
        return v, joints


def torch_mano(torch, m, dtype=None):
    """manotorch's forward formula in torch ops, in float64 (default) or the given torch dtype."""
    dtype = dtype or torch.float64
    V, S = m.v_template.shape[0], m.num_shape
    vt = torch.from_numpy(m.v_template).to(dtype)
    sd = torch.from_numpy(m.shapedirs.reshape(V, 3, S).copy()).to(dtype)
    pd = torch.from_numpy(m.posedirs.copy()).to(dtype)
    Jr = torch.from_numpy(m.J_regressor.copy()).to(dtype)
    W = torch.from_numpy(m.weights.copy()).to(dtype)
    parents, tips = m.parents, m.tip_vertex_ids

    def rod(r):
        theta = r.norm(dim=-1, keepdim=True).clamp_min(1e-12)
        k = r / theta
        zero = torch.zeros_like(k[..., 0])
        K = torch.stack([zero, -k[..., 2], k[..., 1], k[..., 2], zero, -k[..., 0], -k[..., 1], k[..., 0], zero],
                        -1).reshape(r.shape[:-1] + (3, 3))
        s, c = torch.sin(theta)[..., None], torch.cos(theta)[..., None]
        return torch.eye(3, dtype=r.dtype) + s * K + (1 - c) * (K @ K)

    def forward(pose, betas):
        B = pose.shape[0]
        vs = vt[None] + torch.einsum("vcs,bs->bvc", sd, betas)
        J = torch.einsum("jv,bvc->bjc", Jr, vs)
        R = rod(pose.reshape(B, 16, 3))
        feat = (R[:, 1:] - torch.eye(3, dtype=pose.dtype)).reshape(B, 135)
        vp = vs + (feat @ pd.T).reshape(B, -1, 3)
        Gs = []
        for j in range(16):
            p = parents[j]
            t = J[:, j] - (J[:, p] if p >= 0 else 0)
            top = torch.cat([R[:, j], t[:, :, None]], dim=2)
            local = torch.cat([top, torch.tensor([0, 0, 0, 1.0], dtype=pose.dtype).expand(B, 1, 4)], dim=1)
            Gs.append(local if p < 0 else Gs[p] @ local)
        G = torch.stack(Gs, 1)
        tr = G[:, :, :3, 3] - torch.einsum("bjmn,bjn->bjm", G[:, :, :3, :3], J)
        A = torch.cat([torch.cat([G[:, :, :3, :3], tr[..., None]], -1), G[:, :, 3:]], -2)
        T = torch.einsum("vj,bjmn->bvmn", W, A)
        v = torch.einsum("bvmn,bvn->bvm", T[:, :, :3, :3], vp) + T[:, :, :3, 3]
        joints = torch.cat([G[:, :, :3, 3], v[:, tips]], dim=1)[:, KP]
        return v, joints
    return forward


def best(f, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", default="open")
    ap.add_argument("--repeat", type=int, default=20)
    a = ap.parse_args()
    m = hand.load_model(a.model)
    layer = hand.HandLayer(m, threads=1)
    rng = np.random.default_rng(0)
    print(f"model {m.name}: {m.num_vertices} vertices, {m.num_shape} betas; oakink {oakink.__version__}")
    print("| what | batch | dtype | oakink us/hand | peer us/hand | ratio |\n|---|---|---|---|---|---|")
    for B in (1, 1024):
        for dt in (np.float64, np.float32):
            pose = rng.normal(0, 0.3, (B, 48)).astype(dt)
            betas = rng.normal(0, 1, (B, m.num_shape)).astype(dt)
            peer = NumpyMano(m, dt)
            ref = layer(pose, betas)
            err = np.abs(peer(pose, betas)[0] - ref.verts).max()
            assert err < (1e-9 if dt == np.float64 else 1e-4), err
            to = best(lambda: layer(pose, betas), a.repeat) / B * 1e6
            tp = best(lambda: peer(pose, betas), a.repeat) / B * 1e6
            print(f"| forward vs numpy (max diff {err:.1e} m) | {B} | {np.dtype(dt).name} | {to:.1f} | {tp:.1f} | "
                  f"{tp / to:.1f}x |")
    try:
        import torch
    except ImportError:
        print("torch not installed: forward+backward skipped")
        return
    import oakink.torch as otorch
    torch.set_num_threads(1)
    mano = otorch.ManoLayer(m, threads=1)
    peer = torch_mano(torch, m)
    for B in (1, 256):
        pose = (0.3 * torch.randn(B, 48, dtype=torch.float64)).requires_grad_()
        betas = torch.randn(B, m.num_shape, dtype=torch.float64).requires_grad_()
        v_ref = mano(pose, betas).verts
        err = (peer(pose, betas)[0] - v_ref).abs().max().item()
        assert err < 1e-9, err

        def ours():
            o = mano(pose, betas)
            (o.verts.sum() + o.joints.sum()).backward()

        def theirs():
            v, j = peer(pose, betas)
            (v.sum() + j.sum()).backward()
        to = best(ours, a.repeat) / B * 1e6
        tp = best(theirs, a.repeat) / B * 1e6
        print(f"| forward+backward vs torch ops (max diff {err:.1e} m) | {B} | float64 | {to:.1f} | {tp:.1f} | "
              f"{tp / to:.1f}x |")


if __name__ == "__main__":
    main()
