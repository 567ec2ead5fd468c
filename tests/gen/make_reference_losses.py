#!/usr/bin/env python3
"""Reference values of the GrabNet / OakInk training losses for tests/gen/test_losses.cpp.

Written here in PyTorch (float64) from the specification, independently of the C++ code:
GENERATION.md section 2 and the reference code it cites, GN = otaheri/GrabNet
grabnet/train/trainer.py#L319-392 (loss_cnet, loss_rnet) and grabnet/tools/train_tools.py
(point2point_signed), with the hand normals of pytorch3d's verts_normals_packed. Brute-force
nearest neighbours replace GN's chamfer_distance extension. The edges are the unique edges of
the faces (GN reads them from verts_per_edge.npy) and the contact weights are random numbers
in [0, 1] (GN reads rhand_weight.npy): both are inputs here.

The "hand" is a closed icosphere (162 vertices, radius 4 cm) with bumps, the prediction a
shrunk and jittered copy, the object points lie between 3 and 6 cm from the centre, so that
every o2h weight (0.1 outside the band, 1 inside, 1.5 where the prediction has the point
inside) occurs; their counts are saved too.

Usage: make_reference_losses.py OUT_DIR   (needs python3-torch; numpy comes with it).
Writes OUT_DIR/reference.npz.
"""
import sys

import numpy as np
import torch
from torch.nn import functional as F

B, N, LATENT = 3, 300, 16


