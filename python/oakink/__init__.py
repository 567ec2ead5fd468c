"""oakink: hand-object interaction knowledge (the OakInk paper, CVPR 2022) from a C++ engine.

Submodules:
    oakink.geom   meshes as (V, F) arrays: reading, signed distance, closest points, watertight
    oakink.hand   hand models (MANO pickles through a safe reader, or the open hand) and the
                  batched hand layer, numpy in and out
    oakink.metrics grasp metrics (penetration, intersection volume, simulation, contact)
    oakink.repo   knowledge repositories (objects, parts, interactions, contact; adding interactions)
    oakink.data   OakInkShape: a repository's grasps as a dataset for torch DataLoaders
    oakink.torch  the hand layer as a torch.autograd.Function with analytic Jacobians
                  (imported on demand: needs PyTorch)

Units: metres and radians; errors are oakink.Error: oakink.IOError (also an OSError),
oakink.InvalidInputError (also a ValueError), oakink.SecurityError, oakink.ConsistencyError,
with the C++ messages.
"""
from ._oakink import (ConsistencyError, Error, InvalidInputError, IOError,  # noqa: F401
                      SecurityError, __version__)
from . import data, geom, hand, metrics, repo  # noqa: F401

__all__ = ["data", "geom", "hand", "metrics", "repo", "Error", "IOError", "InvalidInputError", "SecurityError", "ConsistencyError", "__version__"]
