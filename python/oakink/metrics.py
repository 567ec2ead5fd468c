"""Grasp metrics of many hands on one object (docs/metrics.md): penetration depth (cm),
solid intersection volume (cm^3), simulation displacement (cm) and contact.

    ev = oakink.metrics.GraspEvaluator(V, F)                 # the object, prepared once
    out = layer(poses, shapes, tsls)                         # oakink.hand, in the object's frame
    m = ev(out.verts, layer.model.faces)                     # dict of (B,) arrays
"""
from ._oakink.metrics import GraspEvaluator  # noqa: F401

__all__ = ["GraspEvaluator"]
