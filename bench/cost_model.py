#!/usr/bin/env python3
"""The cost model of build-repo's batch stages (issue 19, docs/build-repo.md "Scale").

Runs `oakink build-repo --full --until quality` on slices of the full size (fewer
categories, objects and grasps; the full network, samples and path), reads each stage's
seconds and counts from the repository's stage records, fits per stage

    ink   seconds = a0 * synthesis calls (objects x intents) + a1 * grasps asked for
    tink  seconds = b0 * training shapes (sum over categories of min(objects, 8): a DeepSDF
                    step draws at most 8 shapes) + b1 * transferred pairs

by least squares on the fit slices, checks it on the check slice, and predicts OakInk's scale
(1,800 objects in 32 categories, ~1,000 source grasps, 49,000 transfers) in CPU-hours and in
wall time on a 20-node x 32-core cluster, beside the reference's refinement alone
(230 s per pair, FACTS.md section 4: about 3,100 CPU-hours).

    /usr/bin/python3 bench/cost_model.py --oakink build/oakink --work /tmp/cost [--threads 2]
"""
import argparse
import json
import os
import sqlite3
import subprocess
import sys
import time

import numpy as np

CATEGORIES = ["mug", "knife", "cylinder bottle", "trigger sprayer", "hammer", "teapot"]
# (categories, objects per category, grasps per intent)
FIT = [(1, 3, 1), (1, 3, 3), (2, 5, 1), (2, 3, 2)]
CHECK = (3, 4, 2)
INTENT_CALLS = 4  # use, hold, lift-up, hand-out (with its receive)
GRASPS_PER_INTENT_SET = 5  # use, hold, lift-up, hand-out, receive


def stage_records(repo):
    db = sqlite3.connect(f"file:{os.path.join(repo, 'oakink.sqlite')}?mode=ro", uri=True)
    rows = db.execute("SELECT key, value FROM repository_info WHERE key LIKE 'build.stage.%'").fetchall()
    return {k[len("build.stage."):]: json.loads(v) for k, v in rows}


def run_slice(exe, work, cats, objs, grasps, threads):
    repo = os.path.join(work, f"slice-{cats}x{objs}x{grasps}")
    cmd = [exe, "build-repo", "--full", "--repo", repo, "--categories", ",".join(CATEGORIES[:cats]),
           "--objects", str(objs), "--grasps", str(grasps), "--threads", str(threads), "--until", "quality",
           "--no-progress"]
    t0 = time.time()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.time() - t0
    rec = stage_records(repo)
    ink, tink = rec["ink"], rec["tink"]
    row = {
        "slice": f"{cats} x {objs} x {grasps}",
        "wall_s": wall,
        "ink_s": ink["seconds"],
        "tink_s": tink["seconds"],
        "calls": cats * INTENT_CALLS,
        "grasps": cats * GRASPS_PER_INTENT_SET * grasps,
        "shapes": cats * min(objs, 8),
        "pairs": tink["counts"].get("pairs_transferred", 0) + tink["counts"].get("pairs_already_stored", 0),
    }
    print(f"  {row['slice']:>12}: ink {row['ink_s']:7.1f} s ({row['grasps']} grasps), "
          f"tink {row['tink_s']:7.1f} s ({row['shapes']} shapes, {row['pairs']} pairs), wall {wall:.1f} s", flush=True)
    return row


def fit(rows, y, xs):
    A = np.array([[r[x] for x in xs] for r in rows], float)
    b = np.array([r[y] for r in rows], float)
    coef, *_ = np.linalg.lstsq(A, b, rcond=None)
    return coef


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--oakink", default="build/oakink")
    ap.add_argument("--work", required=True)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--full-repo", help="a finished `build-repo --full` repository to check the model on as well")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    print(f"cost model: slices of --full (categories x objects x grasps), {a.threads} threads", flush=True)
    rows = [run_slice(a.oakink, a.work, *s, a.threads) for s in FIT]
    check = run_slice(a.oakink, a.work, *CHECK, a.threads)
    ink = fit(rows, "ink_s", ["calls", "grasps"])
    tink = fit(rows, "tink_s", ["shapes", "pairs"])
    print(f"ink  = {ink[0]:.2f} s x calls + {ink[1]:.2f} s x grasps")
    print(f"tink = {tink[0]:.2f} s x shapes + {tink[1]:.3f} s x pairs")

    def predict(r):
        return ink[0] * r["calls"] + ink[1] * r["grasps"], tink[0] * r["shapes"] + tink[1] * r["pairs"]

    checks = [check]
    if a.full_repo:
        rec = stage_records(a.full_repo)
        cats = len(rec["oak"]["params"].get("scans", [])) or None
        counts = rec["ink"]["counts"]
        full = {"slice": "the --full build", "ink_s": rec["ink"]["seconds"], "tink_s": rec["tink"]["seconds"]}
        opts = sqlite3.connect(f"file:{os.path.join(a.full_repo, 'oakink.sqlite')}?mode=ro", uri=True).execute(
            "SELECT value FROM repository_info WHERE key = 'build.options'").fetchone()
        o = json.loads(opts[0])
        n = len(o["categories"])
        full.update(calls=n * INTENT_CALLS, grasps=n * GRASPS_PER_INTENT_SET * o["grasps_per_intent"],
                    shapes=n * min(o["objects_per_category"], 8),
                    pairs=rec["tink"]["counts"].get("pairs_transferred", 0) + rec["tink"]["counts"].get("pairs_already_stored", 0))
        checks.append(full)
    for c in checks:
        pi, pt = predict(c)
        print(f"check {c['slice']}: ink {c['ink_s']:.1f} s measured, {pi:.1f} s predicted ({100 * (pi / c['ink_s'] - 1):+.0f}%); "
              f"tink {c['tink_s']:.1f} s measured, {pt:.1f} s predicted ({100 * (pt / c['tink_s'] - 1):+.0f}%)")

    # OakInk's scale: 32 categories, 1,800 objects, ~1,000 source grasps, 49,000 transfers. The
    # slices cannot tell a training step's cost (at most 8 shapes a step) from the SDF sampling
    # (every object): low = 8 shapes per category, high = every object counted as a shape.
    cores = 20 * 32
    ref_h = 49000 * 230 / 3600
    for name, shapes, per_category in (("low", 32 * 8, 8), ("high", 1800, 1800 / 32)):
        oak = {"calls": 1000 / GRASPS_PER_INTENT_SET * INTENT_CALLS / 3, "grasps": 1000, "shapes": shapes, "pairs": 49000}
        pi, pt = predict(oak)
        cpu_h = (pi + pt) * a.threads / 3600
        # One category's model is one unit (it cannot be split); the rest spreads over the cores.
        longest_unit_h = tink[0] * per_category * a.threads / 3600
        wall_h = max(cpu_h / cores, longest_unit_h)
        print(f"OakInk scale ({name}): ink {pi / 3600:.1f} h + tink {pt / 3600:.1f} h on this machine ({a.threads} threads) = "
              f"{cpu_h:.0f} CPU-hours; on 20 nodes x 32 cores about {wall_h * 60:.0f} min wall "
              f"(the longest unit, one category's model, {longest_unit_h * 60:.0f} min); "
              f"the reference's refinement alone: {ref_h:.0f} CPU-hours ({ref_h / cpu_h:.0f}x)")


if __name__ == "__main__":
    sys.exit(main())
