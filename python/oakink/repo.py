"""A knowledge repository (what `oakink build-repo` writes) as Python data; read-only unless opened with mode="w".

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


def _to_record(x: dict) -> dict:
    """The JSON form of an interaction dict (numpy arrays to lists, tsl to tsl_m)."""
    y = dict(x)
    h = dict(y.get("hand", {}))
    if "tsl" in h:
        h["tsl_m"] = h.pop("tsl")
    for k in list(h):
        if isinstance(h[k], np.ndarray):
            h[k] = h[k].tolist()
    y["hand"] = h
    if isinstance(y.get("object_pose"), np.ndarray):
        y["object_pose"] = y["object_pose"].tolist()
    return y


class Repository:
    """Open `path`: mode 'r' read-only (default), 'w' read-write, 'c' create when absent
    (oakink.ConsistencyError when `path` is something else)."""

    def __init__(self, path: str, mode: str = "r"):
        """Open the repository folder `path` ('r', 'w' or 'c'; see the class)."""
        self.path = str(path)
        self._r = _Repo(self.path, mode)

    def add_interactions(self, records: List[dict]) -> List[str]:
        """Add interactions (dicts in the form interactions() returns) in one transaction, with
        the store's validation: a refused one (unknown object, bad parameters, duplicate id)
        raises and nothing is written. Returns the ids."""
        return self._r._add_interactions_json(json.dumps([_to_record(x) for x in records]))

    def add_object(self, V, F, category: str, parts: List[dict], id: Optional[str] = None,
                   name: Optional[str] = None, labels=None, scale: float = 1.0, recenter: bool = True,
                   source: str = "user") -> str:
        """Add one object from arrays (V (N, 3) in the mesh's units times `scale` = metres, F (M, 3)),
        with the validation of `oakink oak add` and in one transaction. parts: [{'name': str,
        'phrases': [str, ...], 'vertices': [int, ...] or 'label': int}] (docs/oak.md; a single part
        may name no vertices and covers the mesh; 'label' picks the vertices whose `labels` value
        equals it). recenter: centre on the bounding box (the OakInk canonical frame). Returns the id
        ("user-<name>" unless given); a refused object raises and nothing is written."""
        sidecar = {"category": category, "parts": parts, "scale": scale, "recenter": recenter, "source": source}
        if id is not None:
            sidecar["id"] = id
        if name is not None:
            sidecar["name"] = name
        stem = name or id or "object"
        lab = None if labels is None else np.ascontiguousarray(labels, dtype=np.int32)
        return self._r._add_object_json(V, F, lab, json.dumps(sidecar), stem)

    def add_objects(self, path: str, sidecar: str = "") -> List[str]:
        """Add a .ply / .obj file with its JSON sidecar (default: same stem, .json), or every mesh
        of a folder, all or nothing, as `oakink oak add`. Returns the ids."""
        return self._r.add_objects(str(path), str(sidecar))

    def __len__(self) -> int:
        return self._r.count_interactions()

    def count_objects(self) -> int:
        """Number of objects."""
        return self._r.count_objects()

    def objects(self, category: str = "", phrase: str = "", limit: int = 0) -> List[dict]:
        """Objects, optionally of a category and / or with a part carrying an attribute phrase."""
        return json.loads(self._r._objects_json(category, phrase, limit))

    def object(self, object_id: str) -> dict:
        """One object: {'id', 'name', 'category', 'scale', 'parts' [{'name', 'phrases', 'vertex_count'}],
        'num_vertices', 'num_faces'}; oakink.Error for an unknown id."""
        return json.loads(self._r._object_json(object_id))

    def object_mesh(self, object_id: str) -> dict:
        """{'V': (N, 3) m in the canonical (bounding-box centred) frame, 'F': (M, 3) int32, 'labels': (N,) part index or -1}."""
        return self._r.object_mesh(object_id)

    def interactions(self, object_id: str = "", category: str = "", intent: str = "", provenance: str = "",
                     limit: int = 0) -> List[dict]:
        """Interactions filtered by object, category, intent ('use', 'hold', 'lift-up', 'hand-out',
        'receive'), provenance ('recorded', 'synthesised', 'transferred', 'imported', 'generated')."""
        return [_with_arrays(x) for x in json.loads(self._r._interactions_json(object_id, category, intent,
                                                                                provenance, limit))]

    def interaction(self, interaction_id: str) -> dict:
        """One interaction record (hand arrays as numpy, tsl in m)."""
        return _with_arrays(json.loads(self._r._interaction_json(interaction_id)))

    def contact(self, interaction_id: str) -> Optional[dict]:
        """The stored contact map: {'region': (N,) hand region per object vertex (-1 none), 'contactness': (N,) in [0, 1], 'method'} or None."""
        return self._r.contact(interaction_id)

    def handover_pairs(self, object_id: str = "") -> List[tuple]:
        """(giver id, receiver id) pairs, of one object or all."""
        return self._r.handover_pairs(object_id)

    def similar(self, object_id: str, k: int = 5) -> List[tuple]:
        """Oak's k most similar objects: (id, category, Jaccard similarity of the part attributes)."""
        return self._r.similar(object_id, k)
