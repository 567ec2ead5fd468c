"""oakink.repo and oakink.data on a small repository built by the program (`build-repo
--quick`): objects, interactions with their hand arrays, meshes, contact, and the dataset in
a torch DataLoader with 2 workers."""
import os
import subprocess

import numpy as np
import pytest

import oakink
from oakink import data, hand, repo


@pytest.fixture(scope="module")
def repo_dir(tmp_path_factory):
    exe = os.environ.get("OAKINK_EXE")
    if not exe:
        pytest.skip("OAKINK_EXE not set (ctest sets it)")
    d = tmp_path_factory.mktemp("repo") / "r"
    subprocess.run([exe, "build-repo", "--quick", "--no-progress", "--repo", str(d)], capture_output=True, check=True)
    return str(d)


def test_objects_and_interactions(repo_dir):
    r = repo.Repository(repo_dir)
    objs = r.objects()
    assert len(objs) == r.count_objects() > 0
    o = objs[0]
    assert o["parts"] and all(p["phrases"] for p in o["parts"])
    m = r.object_mesh(o["id"])
    assert m["V"].shape == (o["num_vertices"], 3) and m["F"].shape[1] == 3 and m["labels"].shape == (o["num_vertices"],)
    xs = r.interactions()
    assert len(xs) == len(r) > 0
    x = xs[0]
    assert x["hand"]["pose"].shape == (48,) and x["hand"]["shape"].shape == (10,) and x["hand"]["tsl"].shape == (3,)
    assert r.interaction(x["id"])["id"] == x["id"]
    by_cat = r.interactions(category=o["category"])
    assert all(y["category"] == o["category"] for y in by_cat)
    c = r.contact(x["id"])
    if c is not None:
        assert c["region"].shape == c["contactness"].shape
    assert isinstance(r.handover_pairs(), list)
    with pytest.raises(oakink.ConsistencyError):
        repo.Repository(os.path.dirname(repo_dir))


def test_dataset_in_a_dataloader(repo_dir):
    torch = pytest.importorskip("torch")
    ds = data.OakInkShape(repo_dir, split="all", n_points=256)
    assert len(ds) > 0
    item = ds[0]
    assert item["hand_verts"].dtype == np.float32 and item["obj_points"].shape == (256, 3)
    # The hand in the item is the layer's output for the stored parameters.
    x = repo.Repository(repo_dir).interaction(item["id"])
    ref = hand.HandLayer("open" if x["hand"]["side"] == "right" else "open-left")(
        x["hand"]["pose"], x["hand"]["shape"], x["hand"]["tsl"])
    assert np.abs(ref.verts[0] - item["hand_verts"]).max() < 1e-6
    loader = torch.utils.data.DataLoader(ds, batch_size=4, shuffle=False, num_workers=2)
    batch = next(iter(loader))
    assert batch["hand_verts"].shape[0] == min(4, len(ds)) and batch["intent"].dtype == torch.int64
    splits = [len(data.OakInkShape(repo_dir, split=s, n_points=8)) for s in ("train", "val", "test")]
    assert sum(splits) == len(ds)


def test_adding_interactions_is_transactional(repo_dir, tmp_path):
    import shutil
    copy = str(tmp_path / "copy")
    shutil.copytree(repo_dir, copy)
    r = repo.Repository(copy, mode="w")
    n = len(r)
    x = dict(r.interactions()[0])
    x["id"] = "py/added-1"
    x["provenance"] = {"kind": "recorded", "source_sequence": "py-test"}
    bad = dict(x)
    bad["id"] = "py/added-2"
    bad["object_id"] = "no-such-object"
    with pytest.raises(oakink.Error):
        r.add_interactions([x, bad])
    assert len(r) == n  # nothing written
    assert r.add_interactions([x]) == ["py/added-1"]
    assert len(r) == n + 1
    y = r.interaction("py/added-1")
    assert np.abs(y["hand"]["pose"] - x["hand"]["pose"]).max() == 0
    with pytest.raises(oakink.InvalidInputError, match="mode"):
        repo.Repository(copy, mode="x")
    with pytest.raises(oakink.Error):
        repo.Repository(repo_dir).add_interactions([x])  # read-only
