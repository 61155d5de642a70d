"""graspplan: integrated grasp and motion planning for arms with multi-finger hands."""

__version__ = "0.1.0"