def icosphere(subdivisions):
    t = (1 + 5 ** 0.5) / 2
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
             (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
             (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
             (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.array(v, float) / np.linalg.norm(v) for v in verts]
    for _ in range(subdivisions):
        mid = {}

        def midpoint(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                mid[key] = len(verts) - 1
            return mid[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = midpoint(a, b), midpoint(b, c), midpoint(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    return np.array(verts), np.array(faces, dtype=np.int64)


def vertex_normals(verts, faces):
    # pytorch3d Meshes.verts_normals_packed: per-corner cross products summed, then normalised.
    vn = torch.zeros_like(verts)
    v0, v1, v2 = verts[:, faces[:, 0]], verts[:, faces[:, 1]], verts[:, faces[:, 2]]
    vn.index_add_(1, faces[:, 1], torch.cross(v2 - v1, v0 - v1, dim=2))
    vn.index_add_(1, faces[:, 2], torch.cross(v0 - v2, v1 - v2, dim=2))
    vn.index_add_(1, faces[:, 0], torch.cross(v1 - v0, v2 - v0, dim=2))
    return F.normalize(vn, eps=1e-6, dim=2)


def point2point_signed(x, y, x_normals):
    # GN train_tools.py: x = hand (N, P1, 3), y = object (N, P2, 3) -> y2x_signed, x2y, yidx_near.
    Nb, P1, D = x.shape
    d = ((x[:, :, None, :] - y[:, None, :, :]) ** 2).sum(-1)
    xidx_near = d.argmin(2)
    yidx_near = d.argmin(1)
    x_near = y.gather(1, xidx_near.view(Nb, P1, 1).expand(Nb, P1, D))
    y_near = x.gather(1, yidx_near.view(Nb, -1, 1).expand(Nb, y.shape[1], D))
    x2y = x - x_near
    y2x = y - y_near
    y_nn = x_normals.gather(1, yidx_near.view(Nb, -1, 1).expand(Nb, y.shape[1], D))
    in_out = torch.bmm(y_nn.view(-1, 1, 3), y2x.view(-1, 3, 1)).view(Nb, -1).sign()
    return y2x.norm(dim=2) * in_out, x2y.norm(dim=2), yidx_near


def edges_for(x, vpe):
    return x[:, vpe[:, 0]] - x[:, vpe[:, 1]]


def main():
    out = sys.argv[1]
    torch.manual_seed(12)
    rng = np.random.default_rng(12)
    unit, faces_np = icosphere(2)  # 162 vertices, 320 faces
    V = len(unit)
    faces = torch.from_numpy(faces_np)
    edges_np = np.array(sorted({(min(a, b), max(a, b)) for f in faces_np for a, b in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))}))
    vpe = torch.from_numpy(edges_np)

    radius = 0.04 * (1 + 0.1 * rng.uniform(-1, 1, size=(B, V, 1)))
    gt = torch.from_numpy(unit[None] * radius)
    pred = gt * 0.92 + torch.from_numpy(rng.normal(0, 0.002, size=(B, V, 3)))
    dirs = rng.normal(size=(B, N, 3))
    dirs /= np.linalg.norm(dirs, axis=2, keepdims=True)
    obj = torch.from_numpy(dirs * rng.uniform(0.03, 0.06, size=(B, N, 1)))
    mu = torch.from_numpy(rng.normal(0, 0.7, size=(B, LATENT)))
    std = torch.from_numpy(rng.uniform(0.3, 1.8, size=(B, LATENT)))
    v_weights = torch.from_numpy(rng.uniform(0, 1, size=V))
    v_weights2 = torch.pow(v_weights, 1.0 / 2.5)

    kl_coef = 0.005
    o2h_signed, h2o, _ = point2point_signed(pred, obj, vertex_normals(pred, faces))
    o2h_signed_gt, h2o_gt, _ = point2point_signed(gt, obj, vertex_normals(gt, faces))

    # loss_cnet (GN trainer.py#L346-392)
    w_dist = (o2h_signed_gt < 0.01) * (o2h_signed_gt > -0.005)
    w_dist_neg = o2h_signed < 0.
    w = torch.ones([B, N], dtype=torch.float64)
    w[~w_dist] = .1
    w[w_dist_neg] = 1.5
    q_z = torch.distributions.normal.Normal(mu, std)
    p_z = torch.distributions.normal.Normal(torch.zeros_like(mu), torch.ones_like(std))
    c_kl = kl_coef * torch.mean(torch.sum(torch.distributions.kl.kl_divergence(q_z, p_z), dim=[1]))
    c_h2o = 35 * (1. - kl_coef) * torch.mean(torch.einsum('ij,j->ij', torch.abs(h2o.abs() - h2o_gt.abs()), v_weights2))
    c_o2h = 30 * (1. - kl_coef) * torch.mean(torch.einsum('ij,ij->ij', torch.abs(o2h_signed - o2h_signed_gt), w))
    c_vertex = 35 * (1. - kl_coef) * F.l1_loss(torch.einsum('ijk,j->ijk', gt, v_weights),
                                               torch.einsum('ijk,j->ijk', pred, v_weights))
    c_edge = 30 * (1. - kl_coef) * F.l1_loss(edges_for(pred, vpe), edges_for(gt, vpe))

    # loss_rnet (GN trainer.py#L319-344) with OakInk's weights (OGG refine_net.py#L244-251) and GN's.
    def rnet(a_v, a_e):
        r_h2o = 35 * (1. - kl_coef) * torch.mean(torch.einsum('ij,j->ij', torch.abs(h2o.abs() - h2o_gt.abs()), v_weights2))
        r_vertex = a_v * (1. - kl_coef) * F.l1_loss(torch.einsum('ijk,j->ijk', gt, v_weights2),
                                                    torch.einsum('ijk,j->ijk', pred, v_weights2))
        r_edge = a_e * (1. - kl_coef) * F.l1_loss(edges_for(pred, vpe), edges_for(gt, vpe))
        return r_h2o, r_vertex, r_edge

    o_h2o, o_vertex, o_edge = rnet(35, 30)
    g_h2o, g_vertex, g_edge = rnet(20, 10)

    arrays = dict(
        faces=faces_np.astype(np.int64), gt=gt.numpy(), pred=pred.numpy(), obj=obj.numpy(), mu=mu.numpy(),
        std=std.numpy(), weights=v_weights.numpy(), num_edges=np.array(len(edges_np)),
        count_far=np.array(float((~w_dist & ~w_dist_neg).sum())), count_band=np.array(float((w_dist & ~w_dist_neg).sum())),
        count_inside=np.array(float(w_dist_neg.sum())), count_inside_over_far=np.array(float((~w_dist & w_dist_neg).sum())))
    for name, t in dict(c_kl=c_kl, c_h2o=c_h2o, c_o2h=c_o2h, c_vertex=c_vertex, c_edge=c_edge, o_h2o=o_h2o,
                        o_vertex=o_vertex, o_edge=o_edge, g_vertex=g_vertex, g_edge=g_edge).items():
        arrays[name] = np.array(float(t))
    np.savez(out + "/reference.npz", **arrays)


if __name__ == "__main__":
    main()
