#!/usr/bin/env python3
"""MPJPE of `oakink bench train-baseline` predictions by kind of sample: one hand, a handover's
giver (sbj_flag 0), a handover's receiver (sbj_flag 1). Reads the split's test list, the
predictions' .npz (rows in test order) and the JSON twins of the export.

    python3 bench/image_subsets.py DATA RUNS      # RUNS/hmr_SP0/pred.npz, RUNS/hmr_SP1/..., RUNS/hmr_SP2/...
"""
import json
import os
import sys

import numpy as np

FOLDERS = {"SP0": "split0", "SP1": "split1", "SP2": "split2"}


def main(data, runs):
    for split, folder in FOLDERS.items():
        pred_path = os.path.join(runs, "hmr_" + split, "pred.npz")
        if not os.path.exists(pred_path):
            continue
        test = json.load(open(os.path.join(data, "image", "anno", "split", folder, "seq_test.json")))
        pred = np.load(pred_path)["joints"]
        if len(pred) != len(test):
            sys.exit(f"{pred_path}: {len(pred)} rows for {len(test)} test samples of {split}")
        errors = {"one hand": [], "giver": [], "receiver": []}
        for row, (seq_ts, flag, frame, cam) in enumerate(test):
            stem = "__".join(map(str, [seq_ts, flag, frame, cam])).replace("/", "__")
            with open(os.path.join(data, "image", "anno_json", stem + ".json")) as f:
                truth = np.array(json.load(f)["hand_j"])
            kind = "one hand" if seq_ts.split("/")[0].split("_")[1] != "0004" else ("giver" if flag == 0 else "receiver")
            errors[kind].append(np.linalg.norm(pred[row] - truth, axis=1).mean() * 1000)
        cells = ", ".join(f"{k} {np.mean(v):.2f} mm ({len(v)})" for k, v in errors.items() if v)
        print(f"{split}: {cells}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
