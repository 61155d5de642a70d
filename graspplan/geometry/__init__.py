"""Geometry shared by planning, analysis and physics: the convex parts objects are simulated as."""

from graspplan.geometry.decomposition import DecompositionParams, convex_parts

__all__ = ["DecompositionParams", "convex_parts"]
