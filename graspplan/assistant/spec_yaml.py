"""A proposed robot spec as YAML text, every field with a comment saying where it comes from.

The text is written by hand (YAML emitters drop comments); values use Python's shortest exact
float representation, so the file reads back to exactly the proposed spec.
"""

from __future__ import annotations

import math
import textwrap
from typing import TYPE_CHECKING

import yaml

from graspplan.assistant.datasheets import DEFAULT_ACCELERATION, DEFAULT_LINEAR_ACCELERATION
from graspplan.robot.spec import UrdfSource

if TYPE_CHECKING:
    from graspplan.assistant.setup import SpecProposal

WIDTH = 110  # columns of the comments


def _scalar(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    text = str(value)
    plain = bool(text) and all(c.isalnum() or c in "_-./" for c in text) and yaml.safe_load(text) == text
    return text if plain else "'" + text.replace("'", "''") + "'"


def _flow(value) -> str:
    """A value in YAML flow style: {a: 1, b: [2, 3]}."""
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_scalar(k)}: {_flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    return _scalar(value)


def _source(source: UrdfSource) -> str:
    return _flow({k: v for k, v in source.model_dump().items() if v is not None})


def _limits(note) -> str:
    unit = "m" if note.kind == "prismatic" else "rad"
    speed = "no velocity limit" if not math.isfinite(note.velocity) else f"{note.velocity:g} {unit}/s"
    kind = "continuous, sampled within" if note.kind == "continuous" else note.kind
    return f"{kind} [{note.lower:.4f}, {note.upper:.4f}] {unit}, {speed}"


def _comment(text: str, indent: str = "") -> list[str]:
    """A comment wrapped at WIDTH columns."""
    return [f"{indent}# {line}" for line in textwrap.wrap(text, WIDTH - len(indent) - 2, break_long_words=False, break_on_hyphens=False)]


def _aligned(rows: list[tuple[str, str]], indent: str) -> list[str]:
    width = max(len(a) for a, _ in rows)
    return [f"{indent}{a.ljust(width)}  # {b}" if b else f"{indent}{a}" for a, b in rows]


def spec_yaml(proposal: SpecProposal, command: str | None = None) -> str:
    """The YAML text of ``proposal``; ``command`` (the command line that made it) goes in the header."""
    spec, joints = proposal.spec, proposal.joints
    hand = spec.hand
    lines = [f"# Robot spec {spec.name}: proposed by graspplan robot setup from the URDFs; every value below is",
             "# derived, not measured. Check it with `graspplan robot check <this file>`, then edit what is wrong.",
             "# Units: m, rad, s."]
    if command:
        lines += _comment(f"Made with: {command}")
    for warning in proposal.warnings:
        lines += _comment(f"LOOK: {warning}")
    lines += [f"name: {_scalar(spec.name)}",
              f"# the arm URDF: root link {proposal.root_link!r}, tip (flange) link {spec.tool_frames['flange'].link!r}",
              f"urdf: {_source(spec.urdf)}"]
    if spec.mount is not None:
        mount = spec.mount
        removed = ", ".join(mount.remove_links) or "nothing"
        lines += ["# the hand URDF, its root link fixed to parent_link at xyz [m] / rpy [rad] (URDF convention)",
                  "mount:",
                  f"  hand_urdf: {_source(mount.hand_urdf)}",
                  f"  parent_link: {_scalar(mount.parent_link)}",
                  f"  xyz: {_flow(mount.xyz)}",
                  f"  rpy: {_flow(mount.rpy)}",
                  f"  remove_links: {_flow(mount.remove_links)}  # the arm's own end effector below the mount: {removed}"]
    lines.append("# the arm's movable joints from the root to the tip, with their URDF limits")
    lines.append("arm_joints:")
    lines += _aligned([(f"  - {_scalar(n)}", _limits(joints[n])) for n in spec.arm_joints], "")
    datasheet = proposal.datasheet
    lines.append("# joint acceleration limits [rad/s^2, m/s^2] (URDFs have none)")
    lines.append("acceleration_limits:")
    arm_source = (f"arm: {datasheet.model}, {datasheet.source}" if datasheet else
                  f"arm: not in the datasheet table, the conservative default ({DEFAULT_ACCELERATION:g} rad/s^2, "
                  f"{DEFAULT_LINEAR_ACCELERATION:g} m/s^2): give the maker's values if known")
    lines += _comment(arm_source, "  ")
    lines += [f"  {_scalar(n)}: {_flow(spec.acceleration_limits[n])}" for n in spec.arm_joints]
    hand_joints = [n for n in spec.acceleration_limits if n not in spec.arm_joints]
    lines.append(f"  # hand joints: the default ({DEFAULT_ACCELERATION:g} rad/s^2, {DEFAULT_LINEAR_ACCELERATION:g} m/s^2)")
    lines += _aligned([(f"  {_scalar(n)}: {_flow(spec.acceleration_limits[n])}", _limits(joints[n]))
                       for n in hand_joints], "")
    lines += _comment(f"home: {proposal.home}")
    lines += [f"arm_home: {_flow(spec.arm_home)}",
              f"home_preshape: {_scalar(spec.home_preshape)}",
              "tool_frames:"]
    lines += _comment(f"tcp (grasp centre, z = approach direction): {proposal.tcp}", "  ")
    lines += [f"  tcp: {_flow(spec.tool_frames['tcp'].model_dump())}",
              "  # flange: the tip link",
              f"  flange: {_flow({'link': spec.tool_frames['flange'].link})}",
              "hand:",
              f"  name: {_scalar(hand.name)}",
              "  # the deepest link above every hand joint; the tcp is fixed to it",
              f"  palm_link: {_scalar(hand.palm_link)}",
              "  # one actuator per hand joint that mimics no other; a <mimic> joint follows its leader by the",
              "  # multiplier; limits: the joints' URDF ranges",
              "  actuators:"]
    for actuator in hand.actuators:
        lines += [f"    - name: {_scalar(actuator.name)}",
                  f"      lower: {_flow(actuator.lower)}",
                  f"      upper: {_flow(actuator.upper)}",
                  f"      joints: {_flow(actuator.joints)}"]
    lines += ["  # one finger per branch below the palm; closing: the actuators of its flexion joints (axes parallel",
              "  # to its last joint), the sense that moves its fingertip towards the others; links: those they move",
              "  fingers:"]
    lines += [f"    - {_flow(f.model_dump())}" for f in hand.fingers]
    order = ", ".join(a.name for a in hand.actuators)
    lines += ["  preshapes:",
              f"    # u in actuator order: {order}",
              f"    open: {_flow(hand.preshapes['open'])}   # flexion at the URDF zero pose (or the open end), "
              "other actuators at zero",
              f"    wide: {_flow(hand.preshapes['wide'])}   # flexion at the open end of its range",
              f"    pinch: {_flow(hand.preshapes['pinch'])}  # closed from open until the fingertips are half as "
              "spread out"]
    if "spherical" in hand.preshapes:
        lines.append(f"    spherical: {_flow(hand.preshapes['spherical'])}  # open, spread: fingers closing from "
                     "evenly spaced directions")
    lines += _comment(f"allowed-collision matrix: {proposal.acm}")
    return "\n".join(lines) + "\n"
