#!/usr/bin/env python3
"""The hand layer against manotorch's forward pass, side by side in one process (issue 17).

manotorch itself is not installed (it is not in Debian); its forward formula is re-created in
torch ops (`torch_mano` of bench_python_hand.py: shape and pose blend shapes, the kinematic
chain as 4 x 4 products, skinning as an einsum over all 16 weights, the tips), run by Debian's
python3-torch on one thread. The model is MANO-sized and random: 778 vertices, 10 shape
components, dense posedirs, skinning weights on each vertex's bone and its parent (a third on a
quarter of them), written as a MANO-style pickle and loaded by oakink's reader.

oakink's side is the Python binding's raw forward pass (`_core.forward` / `_core.forward32`,
i.e. HandLayer::forward_many, one thread), which writes straight into numpy arrays; the peer's
outputs are checked against oakink's first. Times are the best of --repeat runs, per hand.
  PYTHONPATH=build/python /usr/bin/python3 bench/bench_manotorch.py [--repeat 20]
"""
import argparse
import os
import pickle
import sys
import tempfile
import time

for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_python_hand import best, torch_mano  # noqa: E402

from oakink import hand  # noqa: E402
from oakink import _oakink  # noqa: E402

PARENTS = [-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 0, 10, 11, 0, 13, 14]


def mano_sized_pickle(path, seed=1):
    rng = np.random.default_rng(seed)
    V = 778
    W = np.zeros((V, 16))
    for v in range(V):
        j = 1 + v % 15
        W[v, j] = rng.uniform(0.05, 1)
        W[v, PARENTS[j]] = rng.uniform(0.05, 1)
        if v % 4 == 0:
            W[v, (j + 1) % 16] += rng.uniform(0.05, 1)
    W /= W.sum(1, keepdims=True)
    Jr = np.zeros((16, V))
    for j in range(16):
        for k in range(20):
            Jr[j, (j * 47 + k * 13) % V] = 0.05
    d = dict(v_template=rng.uniform(-0.08, 0.08, (V, 3)), shapedirs=rng.uniform(-0.005, 0.005, (V, 3, 10)),
             posedirs=rng.uniform(-0.003, 0.003, (V, 3, 135)), J_regressor=Jr, weights=W,
             kintree_table=np.array([[4294967295 if p < 0 else p for p in PARENTS], list(range(16))], dtype=np.int64),
             f=(np.arange(1538)[:, None] + np.arange(3)[None]) % V, hands_components=rng.normal(size=(45, 45)),
             hands_mean=rng.normal(size=45) * 0.1)
    with open(path, "wb") as f:
        pickle.dump(d, f, protocol=2)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=20)
    a = ap.parse_args()
    import torch
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "MANO_RIGHT.pkl")
        mano_sized_pickle(path)
        m = hand.load_model(path)
    peers = {torch.float64: torch_mano(torch, m, torch.float64), torch.float32: torch_mano(torch, m, torch.float32)}
    core = _oakink.hand
    rng = np.random.default_rng(0)
    print(f"MANO-sized random model: {m.num_vertices} vertices, {m.num_shape} betas, dense posedirs; "
          f"torch {torch.__version__}, one thread each")
    print("| batch | dtype | oakink us/hand | manotorch formula us/hand | ratio | max vertex difference (m) |")
    print("|---|---|---|---|---|---|")
    for B in (1, 1024):
        for dt, tdt in ((np.float64, torch.float64), (np.float32, torch.float32)):
            pose = rng.normal(0, 0.3, (B, 48))
            betas = rng.normal(0, 1, (B, m.num_shape))
            tp, tb = torch.from_numpy(pose).to(tdt), torch.from_numpy(betas).to(tdt)
            if dt == np.float64:
                ours = lambda: core.forward(m, pose, betas, None, False, 1)  # noqa: E731
            else:
                ours = lambda: core.forward32(m, pose, betas, None, 1)  # noqa: E731
            with torch.no_grad():
                theirs = lambda: peers[tdt](tp, tb)  # noqa: E731
                err = float(np.abs(theirs()[0].double().numpy() - ours()[0]).max())
                assert err < (1e-9 if dt == np.float64 else 1e-5), err
                to = best(ours, a.repeat) / B * 1e6
                tt = best(theirs, a.repeat) / B * 1e6
            print(f"| {B} | {np.dtype(dt).name} | {to:.2f} | {tt:.1f} | {tt / to:.1f}x | {err:.1e} |", flush=True)


if __name__ == "__main__":
    main()
