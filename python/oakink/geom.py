"""Meshes as (V, F) numpy arrays (metres, int32 triangles) and the geometry the metrics stand on.

    mesh = oakink.geom.read_mesh("mug.obj")              # {'V', 'F', 'labels'}
    d = oakink.geom.signed_distance(mesh["V"], mesh["F"], points)   # (P,) m, negative inside
    V2, F2 = oakink.geom.make_watertight(mesh["V"], mesh["F"])
    grid = oakink.geom.SdfGrid(mesh["V"], mesh["F"], pitch_m=0.002)   # fast trilinear queries
    d, grad = grid.value_and_gradient(points)
"""
from ._oakink.geom import (SdfGrid, closest_points, make_watertight, read_mesh, sample_surface,  # noqa: F401
                           signed_distance, topology, volume, write_mesh)

__all__ = ["SdfGrid", "read_mesh", "write_mesh", "signed_distance", "closest_points", "make_watertight", "sample_surface",
           "topology", "volume"]
