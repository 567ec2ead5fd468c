#!/usr/bin/env python3
"""Grasp metrics through Python against the same metrics through the program, for 100 grasps
on one object (docs/benchmarks.md): oakink.metrics.GraspEvaluator (object preparation + the
100 hands, all cores) vs `oakink metrics grasp --object OBJ --params P.json --json` (one run of
the program: start, model, object preparation, the 100 hands). Same grasps, same options;
the results are compared first.
  PYTHONPATH=build/python /usr/bin/python3 bench/bench_python_metrics.py --exe build/oakink [--grasps 100]
"""
import argparse
import json
import os
import subprocess
import tempfile
import time

import numpy as np

from oakink import geom, hand, metrics


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--exe", default="build/oakink")
    ap.add_argument("--grasps", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    # A 6 cm box and hands around it (some through it, some touching, some away).
    s = 0.06
    V = np.array([[s * (i & 1), s * ((i >> 1) & 1), s * ((i >> 2) & 1)] for i in range(8)], dtype=float) - s / 2
    F = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7],
                  [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]], dtype=np.int32)
    rng = np.random.default_rng(0)
    poses = rng.normal(0, 0.2, (a.grasps, 48))
    tsls = rng.normal(0, 0.03, (a.grasps, 3))
    layer = hand.HandLayer("open")
    with tempfile.TemporaryDirectory() as d:
        obj = os.path.join(d, "box.obj")
        geom.write_mesh(obj, V, F)
        params = os.path.join(d, "p.json")
        with open(params, "w") as f:
            json.dump([{"pose": p.tolist(), "shape": [0.0] * 10, "tsl": t.tolist()} for p, t in zip(poses, tsls)], f)
        cmd = [a.exe, "metrics", "grasp", "--object", obj, "--model", "open", "--params", params, "--json",
               "--gravity", "0,0,-9.8"]

        def python_run():
            ev = metrics.GraspEvaluator(V, F, simulate=True)
            return ev(layer(poses, tsl=tsls).verts, layer.model.faces)

        def cli_run():
            return json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
        m, ref = python_run(), cli_run()
        diff = max(abs(r["penetration_depth_cm"] - m["penetration_depth_cm"][i]) for i, r in enumerate(ref))
        tp = min(_time(python_run) for _ in range(a.repeat))
        tc = min(_time(cli_run) for _ in range(a.repeat))
    print(f"{a.grasps} grasps (simulation on): Python {tp:.2f} s, program {tc:.2f} s; Python / program = "
          f"{tp / tc:.3f} (max penetration difference {diff:.1e} cm)")


def _time(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


if __name__ == "__main__":
    main()
