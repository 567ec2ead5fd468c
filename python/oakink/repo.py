"""A knowledge repository (what `oakink build-repo` writes), read-only, as Python data.

    r = oakink.repo.Repository("oakink-repo")
    objs = r.objects(category="mug")                     # dicts: id, name, category, parts (name, phrases)
    xs = r.interactions(object_id=objs[0]["id"], intent="use")
    xs[0]["hand"]["pose"]                                # (48,) numpy, rad (flat hand mean, object frame)
    mesh = r.object_mesh(objs[0]["id"])                  # {'V', 'F', 'labels'}
    r.contact(xs[0]["id"])                               # {'region', 'contactness'} or None

Interactions are the JSON records of docs/ink.md (id, object_id, category, intent, subject_id,
hand {side, pose, shape, tsl_m}, provenance, quality, review, object_pose) with the hand's
arrays as numpy and `tsl_m` given as `tsl` (metres).
"""
import json
from typing import List, Optional

import numpy as np

from . import _oakink

_Repo = _oakink.repo.Repository


def _with_arrays(x: dict) -> dict:
    h = x.get("hand")
    if h:
        if "tsl_m" in h:  # the JSON names the unit; the arrays here are all SI
            h["tsl"] = h.pop("tsl_m")
        for k in ("pose", "shape", "tsl"):
            if k in h:
                h[k] = np.asarray(h[k], dtype=np.float64)
    if "object_pose" in x:
        x["object_pose"] = np.asarray(x["object_pose"], dtype=np.float64)
    return x


class Repository:
    """Open `path` read-only (oakink.ConsistencyError when it is not a repository)."""

    def __init__(self, path: str):
        self.path = str(path)
        self._r = _Repo(self.path)

    def __len__(self) -> int:
        return self._r.count_interactions()

    def count_objects(self) -> int:
        return self._r.count_objects()

    def objects(self, category: str = "", phrase: str = "", limit: int = 0) -> List[dict]:
        """Objects, optionally of a category and / or with a part carrying an attribute phrase."""
        return json.loads(self._r._objects_json(category, phrase, limit))

    def object(self, object_id: str) -> dict:
        return json.loads(self._r._object_json(object_id))

    def object_mesh(self, object_id: str) -> dict:
        return self._r.object_mesh(object_id)

    def interactions(self, object_id: str = "", category: str = "", intent: str = "", provenance: str = "",
                     limit: int = 0) -> List[dict]:
        """Interactions filtered by object, category, intent ('use', 'hold', 'lift-up', 'hand-out',
        'receive'), provenance ('recorded', 'synthesised', 'transferred', 'imported', 'generated')."""
        return [_with_arrays(x) for x in json.loads(self._r._interactions_json(object_id, category, intent,
                                                                                provenance, limit))]

    def interaction(self, interaction_id: str) -> dict:
        return _with_arrays(json.loads(self._r._interaction_json(interaction_id)))

    def contact(self, interaction_id: str) -> Optional[dict]:
        return self._r.contact(interaction_id)

    def handover_pairs(self, object_id: str = "") -> List[tuple]:
        return self._r.handover_pairs(object_id)

    def similar(self, object_id: str, k: int = 5) -> List[tuple]:
        return self._r.similar(object_id, k)
