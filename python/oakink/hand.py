"""Hand models and the hand layer (manotorch's ManoLayer semantics, numpy in and out).

    layer = oakink.hand.HandLayer("open")            # or a MANO_RIGHT.pkl path, or a HandModel
    out = layer(pose, shape, tsl)                     # pose (B, 48) rad, shape (B, 10), tsl (B, 3) m
    out.verts (B, 778, 3), out.joints (B, 21, 3), out.anchors (B, 32, 3), out.center_joint

Joints are the 21 keypoints in the OpenPose order (wrist, then thumb, index, middle, ring,
little from root to tip; manotorch's order). The batch runs on all cores with the GIL
released; float32 input gives float32 output, computed in float32 (HandLayer::forward_many).
"""
from typing import NamedTuple, Optional, Union

import numpy as np

from . import _oakink
from ._oakink.hand import HandModel, load_model  # noqa: F401

_core = _oakink.hand


class HandOutput(NamedTuple):
    verts: np.ndarray                   # (B, V, 3) m
    joints: np.ndarray                  # (B, 21, 3) m, OpenPose order
    anchors: Optional[np.ndarray]       # (B, 32, 3) m, or None when the model has no anchors
    center_joint: Optional[np.ndarray]  # (B, 1, 3) m subtracted when center_idx is set, else None


def as_model(model: Union[str, HandModel]) -> HandModel:
    """A HandModel from a spec ('open', 'open-left', a MANO pickle or .oakhand path) or itself."""
    return model if isinstance(model, HandModel) else load_model(str(model))


def quat_to_axis_angle(q: np.ndarray) -> np.ndarray:
    """Axis-angle (..., 3) of unit quaternions (..., 4) in (w, x, y, z) order (normalised first)."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, v = q[..., :1], q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2 * np.arctan2(s, w)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1), 2 / np.where(np.abs(w) > 0, w, 1))
    return v * scale


class HandLayer:
    """The hand layer of a model.

    rot_mode: "axisang" (pose = 16 x 3 axis-angle, root first, rad) or "quat" (16 x 4, w x y z);
    use_pca: pose = 3 root values + ncomps PCA coefficients (axisang only);
    flat_hand_mean: False adds the model's mean pose to joints 1..15 (manopth's default);
    center_idx: subtract that joint (0..20) from verts and joints before tsl (manotorch).
    """

    def __init__(self, model: Union[str, HandModel] = "open", rot_mode: str = "axisang", use_pca: bool = False,
                 ncomps: int = 45, flat_hand_mean: bool = True, center_idx: Optional[int] = None, threads: int = 0):
        if rot_mode not in ("axisang", "quat"):
            raise _oakink.InvalidInputError(f"rot_mode must be 'axisang' or 'quat', not {rot_mode!r}")
        if use_pca and rot_mode != "axisang":
            raise _oakink.InvalidInputError("use_pca needs rot_mode='axisang'")
        self.model = as_model(model)
        if use_pca and not 1 <= ncomps <= self.model.hands_components.shape[0]:
            raise _oakink.InvalidInputError(
                f"ncomps must be in 1..{self.model.hands_components.shape[0]}, not {ncomps}")
        if center_idx is not None and not 0 <= center_idx < 21:
            raise _oakink.InvalidInputError(f"center_idx must be in 0..20 or None, not {center_idx}")
        self.rot_mode, self.use_pca, self.ncomps = rot_mode, use_pca, ncomps
        self.flat_hand_mean, self.center_idx, self.threads = flat_hand_mean, center_idx, threads

    @property
    def pose_dim(self) -> int:
        """Values per pose: 48 (axisang), 3 + ncomps (PCA) or 64 (quat)."""
        if self.rot_mode == "quat":
            return 64
        return 3 + self.ncomps if self.use_pca else 48

    def pose48(self, pose) -> np.ndarray:
        """The (B, 48) axis-angle pose the layer runs on, from this layer's pose input."""
        p = np.asarray(pose, dtype=np.float64)
        if self.rot_mode == "quat" and p.ndim >= 2 and p.shape[-2:] == (16, 4):
            p = p.reshape(*p.shape[:-2], 64)
        if p.ndim == 1:
            p = p[None]
        if p.ndim != 2 or p.shape[1] != self.pose_dim:
            raise _oakink.InvalidInputError(
                f"pose must have shape (B, {self.pose_dim}) for rot_mode={self.rot_mode!r}, use_pca={self.use_pca}, "
                f"not {np.shape(pose)}")
        if self.rot_mode == "quat":
            return quat_to_axis_angle(p.reshape(-1, 16, 4)).reshape(-1, 48)
        if self.use_pca:
            fingers = p[:, 3:] @ self.model.hands_components[:self.ncomps]
            p = np.concatenate([p[:, :3], fingers], axis=1)
        if not self.flat_hand_mean:
            p = p.copy()
            p[:, 3:] += self.model.hands_mean
        return np.ascontiguousarray(p)

    def __call__(self, pose, shape=None, tsl=None) -> HandOutput:
        """The layer on a batch: pose (B, pose_dim) rad, shape (B, S) or None (zeros), tsl (B, 3) m or
        None. Returns HandOutput(verts (B, V, 3), joints (B, 21, 3), anchors (B, 32, 3) or None,
        center_joint (B, 1, 3) or None), metres, in the input's float dtype: float32 poses are computed in
        float32 (about 1e-7 m from float64, twice as fast at batch), anything else in float64; all cores,
        GIL released."""
        dtype = np.float32 if np.asarray(pose).dtype == np.float32 else np.float64
        p = self.pose48(pose)
        B = p.shape[0]
        s = None if shape is None else _rows(shape, self.model.num_shape, B, "shape")
        if dtype == np.float32:  # computed in float32 (the layer's float32 mode)
            verts, joints, anchors = _core.forward32(self.model, p, s, None, self.threads)
        else:
            verts, joints, anchors, _, _ = _core.forward(self.model, p, s, None, False, self.threads)
        center = None
        if self.center_idx is not None:
            center = joints[:, self.center_idx:self.center_idx + 1].copy()
            verts, joints = verts - center, joints - center
            if anchors is not None:
                anchors = anchors - center
        if tsl is not None:
            t = _rows(tsl, 3, B, "tsl")[:, None, :]
            verts, joints = verts + t, joints + t
            if anchors is not None:
                anchors = anchors + t
        cast = (lambda a: None if a is None else a.astype(dtype, copy=False))
        return HandOutput(cast(verts), cast(joints), cast(anchors), cast(center))


def _rows(a, n: int, B: int, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 1:
        a = a[None]
    if a.ndim != 2 or a.shape[1] != n or a.shape[0] not in (1, B):
        raise _oakink.InvalidInputError(f"{name} must have shape ({B}, {n}) or ({n},), not {a.shape}")
    return np.ascontiguousarray(np.broadcast_to(a, (B, n)))
