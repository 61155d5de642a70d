"""Robots and hands: URDF models, numpy kinematics, inverse kinematics, hands that close on objects."""

from graspplan.robot.geometry import LinkShape, VisualShape, fcl_geometry
from graspplan.robot.hand import ClosingResult, Finger, Hand, HandContact
from graspplan.robot.model import RobotModel
from graspplan.robot.registry import available_robots, load_robot

__all__ = ["ClosingResult", "Finger", "Hand", "HandContact", "LinkShape", "RobotModel", "VisualShape",
           "available_robots", "fcl_geometry", "load_robot"]
