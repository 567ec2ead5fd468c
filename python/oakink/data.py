"""Datasets a torch.utils.data.DataLoader takes directly (numpy dicts, picklable: each worker
opens the repository itself).

    ds = oakink.data.OakInkShape("oakink-repo", split="train")
    loader = torch.utils.data.DataLoader(ds, batch_size=32, shuffle=True, num_workers=2)
    for batch in loader: batch["hand_verts"], batch["obj_points"], batch["intent"] ...

    # The released data: the oakink_shape_v2 folder and the object meshes beside it
    ds = oakink.data.OakInkShape("OakInk/shape/oakink_shape_v2", split="test",
                                 objects=["OakInk/shape/OakInkObjectsV2", "OakInk/shape/OakInkVirtualObjectsV2"],
                                 metadata="OakInk/shape/metaV2")
"""
import json
import os
from typing import List, Optional, Sequence, Union

import numpy as np

from . import _oakink, geom, hand
from .repo import Repository, _with_arrays

INTENTS = ["use", "hold", "lift-up", "hand-out", "receive"]
SPLITS = ("train", "val", "test", "all")


def split_of(object_id: str) -> str:
    """OakInk-Shape's split of an object (the toolkit's rule, md5 of the id mod 10: < 8 train, 8 val,
    9 test), so every grasp of an object lands in the same split."""
    return _oakink.repo.shape_split(object_id)


def is_repository(path: str) -> bool:
    """Whether `path` is an oakink repository folder (it holds oakink.sqlite)."""
    return os.path.isfile(os.path.join(str(path), "oakink.sqlite"))


class OakInkShape:
    """The grasps of a repository or of a released OakInk-Shape folder: one item per interaction
    (a repository's rejected and, unless include_generated, generated ones left out):
    {'id', 'object_id', 'intent' (0 use .. 4 receive), 'hand_pose' (48,), 'hand_shape' (10,),
    'hand_tsl' (3,), 'hand_verts' (V, 3) float32 in the object's frame, 'hand_joints' (21, 3)
    float32, 'obj_points' (n_points, 3) float32 surface samples, 'obj_normals' (n_points, 3)}.
    Units: m, rad.

    `path`: a repository (what `oakink build-repo` writes) or the released `oakink_shape_v2`
    folder (or one holding it); for the latter the object meshes come from `objects` (the
    OakInkObjectsV2 / OakInkVirtualObjectsV2 folders) with `metadata` (the folder of
    object_id.json / virtual_object_id.json) naming their folders, centred on their bounding
    box as the grasps are. Without `objects` a released item has no 'obj_points' / 'obj_normals'."""

    def __init__(self, path: str, split: str = "train", intent: Optional[str] = None, hand_model: str = "open",
                 n_points: int = 2048, include_generated: bool = False,
                 objects: Union[None, str, Sequence[str]] = None, metadata: str = ""):
        """See the class; split 'train' | 'val' | 'test' | 'all', intent one of INTENTS or None,
        hand_model 'open' or a MANO pickle path, n_points object surface samples per item."""
        if split not in SPLITS:
            raise ValueError(f"split must be one of {SPLITS}, not {split!r}")
        if intent is not None and intent not in INTENTS:
            raise ValueError(f"intent must be one of {INTENTS}, not {intent!r}")
        self.path, self.split, self.hand_model, self.n_points = str(path), split, hand_model, n_points
        self.released = not is_repository(self.path)
        self.objects: List[str] = [objects] if isinstance(objects, str) else list(objects or [])
        self.metadata = str(metadata)
        self._records = None
        if self.released:
            text, self.summary = _oakink.repo._read_oakink_shape_json(self.path)
            records = [_with_arrays(x) for x in json.loads(text)]
            keep = [x for x in records if (intent is None or x["intent"] == intent)
                    and (split == "all" or split_of(x["object_id"]) == split)]
            self._records = keep
            self.items = [x["id"] for x in keep]
        else:
            r = Repository(self.path)
            self.summary = ""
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

    def _object_points(self, oid: str):
        if oid not in self._points:
            if self.released:
                if not self.objects:
                    self._points[oid] = None
                    return None
                m = _oakink.repo.released_object_mesh(oid, self.objects, self.metadata)
            else:
                m = self._repo.object_mesh(oid)
            P, N, _ = geom.sample_surface(m["V"], m["F"], self.n_points, seed=0)
            self._points[oid] = (P.astype(np.float32), N.astype(np.float32))
        return self._points[oid]

    def __getitem__(self, i: int) -> dict:
        if self.released:
            x = self._records[i]
        else:
            if self._repo is None:
                self._repo = Repository(self.path)
            x = self._repo.interaction(self.items[i])
        h = x["hand"]
        out = self._layer(h["side"])(h["pose"], h["shape"], h["tsl"])
        oid = x["object_id"]
        item = {"id": x["id"], "object_id": oid, "intent": INTENTS.index(x["intent"]),
                "hand_pose": h["pose"].astype(np.float32), "hand_shape": h["shape"].astype(np.float32),
                "hand_tsl": h["tsl"].astype(np.float32), "hand_verts": out.verts[0].astype(np.float32),
                "hand_joints": out.joints[0].astype(np.float32)}
        pts = self._object_points(oid)
        if pts is not None:
            item["obj_points"], item["obj_normals"] = pts
        return item
