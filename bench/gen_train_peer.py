#!/usr/bin/env python3
"""The Python peer of `bench_gen --train`: one training step of CoarseNet and one of RefineNet
(GrabNet's loop, GN grabnet/train/trainer.py: both networks on the same batch, each with its
own Adam) in PyTorch on one CPU thread, at the sizes the C++ trainer runs:

  CoarseNet  encode, z = mu + std eps, decode, 6D -> rotations, skinning, the losses of
             GENERATION.md section 2 (KL, h2o with w2, o2h with the band weights, vertex and
             edge L1; distances by torch.cdist, signs by the hand's vertex normals), backward,
             Adam
  RefineNet  the ground truth perturbed (OGG PoseDisturber), 3 iterations with the hand and
             h2o recomputed (with gradient) before iterations 2 and 3, h2o / vertex / edge
             losses, backward, Adam
Nearest neighbours: torch.cdist + argmin without gradient, then the distances to those
neighbours with gradient (what GrabNet's chamfer extension or pytorch3d's knn give).

Networks: tests/gen/make_reference_nets.py (the independent PyTorch code); the losses follow
tests/gen/make_reference_losses.py; the hand: smplx-style skinning of random arrays of the open
hand's sizes with its real face count (cost does not depend on the values).

Usage: gen_train_peer.py V F N B STEPS [cdist|kdtree]  -> one JSON line {"median_step_s": ...}
(kdtree: scipy's cKDTree per sample for the neighbours, the fastest CPU way in Python)
"""
import json
import os
import sys
import time

import numpy as np
import torch
from torch.nn import functional as F

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, '..', 'tests', 'gen'))
sys.path.insert(0, HERE)
from make_reference_nets import CoarseNet, RefineNet, crot2rotmat  # noqa: E402
from gen_peer import BatchLbs  # noqa: E402


def rodrigues(aa):  # (n, 3) -> (n, 3, 3), torch
    th = aa.norm(dim=1, keepdim=True).clamp_min(1e-8)
    k = aa / th
    K = torch.zeros(aa.shape[0], 3, 3)
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 0] = -k[:, 2], k[:, 1], k[:, 2]
    K[:, 1, 2], K[:, 2, 0], K[:, 2, 1] = -k[:, 0], -k[:, 1], k[:, 0]
    s, c = th.sin()[:, :, None], th.cos()[:, :, None]
    return torch.eye(3)[None] + s * K + (1 - c) * K @ K


def vertex_normals(verts, faces):
    vn = torch.zeros_like(verts)
    v0, v1, v2 = verts[:, faces[:, 0]], verts[:, faces[:, 1]], verts[:, faces[:, 2]]
    vn = vn.index_add(1, faces[:, 1], torch.cross(v2 - v1, v0 - v1, dim=2))
    vn = vn.index_add(1, faces[:, 2], torch.cross(v0 - v2, v1 - v2, dim=2))
    vn = vn.index_add(1, faces[:, 0], torch.cross(v1 - v0, v2 - v0, dim=2))
    return F.normalize(vn, eps=1e-6, dim=2)


KNN = 'cdist'  # or 'kdtree' (scipy's cKDTree per sample), set from the command line


def nearest(a, b):  # index into b of each point of a's nearest neighbour, (B, Pa); no gradient
    with torch.no_grad():
        if KNN == 'kdtree':
            from scipy.spatial import cKDTree
            return torch.from_numpy(np.stack([cKDTree(b[i].numpy()).query(a[i].numpy())[1]
                                              for i in range(a.shape[0])])).long()
        return torch.cdist(a, b).argmin(2)


def distances(hand, obj, normals):  # h2o (B, V) unsigned, o2h (B, N) signed by the hand normals
    # The nearest neighbours without gradient (what a chamfer / knn extension returns), then the
    # distances to them with gradient: the cheap and usual way.
    ih, io = nearest(hand, obj), nearest(obj, hand)
    h2o = (hand - obj.gather(1, ih[:, :, None].expand(-1, -1, 3))).norm(dim=2)
    near = hand.gather(1, io[:, :, None].expand(-1, -1, 3))
    nn = normals.gather(1, io[:, :, None].expand(-1, -1, 3))
    y2x = obj - near
    return h2o, y2x.norm(dim=2) * (y2x * nn).sum(2).sign()


