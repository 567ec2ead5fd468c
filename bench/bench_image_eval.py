#!/usr/bin/env python3
"""The HMR evaluator on an SP0-sized test set (77,000 samples by default), against a numpy / scipy
evaluator of the same formulas in the same run (issue 14: "77,000 samples scored in under 10 s").

  bench_image_eval.py DIR [--samples 77000] [--oakink build/oakink] [--peer-samples 5000]

DIR is made once (about 3 GB for 77,000 samples): anno/{cam_intr,hand_j,hand_v}/<stem>.pkl as
the release's numpy pickles (778 vertices), anno/split/split0/seq_test.json, and pred.npz with
joints and vertices a few mm off the truth. Then it times
  - `oakink bench hmr --data DIR --split SP0 --pred DIR/pred.npz --json` (wall time, the whole
    command: reading the split, 3 pickles per sample, the .npz, scoring),
  - the peer: the same reading with Python's pickle (as oikit's loader) and the OakInk-HMR
    formulas in numpy / scipy (tests/image/reference_metrics.py: MPJPE, PA-MPJPE with
    scipy.linalg.orthogonal_procrustes per sample, MPVPE, PA-MPVPE, the AUC), on the first
    --peer-samples samples, scaled to the whole set (its cost is linear in the samples),
and checks that both give the same numbers on those samples.
"""
import argparse
import json
import os
import pickle
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "image"))
import reference_metrics  # noqa: E402


