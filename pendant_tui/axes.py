"""Which axes a robot has, what they are called and in which unit, in each jog frame.

One place for it: the Status and Jog pages build their axis tables from ``axis_layout``, the Jog
page maps its key pairs onto the rows, and the store refuses a jog of an axis the layout does not
have. Pure logic (no Textual).

Sources, in the controller's terms:
- the robot type (0x2E03 ``type`` code or ``robotType`` name; 0x2E0C flags when only one is set):
  a SCARA or a 4-axis palletizer has J1..J4 (a SCARA's J3 is the prismatic quill, in mm) and jogs
  X Y Z C in the Cartesian frames (0x2901 axes 1, 2, 3, 6: it cannot rotate about X or Y);
- the external-axis count (0x2E16 ``syncSum`` of the robot); without it, what the joint position
  carries beyond the robot's own values (0x2A03 pads a 4-axis robot to six values);
- external axes are E1..En: 0x2901 axes 8 onwards, their values after the robot's in ``pos``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any
from .glyphs import g

#: 0x2E03 "type" codes (the simulator's; real controllers may send other codes or names)
ROBOT_TYPE_CODES = {1: "R_GENERAL_6S", 2: "R_SCARA", 3: "R_FOURAXIS_PALLET"}
FOUR_AXIS_TYPES = ("R_SCARA", "R_FOURAXIS_PALLET")
ROBOT_AXES = {"R_GENERAL_6S": 6, "R_SCARA": 4, "R_FOURAXIS_PALLET": 4}
FIRST_EXTERNAL = 8  # 0x2901 axis number of E1
MAX_ROWS = 7 + 6  # seven robot axes and protocol.models' MAX_EXTERNAL_AXES

JOINT, CART, TOOL, USER = 0, 1, 2, 3
CART_NAMES = {CART: ("X", "Y", "Z", "A", "B", "C", "PSI"), TOOL: ("TX", "TY", "TZ", "TA", "TB", "TC", "PSI"),
              USER: ("UX", "UY", "UZ", "UA", "UB", "UC", "PSI")}


@dataclass(frozen=True)
class Axis:
    wire: int  # axis number in 0x2901/0x2902: 1..7 the robot's (in the frame's terms), 8.. external
    index: int  # where its value is in a 0x2A03 ``pos`` of the same frame
    name: str  # "J1", "X", "TX", "UX", "E1"
    unit: str  # "°", "mm" or "" (an external axis: the protocol does not say)
    joint: int | None = None  # robot joint whose soft limits (0x3B02 AxisNum) apply; None: external
    external: bool = False


def robot_type_name(rt: Any, limits: dict | None = None) -> str | None:
    """"R_SCARA" from a 0x2E03 code or name (or the only type 0x2E0C flags); None if unknown."""
    if isinstance(rt, str) and rt.strip():
        name = rt.strip()
        if name.lstrip("-").isdigit():
            return robot_type_name(int(name), limits)
        return name
    if isinstance(rt, (int, float)) and not isinstance(rt, bool):
        name = ROBOT_TYPE_CODES.get(int(rt))
        if name is None and isinstance(limits, dict):
            flags = limits.get("robottype") or limits.get("robottypes")
            on = [k for k, v in flags.items() if v is True] if isinstance(flags, dict) else []
            name = on[0] if len(on) == 1 else None
        return name
    return None


def robot_axis_count(type_name: str | None, joint_values: int = 0, external: int | None = None) -> int:
    """The robot's own axes: from its type; else what the joint position has (at most 7)."""
    if type_name in ROBOT_AXES:
        return ROBOT_AXES[type_name]
    n = joint_values - (external or 0) if joint_values else 6
    return min(max(n, 1), 7)


def external_count(type_name: str | None, reported: int | None, joint_values: int = 0) -> int:
    """External axes: as the controller reports them (0x2E16), else what the joint position
    carries beyond the robot's values (padded to six) when the type is known, else none."""
    if reported is not None:
        return max(0, min(int(reported), MAX_ROWS - 7))
    if type_name in ROBOT_AXES and joint_values:
        return max(0, min(joint_values - max(6, ROBOT_AXES[type_name]), MAX_ROWS - 7))
    return 0


def axis_layout(type_name: str | None, coord: int | None, external: int = 0, joint_values: int = 0) -> list[Axis]:
    """The rows of an axis table in ``coord``, robot axes first, then E1..En."""
    coord = coord if coord in (JOINT, CART, TOOL, USER) else JOINT
    n = robot_axis_count(type_name, joint_values, external)
    four = type_name in FOUR_AXIS_TYPES or (type_name is None and n == 4)
    rows: list[Axis] = []
    if coord == JOINT:
        for i in range(n):
            linear = type_name == "R_SCARA" and i == 2  # the quill
            rows.append(Axis(i + 1, i, f"J{i + 1}", "mm" if linear else g("deg"), joint=i + 1))
    else:
        names = CART_NAMES[coord]
        wires = (1, 2, 3, 6) if four else tuple(range(1, min(n, 7) + 1))
        for w in wires:
            rows.append(Axis(w, w - 1, names[w - 1], "mm" if w <= 3 else g("deg")))
    first = max(6, n)  # external values follow the robot's, which are padded to six
    for k in range(external):
        rows.append(Axis(FIRST_EXTERNAL + k, first + k, f"E{k + 1}", "", external=True))
    return rows


def state_layout(state: Any, coord: int | None = None) -> list[Axis]:
    """``axis_layout`` for a ``StoreState`` (current robot; ``coord`` defaults to its frame)."""
    name = robot_type_name(state.robot_type, state.controller_limits)
    joints = len(state.positions.get(JOINT) or ())
    reported = (getattr(state, "external_axes", None) or {}).get(state.robot)
    ext = external_count(name, reported, joints)
    return axis_layout(name, state.coord if coord is None else coord, ext, joints)


def key_rows(rows: list[Axis], bank: str, pairs: int = 7) -> dict[int, Axis]:
    """Key pair (1..``pairs``) -> row. Bank "robot": the rows in order (external axes on the pairs
    the robot leaves free); bank "external": E1..En from the first pair."""
    chosen = [r for r in rows if r.external] if bank == "external" else rows
    return {i + 1: r for i, r in enumerate(chosen[:pairs])}