def h2o_only(hand, obj):
    ih = nearest(hand, obj)
    return (hand - obj.gather(1, ih[:, :, None].expand(-1, -1, 3))).norm(dim=2)


def main(V, Fc, N, B, steps):
    torch.set_num_threads(1)
    torch.manual_seed(0)
    gen = torch.Generator().manual_seed(1)
    coarse, refine = CoarseNet().train(), RefineNet(n_verts=V).train()
    ac = torch.optim.Adam(coarse.parameters(), lr=5e-4)
    ar = torch.optim.Adam(refine.parameters(), lr=5e-4)
    hand = BatchLbs(V, gen)
    faces = torch.randint(0, V, (Fc, 3), generator=gen)
    edges = torch.randint(0, V, (V + Fc, 2), generator=gen)
    w = torch.rand(V, generator=gen)
    w2 = w.pow(1 / 2.5)
    bps = 0.15 * torch.rand(B, 4096, generator=gen)
    obj = 0.05 * torch.randn(B, N, 3, generator=gen)
    aa_gt = 0.3 * torch.randn(B, 16, 3, generator=gen)
    R_gt = rodrigues(aa_gt.reshape(-1, 3)).reshape(B, 16, 3, 3)
    t_gt = 0.05 * torch.randn(B, 3, generator=gen)
    with torch.no_grad():
        v_gt = hand(R_gt, t_gt)
        h2o_gt, o2h_gt = distances(v_gt, obj, vertex_normals(v_gt, faces))
    k = 0.005

    def common(v):
        n = vertex_normals(v, faces)
        h2o, o2h = distances(v, obj, n)
        e = v[:, edges[:, 0]] - v[:, edges[:, 1]]
        e_gt = v_gt[:, edges[:, 0]] - v_gt[:, edges[:, 1]]
        return h2o, o2h, (e - e_gt).abs().mean()

    times = []
    for s in range(steps + 2):
        t0 = time.perf_counter()
        # CoarseNet
        mu, std = coarse.encode(bps, R_gt[:, 0].reshape(B, 9), t_gt)
        z = mu + std * torch.randn_like(std)
        pose, tr = coarse.decode(z, bps)
        v = hand(crot2rotmat(pose).reshape(B, 16, 3, 3), tr)
        h2o, o2h, edge = common(v)
        wd = torch.where((o2h_gt < 0.01) & (o2h_gt > -0.005), 1.0, 0.1)
        wd = torch.where(o2h < 0, 1.5, wd)
        kl = (-torch.log(std) + (std ** 2 + mu ** 2) / 2 - 0.5).sum(1).mean()
        loss = k * kl + (1 - k) * (35 * ((h2o - h2o_gt).abs() * w2).mean() + 30 * ((o2h - o2h_gt).abs() * wd).mean()
                                   + 35 * ((v - v_gt).abs() * w[None, :, None]).mean() + 30 * edge)
        ac.zero_grad()
        loss.backward()
        ac.step()
        # RefineNet
        with torch.no_grad():
            aa = aa_gt + 0.2 * torch.randn_like(aa_gt)
            tr = t_gt + 0.02 * torch.randn_like(t_gt)
            R0 = rodrigues(aa.reshape(-1, 3)).reshape(B, 16, 3, 3)
            p6 = R0[..., :2].reshape(B, 96)
            h2o = h2o_only(hand(R0, tr), obj)
        for it in range(3):
            if it > 0:
                h2o = h2o_only(hand(crot2rotmat(p6).reshape(B, 16, 3, 3), tr), obj)
            p6, tr = refine.iterate(h2o, None, p6, tr)
        v = hand(crot2rotmat(p6).reshape(B, 16, 3, 3), tr)
        h2o, _, edge = common(v)
        loss = (1 - k) * (35 * ((h2o - h2o_gt).abs() * w2).mean() + 35 * ((v - v_gt).abs() * w2[None, :, None]).mean()
                          + 30 * edge)
        ar.zero_grad()
        loss.backward()
        ar.step()
        if s >= 2:
            times.append(time.perf_counter() - t0)
    times.sort()
    print(json.dumps({'median_step_s': times[len(times) // 2], 'steps': steps, 'batch': B, 'knn': KNN,
                      'torch': torch.__version__}))


if __name__ == '__main__':
    if len(sys.argv) > 6:
        KNN = sys.argv[6]
    main(*(int(a) for a in sys.argv[1:6]))
