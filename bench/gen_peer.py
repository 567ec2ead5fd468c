#!/usr/bin/env python3
"""The Python peer of bench_gen: one grasp sampled at batch 1 the way a PyTorch user runs
GrabNet's inference (GN grabnet/tests/grab_new_objects.py), on one CPU thread, timed here:

  BPS      torch.cdist from the 4,096 basis points to the object's points, min per basis point
  Coarse   z ~ N(0, I), CoarseNet.decode, 6D -> rotation matrices (Gram-Schmidt, GN crot2rotmat)
  hand     linear blend skinning as smplx's MANO layer does it (pose blend shapes over the 15
           finger rotations, the 16-joint chain, dense skinning weights), V vertices
  h2o      torch.cdist from the hand's vertices to the object's points, min per vertex
  Refine   3 RefineNet iterations, the hand and h2o recomputed before iterations 2 and 3

The networks are the independent PyTorch code of tests/gen/make_reference_nets.py (random
weights: the cost does not depend on their values); the hand's arrays are random of the open
hand's sizes (V given, 16 joints, MANO's parents), for the same reason.

Usage: gen_peer.py V N_POINTS REPEATS  -> prints one JSON line {"median_ms": ..., ...}
"""
import json
import os
import sys
import time

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'tests', 'gen'))
from make_reference_nets import CoarseNet, RefineNet, crot2rotmat  # noqa: E402

PARENTS = [-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 0, 10, 11, 0, 13, 14]


class Lbs:
    def __init__(self, V, gen):
        self.v_template = 0.1 * torch.rand(V, 3, generator=gen)
        self.posedirs = 1e-3 * torch.randn(15 * 9, V * 3, generator=gen)
        w = torch.rand(V, 16, generator=gen)
        self.weights = w / w.sum(1, keepdim=True)
        self.J = 0.1 * torch.rand(16, 3, generator=gen)

    def __call__(self, R, transl):  # R: 16 x 3 x 3
        eye = torch.eye(3)
        pose_feature = (R[1:] - eye).reshape(1, -1)
        v = self.v_template + (pose_feature @ self.posedirs).reshape(-1, 3)
        rel = self.J.clone()
        rel[1:] = self.J[1:] - self.J[PARENTS[1:]]
        T = [None] * 16
        for j in range(16):
            A = torch.eye(4)
            A[:3, :3] = R[j]
            A[:3, 3] = rel[j]
            T[j] = A if j == 0 else T[PARENTS[j]] @ A
        T = torch.stack(T)
        posed_J = T[:, :3, 3]
        T = T.clone()
        T[:, :3, 3] = posed_J - torch.einsum('jab,jb->ja', T[:, :3, :3], self.J)
        M = torch.einsum('vj,jab->vab', self.weights, T)
        verts = torch.einsum('vab,vb->va', M[:, :3, :3], v) + M[:, :3, 3]
        return verts + transl.reshape(1, 3)


def main(V, N, repeats):
    torch.set_num_threads(1)
    torch.manual_seed(0)
    gen = torch.Generator().manual_seed(1)
    coarse, refine = CoarseNet().eval(), RefineNet(n_verts=V).eval()
    hand = Lbs(V, gen)
    basis = 0.15 * torch.rand(4096, 3, generator=gen)
    points = 0.05 * torch.randn(N, 3, generator=gen)
    times, parts = [], {'bps': 0.0, 'coarse': 0.0, 'refine': 0.0}
    with torch.no_grad():
        for r in range(repeats + 3):
            t0 = time.perf_counter()
            bps = torch.cdist(basis, points).min(dim=1).values.reshape(1, -1)
            t1 = time.perf_counter()
            z = torch.randn(1, 16)
            pose, transl = coarse.decode(z, bps)
            t2 = time.perf_counter()
            for it in range(3):
                R = crot2rotmat(pose).reshape(16, 3, 3)
                verts = hand(R, transl)
                h2o = torch.cdist(verts, points).min(dim=1).values.reshape(1, -1)
                pose, transl = refine.iterate(h2o, None, pose, transl)
            R = crot2rotmat(pose).reshape(16, 3, 3)
            verts = hand(R, transl)
            t3 = time.perf_counter()
            if r >= 3:  # warm-up runs left out
                times.append(t3 - t0)
                parts['bps'] += t1 - t0
                parts['coarse'] += t2 - t1
                parts['refine'] += t3 - t2
    times.sort()
    print(json.dumps({'median_ms': 1e3 * times[len(times) // 2], 'min_ms': 1e3 * times[0],
                      'bps_ms': 1e3 * parts['bps'] / repeats, 'coarse_ms': 1e3 * parts['coarse'] / repeats,
                      'refine_ms': 1e3 * parts['refine'] / repeats, 'repeats': repeats,
                      'torch': torch.__version__, 'threads': torch.get_num_threads()}))


if __name__ == '__main__':
    main(int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]))
