"""graspplan: integrated grasp and motion planning for arms with multi-finger hands."""

__version__ = "0.1.0"

# Re-exports resolved on first use, so `import graspplan` stays light (no fcl, trimesh, pybullet).
_LAZY = {"load_scene": "graspplan.scene.scene", "plan": "graspplan.experiment.pipeline"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'graspplan' has no attribute {name!r}")
