"""oakink.data on the released OakInk-Shape layout (the reader's fixture folder plus object meshes
written here), the OakInk-Shape split rule, and adding objects from Python (arrays and files)
with the store's validation and transactions."""
import hashlib
import json
import os

import numpy as np
import pytest

import oakink
from oakink import data, geom, repo

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURE = os.path.join(HERE, "..", "ink", "fixtures", "oakink_shape_v2")


def box(size=(0.08, 0.06, 0.1), offset=(0.0, 0.0, 0.0)):
    s = np.asarray(size)
    V = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], dtype=float) * s + np.asarray(offset)
    F = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7],
                  [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]], dtype=np.int32)
    return V, F


def test_split_is_the_toolkits_md5_rule():
    for oid in ["A16013", "S10001", "C50001", "o42", "user-mug-1"]:
        r = int(hashlib.md5(oid.encode()).hexdigest(), 16) % 10
        assert data.split_of(oid) == ("train" if r < 8 else "val" if r == 8 else "test")


def test_released_oakink_shape_folder(tmp_path):
    everything = data.OakInkShape(FIXTURE, split="all", n_points=64)
    assert len(everything) > 0 and everything.released
    ids = sorted({x["object_id"] for x in everything._records})
    # Object meshes as the release lays them out: <root>/<name>/align/<file>, names from metaV2.
    objs, meta = tmp_path / "OakInkObjectsV2", tmp_path / "metaV2"
    meta.mkdir()
    names = {oid: f"name_of_{oid}" for oid in ids[::2]}  # half found through the metadata
    (meta / "object_id.json").write_text(json.dumps({k: {"name": v} for k, v in names.items()}))
    for oid in ids:
        folder = objs / names.get(oid, oid) / "align"
        folder.mkdir(parents=True)
        V, F = box(offset=(1.0, 2.0, 3.0))  # off-centre: the reader centres it on its bounding box
        geom.write_mesh(str(folder / f"{oid}_align.ply"), V, F)
    ds = data.OakInkShape(FIXTURE, split="all", n_points=64, objects=str(objs), metadata=str(meta))
    item = ds[0]
    assert item["hand_verts"].shape[1] == 3 and item["hand_joints"].shape == (21, 3)
    assert item["obj_points"].shape == (64, 3) and item["obj_points"].dtype == np.float32
    assert np.abs(item["obj_points"]).max() <= 0.05 + 1e-6  # centred: within half the box
    # The splits partition the grasps, by object.
    parts = [data.OakInkShape(FIXTURE, split=s) for s in ("train", "val", "test")]
    assert sum(len(p) for p in parts) == len(everything)
    for p, s in zip(parts, ("train", "val", "test")):
        assert all(data.split_of(x["object_id"]) == s for x in p._records)
    # Without the metadata the named folders are not found: a clear error naming the roots.
    bare = data.OakInkShape(FIXTURE, split="all", n_points=8, objects=str(objs))
    k = next(i for i, x in enumerate(bare._records) if x["object_id"] in names)
    with pytest.raises(oakink.IOError, match="mesh roots"):
        bare[k]
    torch = pytest.importorskip("torch")
    loader = torch.utils.data.DataLoader(ds, batch_size=2, num_workers=2)
    batch = next(iter(loader))
    assert batch["obj_points"].shape == (min(2, len(ds)), 64, 3)


def test_adding_objects_from_arrays_and_files(tmp_path):
    r = repo.Repository(str(tmp_path / "r"), mode="c")
    n = r.count_objects()
    V, F = box(offset=(0.5, 0, 0))
    labels = np.array([0, 0, 0, 0, 1, 1, 1, 1], dtype=np.int32)  # bottom / top
    oid = r.add_object(V, F, "mug", [{"name": "body", "phrases": ["contain sth"], "label": 0},
                                     {"name": "lid", "phrases": ["no function"], "label": 1}],
                       name="box-mug", labels=labels)
    assert oid == "user-box-mug" and r.count_objects() == n + 1
    o = r.object(oid)
    assert [p["name"] for p in o["parts"]] == ["body", "lid"] and o["category"] == "mug"
    m = r.object_mesh(oid)
    assert np.allclose(m["V"].min(0), -m["V"].max(0))  # centred on the bounding box
    assert (m["labels"] == labels).all()
    # Refused additions change nothing: an unknown phrase, a duplicate id, a bad array.
    with pytest.raises(oakink.ConsistencyError, match="phrase"):
        r.add_object(V, F, "mug", [{"name": "body", "phrases": ["fly away"]}], id="user-other")
    with pytest.raises(oakink.Error):
        r.add_object(V, F, "mug", [{"name": "body", "phrases": ["contain sth"]}], id=oid)
    with pytest.raises(oakink.InvalidInputError, match="labels"):
        r.add_object(V, F, "mug", [{"name": "body", "phrases": ["contain sth"]}], id="user-x", labels=labels[:3])
    assert r.count_objects() == n + 1
    # From files, as `oakink oak add`: all or nothing.
    folder = tmp_path / "meshes"
    folder.mkdir()
    for k, phrase in enumerate(["contain sth", "not a phrase"]):
        geom.write_mesh(str(folder / f"m{k}.ply"), *box())
        (folder / f"m{k}.json").write_text(json.dumps({"category": "mug", "parts": [{"name": "body", "phrases": [phrase]}]}))
    with pytest.raises(oakink.Error, match="nothing was imported"):
        r.add_objects(str(folder))
    assert r.count_objects() == n + 1
    os.remove(folder / "m1.ply")
    assert r.add_objects(str(folder)) == ["user-m0"]
    with pytest.raises(oakink.Error):
        repo.Repository(str(tmp_path / "r")).add_object(V, F, "mug", [{"name": "b", "phrases": ["contain sth"]}])