def stem(i):
    seq = "B%05d_0002_%04d" % (i // 80, 1 + (i // 80) % 12)
    return "%s__2026-12-24-00-00-00__0__%d__%d" % (seq, i % 80, i % 4), [seq + "/2026-12-24-00-00-00", 0, i % 80, i % 4]


def make(dir_, n):
    if os.path.exists(os.path.join(dir_, "pred.npz")):
        return
    rng = np.random.default_rng(7)
    for sub in ("cam_intr", "hand_j", "hand_v"):
        os.makedirs(os.path.join(dir_, "anno", sub), exist_ok=True)
    os.makedirs(os.path.join(dir_, "anno", "split", "split0"), exist_ok=True)
    K = np.array([[615.0, 0, 424], [0, 615, 240], [0, 0, 1]])
    base_v = rng.normal(0, 0.03, (778, 3))
    pj, pv, keys = np.empty((n, 21, 3)), np.empty((n, 778, 3)), []
    t0 = time.perf_counter()
    for i in range(n):
        s, key = stem(i)
        keys.append(key)
        centre = np.array([rng.normal(0, 0.05), rng.normal(0, 0.05), 0.6 + rng.normal(0, 0.05)])
        v = base_v + centre + rng.normal(0, 0.002, (778, 3))
        j = v[::37][:21].copy()
        for sub, a in (("cam_intr", K), ("hand_j", j), ("hand_v", v)):
            with open(os.path.join(dir_, "anno", sub, s + ".pkl"), "wb") as f:
                pickle.dump(a, f, protocol=3)
        pj[i] = j + rng.normal(0, 0.006, (21, 3))
        pv[i] = v + rng.normal(0, 0.006, (778, 3))
        if i % 10000 == 0:
            print("made %d / %d samples (%.0f s)" % (i, n, time.perf_counter() - t0), flush=True)
    with open(os.path.join(dir_, "anno", "split", "split0", "seq_test.json"), "w") as f:
        json.dump(keys, f)
    with open(os.path.join(dir_, "anno", "split", "split0", "seq_train.json"), "w") as f:
        json.dump([], f)
    np.savez(os.path.join(dir_, "pred.npz"), joints=pj, verts=pv)


def peer(dir_, m):
    """oikit-style loading (pickle per file) and the reference formulas, on the first m samples."""
    pred = np.load(os.path.join(dir_, "pred.npz"))
    pj, pv = pred["joints"][:m], pred["verts"][:m]
    samples = []
    t0 = time.perf_counter()
    for i in range(m):
        s, _ = stem(i)
        load = lambda sub: pickle.load(open(os.path.join(dir_, "anno", sub, s + ".pkl"), "rb"))  # noqa: E731
        K, j, v = load("cam_intr"), load("hand_j"), load("hand_v")
        uv = (K @ j.T).T
        uv = uv[:, :2] / (uv[:, 2:] + 1e-6)
        vis = (j[:, 2] > 0) & (uv[:, 0] >= 0) & (uv[:, 0] < 848) & (uv[:, 1] >= 0) & (uv[:, 1] < 480)
        samples.append({"key": s, "pred_joints": pj[i], "gt_joints": j, "pred_verts": pv[i], "gt_verts": v,
                        "visible": vis})
    pjs = np.stack([x["pred_joints"] for x in samples])
    gjs = np.stack([x["gt_joints"] for x in samples])
    d = np.linalg.norm(pjs - gjs, axis=2)
    mpjpe = d.mean(1).mean()
    pa = np.mean([np.linalg.norm(reference_metrics.align_w_scale(x["gt_joints"], x["pred_joints"].copy()) - x["gt_joints"],
                                 axis=1).mean() for x in samples])
    mpvpe = np.mean([np.linalg.norm(x["pred_verts"] - x["gt_verts"], axis=1).mean() for x in samples])
    pav = np.mean([np.linalg.norm(reference_metrics.align_w_scale(x["gt_verts"], x["pred_verts"].copy()) - x["gt_verts"],
                                  axis=1).mean() for x in samples])
    auc, _ = reference_metrics.auc(d, np.stack([x["visible"] for x in samples]), 20)
    return time.perf_counter() - t0, {"mpjpe_mm": 1000 * mpjpe, "pa_mpjpe_mm": 1000 * pa, "mpvpe_mm": 1000 * mpvpe,
                                      "pa_mpvpe_mm": 1000 * pav, "auc": auc}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--samples", type=int, default=77000)
    ap.add_argument("--peer-samples", type=int, default=5000)
    ap.add_argument("--oakink", default="build/oakink")
    a = ap.parse_args()
    make(a.dir, a.samples)
    # The peer's sample count in a split of its own, so both score the same samples for the check.
    m = min(a.peer_samples, a.samples)
    sub = os.path.join(a.dir, "peer")
    if not os.path.exists(os.path.join(sub, "anno")):
        os.makedirs(os.path.join(sub, "anno", "split", "split0"))
        for d in ("cam_intr", "hand_j", "hand_v"):
            os.symlink(os.path.join(os.path.abspath(a.dir), "anno", d), os.path.join(sub, "anno", d))
        keys = json.load(open(os.path.join(a.dir, "anno", "split", "split0", "seq_test.json")))[:m]
        json.dump(keys, open(os.path.join(sub, "anno", "split", "split0", "seq_test.json"), "w"))
        json.dump([], open(os.path.join(sub, "anno", "split", "split0", "seq_train.json"), "w"))
        z = np.load(os.path.join(a.dir, "pred.npz"))
        np.savez(os.path.join(sub, "pred.npz"), joints=z["joints"][:m], verts=z["verts"][:m])
    cmd = [a.oakink, "bench", "hmr", "--data", a.dir, "--split", "SP0", "--pred", os.path.join(a.dir, "pred.npz"),
           "--json", "--no-progress"]
    t0 = time.perf_counter()
    ours = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    t_ours = time.perf_counter() - t0
    small = json.loads(subprocess.run([a.oakink, "bench", "hmr", "--data", sub, "--split", "SP0", "--pred",
                                       os.path.join(sub, "pred.npz"), "--json", "--no-progress"],
                                      check=True, capture_output=True, text=True).stdout)
    t_peer, ref = peer(a.dir, m)
    t_peer_all = t_peer * a.samples / m
    for k, v in ref.items():
        if abs(small[k] - v) > 1e-6 * max(1.0, abs(v)):
            sys.exit("mismatch on %s: oakink %.9f, numpy %.9f" % (k, small[k], v))
    print("oakink bench hmr: %d samples in %.2f s (%.0f samples/s): MPJPE %.3f mm, PA %.3f, MPVPE %.3f, AUC %.4f"
          % (a.samples, t_ours, a.samples / t_ours, ours["mpjpe_mm"], ours["pa_mpjpe_mm"], ours["mpvpe_mm"], ours["auc"]))
    print("numpy/scipy peer: %d samples in %.2f s -> %.1f s for %d (the same numbers on those %d to 1e-6)"
          % (m, t_peer, t_peer_all, a.samples, m))
    print("ratio: %.1fx" % (t_peer_all / t_ours))


if __name__ == "__main__":
    main()
