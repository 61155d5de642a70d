"""Geometry shared by planning, analysis and physics: the convex parts objects are simulated as, and
the support plane a resting object stands on."""

from graspplan.geometry.decomposition import DecompositionParams, convex_parts, simulated_mesh
from graspplan.geometry.plane import SupportPlane

__all__ = ["DecompositionParams", "SupportPlane", "convex_parts", "simulated_mesh"]
