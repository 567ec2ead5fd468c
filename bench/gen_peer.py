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

Usage: gen_peer.py V N_POINTS REPEATS [cdist|kdtree]  -> prints one JSON line {"median_ms": ..., ...}
(kdtree: scipy's cKDTree for the BPS and the distances, the fastest CPU way in Python)
"""
import json
import os
import sys
import time

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'tests', 'gen'))
from make_reference_nets import CoarseNet, RefineNet, crot2rotmat  # noqa: E402

PARENTS = [-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 0, 10, 11, 0, 13, 14]


class BatchLbs:
    def __init__(self, V, gen):
        self.v_template = 0.1 * torch.rand(V, 3, generator=gen)
        self.posedirs = 1e-3 * torch.randn(15 * 9, V * 3, generator=gen)
        w = torch.rand(V, 16, generator=gen)
        self.weights = w / w.sum(1, keepdim=True)
        self.J = 0.1 * torch.rand(16, 3, generator=gen)

    def __call__(self, R, transl):  # R: B x 16 x 3 x 3
        B = R.shape[0]
        pose_feature = (R[:, 1:] - torch.eye(3)).reshape(B, -1)
        v = self.v_template[None] + (pose_feature @ self.posedirs).reshape(B, -1, 3)
        rel = self.J.clone()
        rel[1:] = self.J[1:] - self.J[PARENTS[1:]]
        T = []
        for j in range(16):
            A = torch.cat([torch.cat([R[:, j], rel[j].expand(B, 3)[:, :, None]], 2),
                           torch.tensor([0., 0, 0, 1]).expand(B, 1, 4)], 1)
            T.append(A if j == 0 else T[PARENTS[j]] @ A)
        T = torch.stack(T, 1)  # B x 16 x 4 x 4
        t = T[:, :, :3, 3] - torch.einsum('bjac,jc->bja', T[:, :, :3, :3], self.J)
        M = torch.einsum('vj,bjac->bvac', self.weights, T[:, :, :3, :3])
        tv = torch.einsum('vj,bja->bva', self.weights, t)
        return torch.einsum('bvac,bvc->bva', M, v) + tv + transl[:, None]


def nearest_distance(a, b, knn):  # for each point of a, the distance to its nearest point of b
    if knn == 'kdtree':
        from scipy.spatial import cKDTree
        return torch.from_numpy(cKDTree(b.numpy()).query(a.numpy())[0]).float()
    return torch.cdist(a, b).min(dim=1).values


def main(V, N, repeats, knn='cdist'):
    torch.set_num_threads(1)
    torch.manual_seed(0)
    gen = torch.Generator().manual_seed(1)
    coarse, refine = CoarseNet().eval(), RefineNet(n_verts=V).eval()
    hand = BatchLbs(V, gen)
    basis = 0.15 * torch.rand(4096, 3, generator=gen)
    points = 0.05 * torch.randn(N, 3, generator=gen)
    times, parts = [], {'bps': 0.0, 'coarse': 0.0, 'refine': 0.0}
    with torch.no_grad():
        for r in range(repeats + 3):
            t0 = time.perf_counter()
            bps = nearest_distance(basis, points, knn).reshape(1, -1)
            t1 = time.perf_counter()
            z = torch.randn(1, 16)
            pose, transl = coarse.decode(z, bps)
            t2 = time.perf_counter()
            for it in range(3):
                verts = hand(crot2rotmat(pose).reshape(1, 16, 3, 3), transl)[0]
                h2o = nearest_distance(verts, points, knn).reshape(1, -1)
                pose, transl = refine.iterate(h2o, None, pose, transl)
            verts = hand(crot2rotmat(pose).reshape(1, 16, 3, 3), transl)[0]
            t3 = time.perf_counter()
            if r >= 3:  # warm-up runs left out
                times.append(t3 - t0)
                parts['bps'] += t1 - t0
                parts['coarse'] += t2 - t1
                parts['refine'] += t3 - t2
    times.sort()
    print(json.dumps({'median_ms': 1e3 * times[len(times) // 2], 'min_ms': 1e3 * times[0],
                      'bps_ms': 1e3 * parts['bps'] / repeats, 'coarse_ms': 1e3 * parts['coarse'] / repeats,
                      'refine_ms': 1e3 * parts['refine'] / repeats, 'repeats': repeats, 'knn': knn,
                      'torch': torch.__version__, 'threads': torch.get_num_threads()}))


if __name__ == '__main__':
    main(int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), *(sys.argv[4:5]))
