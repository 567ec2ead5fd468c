"""The hand layer inside PyTorch: ManoLayer, a torch.nn.Module whose backward pass uses the
C++ layer's analytic Jacobians (checked with torch.autograd.gradcheck in tests/python).

    layer = oakink.torch.ManoLayer("open", rot_mode="axisang", center_idx=None)
    out = layer(pose, betas, tsl)        # tensors (B, 48), (B, 10), (B, 3); out.verts, out.joints

Same meaning as manotorch's ManoLayer output (verts, joints in the OpenPose order, anchors,
center_joint). CPU tensors, float32 or float64 (the layer computes in float64). The rotation
modes and PCA are converted in torch (so they differentiate too) before the 48-value layer.
"""
from typing import NamedTuple, Optional, Union

import torch

from . import _oakink
from .hand import HandModel, as_model

_core = _oakink.hand


class ManoOutput(NamedTuple):
    verts: torch.Tensor
    joints: torch.Tensor
    anchors: Optional[torch.Tensor]
    center_joint: Optional[torch.Tensor]


def _np64(t: Optional[torch.Tensor]):
    """A float64, C-contiguous numpy view of a CPU tensor (a copy only when needed)."""
    if t is None:
        return None
    t = t.detach()
    if t.dtype != torch.float64 or t.device.type != "cpu":
        t = t.to("cpu", torch.float64)
    return (t if t.is_contiguous() else t.contiguous()).numpy()


class HandLayerFunction(torch.autograd.Function):
    """(pose48 (B, 48), shape (B, S)) -> (verts (B, V, 3), joints (B, 21, 3), anchors (B, 32, 3),
    or (B, 0, 3) for a model without anchors), untranslated (ManoLayer adds tsl in torch).

    The forward pass keeps its outputs on a tape (oakink.hand's forward_tape); the backward pass
    is one call of the layer's reverse pass on it (no Jacobian matrix is formed)."""

    @staticmethod
    def forward(ctx, model: HandModel, threads: int, pose48, shape):
        """The C++ forward pass, kept on a tape for backward."""
        dtype = pose48.dtype
        verts, joints, anchors, ctx.tape = _core.forward_tape(model, _np64(pose48), _np64(shape), None, threads)
        ctx.threads, ctx.S = threads, shape.shape[1]
        ctx.dtypes = (dtype, shape.dtype)
        ctx.set_materialize_grads(False)  # unused outputs get None, not zero tensors
        out = (torch.from_numpy(verts), torch.from_numpy(joints), torch.from_numpy(anchors))
        return out if dtype == torch.float64 else tuple(a.to(dtype) for a in out)

    @staticmethod
    def backward(ctx, grad_verts, grad_joints, grad_anchors):
        """The layer's reverse pass on the tape: gradients for pose48 and shape."""
        g = torch.from_numpy(ctx.tape.vjp(_np64(grad_verts), _np64(grad_joints), _np64(grad_anchors), ctx.threads))
        tp, ts = ctx.dtypes
        gp, gs = g[:, :48], g[:, 48:48 + ctx.S]
        return (None, None, gp if tp == torch.float64 else gp.to(tp), gs if ts == torch.float64 else gs.to(ts))


def quat_to_axis_angle(q: torch.Tensor) -> torch.Tensor:
    """Axis-angle (..., 3) of quaternions (..., 4), w x y z (normalised first); differentiable."""
    q = q / q.norm(dim=-1, keepdim=True)
    w, v = q[..., :1], q[..., 1:]
    s = v.norm(dim=-1, keepdim=True)
    safe = torch.where(s > 1e-8, s, torch.ones_like(s))
    angle = 2 * torch.atan2(s, w)
    return torch.where(s > 1e-8, v * angle / safe, 2 * v / w)


class ManoLayer(torch.nn.Module):
    """The hand layer as a module (arguments as oakink.hand.HandLayer)."""

    def __init__(self, model: Union[str, HandModel] = "open", rot_mode: str = "axisang", use_pca: bool = False,
                 ncomps: int = 45, flat_hand_mean: bool = True, center_idx: Optional[int] = None, threads: int = 0):
        """Arguments as oakink.hand.HandLayer; threads for the C++ batch (0 = all cores)."""
        super().__init__()
        if rot_mode not in ("axisang", "quat"):
            raise _oakink.InvalidInputError(f"rot_mode must be 'axisang' or 'quat', not {rot_mode!r}")
        if use_pca and rot_mode != "axisang":
            raise _oakink.InvalidInputError("use_pca needs rot_mode='axisang'")
        self.model = as_model(model)
        self.rot_mode, self.use_pca, self.ncomps = rot_mode, use_pca, ncomps
        self.flat_hand_mean, self.center_idx, self.threads = flat_hand_mean, center_idx, threads
        self.register_buffer("components", torch.from_numpy(self.model.hands_components[:ncomps].copy()))
        self.register_buffer("mean", torch.from_numpy(self.model.hands_mean.copy()))

    def pose48(self, pose: torch.Tensor) -> torch.Tensor:
        """The (B, 48) axis-angle pose (rad) from this layer's pose input, differentiably."""
        if self.rot_mode == "quat":
            return quat_to_axis_angle(pose.reshape(-1, 16, 4)).reshape(-1, 48)
        dim = 3 + self.ncomps if self.use_pca else 48
        if pose.dim() != 2 or pose.shape[1] != dim:
            raise _oakink.InvalidInputError(f"pose must have shape (B, {dim}), not {tuple(pose.shape)}")
        if self.use_pca:
            pose = torch.cat([pose[:, :3], pose[:, 3:] @ self.components.to(pose.dtype)], dim=1)
        if not self.flat_hand_mean:
            pose = torch.cat([pose[:, :3], pose[:, 3:] + self.mean.to(pose.dtype)], dim=1)
        return pose

    def forward(self, pose_coeffs: torch.Tensor, betas: Optional[torch.Tensor] = None,
                tsl: Optional[torch.Tensor] = None) -> ManoOutput:
        """pose_coeffs (B, 48 | 3 + ncomps | 16 x 4), betas (B, S) or None, tsl (B, 3) m or None ->
        ManoOutput(verts (B, V, 3), joints (B, 21, 3), anchors (B, 32, 3) or None, center_joint), metres."""
        p = self.pose48(pose_coeffs)
        B = p.shape[0]
        if betas is None:
            betas = p.new_zeros(B, self.model.num_shape)
        verts, joints, anchors = HandLayerFunction.apply(self.model, self.threads, p, betas)
        if not self.model.has_anchors:
            anchors = None
        center = None
        if self.center_idx is not None:
            center = joints[:, self.center_idx:self.center_idx + 1]
            verts, joints = verts - center, joints - center
            anchors = None if anchors is None else anchors - center
        if tsl is not None:
            t = tsl.reshape(B, 1, 3)
            verts, joints = verts + t, joints + t
            anchors = None if anchors is None else anchors + t
        return ManoOutput(verts, joints, anchors, center)
