"""Datasets a torch.utils.data.DataLoader takes directly (numpy dicts, picklable: each worker
opens the repository itself).

    ds = oakink.data.OakInkShape("oakink-repo", split="train")
    loader = torch.utils.data.DataLoader(ds, batch_size=32, shuffle=True, num_workers=2)
    for batch in loader: batch["hand_verts"], batch["obj_points"], batch["intent"] ...
"""
import hashlib
from typing import Optional

import numpy as np

from . import geom, hand
from .repo import Repository

INTENTS = ["use", "hold", "lift-up", "hand-out", "receive"]
SPLITS = ("train", "val", "test", "all")


def split_of(object_id: str) -> str:
    """The split of an object, by the md5 of its id (80 / 10 / 10), so every grasp of an object
    lands in the same split."""
    h = int(hashlib.md5(object_id.encode()).hexdigest()[:8], 16) % 10
    return "test" if h == 0 else "val" if h == 1 else "train"


class OakInkShape:
    """The grasps of a repository (OakInk-Shape style): one item per interaction (rejected ones
    left out): {'id', 'object_id', 'intent' (0 use .. 4 receive), 'hand_pose' (48,),
    'hand_shape' (10,), 'hand_tsl' (3,), 'hand_verts' (V, 3) float32 in the object's frame,
    'hand_joints' (21, 3) float32, 'obj_points' (n_points, 3) float32 surface samples,
    'obj_normals' (n_points, 3)}. Units: m, rad."""

    def __init__(self, repo: str, split: str = "train", intent: Optional[str] = None, hand_model: str = "open",
                 n_points: int = 2048, include_generated: bool = False):
        if split not in SPLITS:
            raise ValueError(f"split must be one of {SPLITS}, not {split!r}")
        self.repo_path, self.split, self.hand_model, self.n_points = str(repo), split, hand_model, n_points
        r = Repository(self.repo_path)
        self.items = []
        for x in r.interactions(intent=intent or ""):
            if x["review"]["status"] == "rejected":
                continue
            if x["provenance"]["kind"] == "generated" and not include_generated:
                continue
            if split != "all" and split_of(x["object_id"]) != split:
                continue
            self.items.append(x["id"])
        self._repo = None
        self._layers = {}
        self._points = {}

    def __len__(self) -> int:
        return len(self.items)

    def __getstate__(self):  # the open repository and layers stay in their process
        d = dict(self.__dict__)
        d["_repo"], d["_layers"], d["_points"] = None, {}, {}
        return d

    def _layer(self, side: str):
        if side not in self._layers:
            spec = self.hand_model if side == "right" else (self.hand_model + "-left" if self.hand_model == "open"
                                                             else self.hand_model)
            self._layers[side] = hand.HandLayer(spec, threads=1)
        return self._layers[side]

    def __getitem__(self, i: int) -> dict:
        if self._repo is None:
            self._repo = Repository(self.repo_path)
        x = self._repo.interaction(self.items[i])
        h = x["hand"]
        out = self._layer(h["side"])(h["pose"], h["shape"], h["tsl"])
        oid = x["object_id"]
        if oid not in self._points:
            m = self._repo.object_mesh(oid)
            P, N, _ = geom.sample_surface(m["V"], m["F"], self.n_points, seed=0)
            self._points[oid] = (P.astype(np.float32), N.astype(np.float32))
        P, N = self._points[oid]
        return {"id": x["id"], "object_id": oid, "intent": INTENTS.index(x["intent"]),
                "hand_pose": h["pose"].astype(np.float32), "hand_shape": h["shape"].astype(np.float32),
                "hand_tsl": h["tsl"].astype(np.float32), "hand_verts": out.verts[0].astype(np.float32),
                "hand_joints": out.joints[0].astype(np.float32), "obj_points": P, "obj_normals": N}
