#!/usr/bin/env python3
"""Independent numpy / scipy implementation of the image benchmarks' metrics, for
tests/image/test_metrics.cpp: the OakInk-HMR evaluator's formulas (FreiHAND's align_w_scale with
scipy.linalg.orthogonal_procrustes, Hand3DPCK over np.linspace(0, 0.05, 20) with np.trapz), the
DexYCB convention (root = joint 0, 100 steps) and MPCPE.
  reference_metrics.py IN.json OUT.json
IN: {"samples": [{"key", "pred_joints" 21x3, "gt_joints", "pred_verts" Vx3 | null, "gt_verts",
     "visible" [21 bools], "category", "pred_corners" 8x3, "gt_corners"}]}"""
import json
import sys

import numpy as np
from scipy.linalg import orthogonal_procrustes


def align_w_scale(mtx1, mtx2):
    t1, t2 = mtx1.mean(0), mtx2.mean(0)
    a, b = mtx1 - t1, mtx2 - t2
    s1 = np.linalg.norm(a) + 1e-8
    a /= s1
    s2 = np.linalg.norm(b) + 1e-8
    b /= s2
    R, s = orthogonal_procrustes(a, b)
    return np.dot(b, R.T) * s * s1 + t1


def auc(dist, visible, steps):
    """dist (N, 21), visible (N, 21) bool: per joint PCK over its visible samples, trapz / span."""
    t = np.linspace(0, 0.05, steps)
    aucs, curves = [], []
    for j in range(21):
        d = dist[visible[:, j], j]
        if len(d) == 0:
            continue
        pck = np.array([(d <= x).mean() for x in t])
        curves.append(pck)
        aucs.append(np.trapz(pck, t) / np.trapz(np.ones_like(t), t))
    return float(np.mean(aucs)), np.mean(curves, axis=0).tolist()


def main():
    data = json.load(open(sys.argv[1]))["samples"]
    P = np.array([s["pred_joints"] for s in data])
    G = np.array([s["gt_joints"] for s in data])
    vis = np.array([s["visible"] for s in data], dtype=bool)
    dist = np.linalg.norm(P - G, axis=2)
    pa = np.array([align_w_scale(g, p) for p, g in zip(P, G)])
    dpa = np.linalg.norm(pa - G, axis=2)
    out = {"oakink": {}, "dexycb": {}, "hope": {}}
    o = out["oakink"]
    o["mpjpe_mm"] = 1000 * dist.mean(1).mean()
    o["pa_mpjpe_mm"] = 1000 * dpa.mean(1).mean()
    o["auc"], o["pck"] = auc(dist, vis, 20)
    with_v = [s for s in data if s["pred_verts"] is not None]
    if with_v:
        dv = [np.linalg.norm(np.array(s["pred_verts"]) - np.array(s["gt_verts"]), axis=1).mean() for s in with_v]
        dpv = [np.linalg.norm(align_w_scale(np.array(s["gt_verts"]), np.array(s["pred_verts"])) - np.array(s["gt_verts"]),
                              axis=1).mean() for s in with_v]
        o["mpvpe_mm"] = 1000 * float(np.mean(dv))
        o["pa_mpvpe_mm"] = 1000 * float(np.mean(dpv))
    d = out["dexycb"]
    allvis = np.ones_like(vis)
    d["mpjpe_mm"] = o["mpjpe_mm"]
    d["pa_mpjpe_mm"] = o["pa_mpjpe_mm"]
    drr = np.linalg.norm((P - P[:, :1]) - (G - G[:, :1]), axis=2)
    d["rr_mpjpe_mm"] = 1000 * drr.mean(1).mean()
    d["auc"], _ = auc(dist, allvis, 100)
    d["auc_rr"], _ = auc(drr, allvis, 100)
    d["auc_pa"], _ = auc(dpa, allvis, 100)
    h = out["hope"]
    C = np.array([s["pred_corners"] for s in data])
    CG = np.array([s["gt_corners"] for s in data])
    dc = np.linalg.norm(C - CG, axis=2).mean(1)
    h["mpjpe_mm"] = o["mpjpe_mm"]
    h["mpcpe_mm"] = 1000 * dc.mean()
    cats = sorted(set(s["category"] for s in data))
    h["per_category"] = {}
    for c in cats:
        m = np.array([s["category"] == c for s in data])
        h["per_category"][c] = {"samples": int(m.sum()), "mpjpe_mm": 1000 * dist[m].mean(1).mean(),
                                "mpcpe_mm": 1000 * dc[m].mean()}
    json.dump(out, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
