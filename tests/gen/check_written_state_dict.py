#!/usr/bin/env python3
"""Loads state dicts that oakink wrote (gen::write_state_dict, a model folder's coarsenet.pt /
refinenet.pt) into the PyTorch networks of make_reference_nets.py with torch.load and a strict
load_state_dict, runs them in eval mode on the inputs the C++ test wrote (.npy files), and saves
the outputs for the test to compare with the C++ forward pass (tests/gen/test_model_dir.cpp).

Usage: check_written_state_dict.py DIR VARIANT N_INTENTS
  DIR holds coarsenet.pt, refinenet.pt, z.npy, bps.npy, h2o.npy, pose6d.npy, transl.npy
  (and intent.npy for VARIANT intent); writes coarse_pose.npy, coarse_transl.npy,
  refine_pose.npy, refine_transl.npy, keys.txt.
"""
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from make_reference_nets import CoarseNet, RefineNet  # noqa: E402


def main(d, variant, n_intents):
    coarse = CoarseNet(variant=variant, n_intents=n_intents)
    sd = torch.load(os.path.join(d, 'coarsenet.pt'))
    coarse.load_state_dict(sd, strict=True)
    refine = RefineNet()
    refine.load_state_dict(torch.load(os.path.join(d, 'refinenet.pt')), strict=True)
    coarse.eval()
    refine.eval()
    t = lambda name: torch.from_numpy(np.load(os.path.join(d, name))).float()
    with torch.no_grad():
        cond = None
        if variant == 'intent':
            cond = coarse.intent_embed(t('intent.npy').long().reshape(-1))
        p, tr = coarse.decode(t('z.npy'), t('bps.npy'), cond)
        np.save(os.path.join(d, 'coarse_pose.npy'), p.double().numpy())
        np.save(os.path.join(d, 'coarse_transl.npy'), tr.double().numpy())
        p, tr = refine.iterate(t('h2o.npy'), None, t('pose6d.npy'), t('transl.npy'))
        np.save(os.path.join(d, 'refine_pose.npy'), p.double().numpy())
        np.save(os.path.join(d, 'refine_transl.npy'), tr.double().numpy())
    with open(os.path.join(d, 'keys.txt'), 'w') as f:
        f.write('\n'.join(list(sd.keys())) + '\n')


if __name__ == '__main__':
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]))
