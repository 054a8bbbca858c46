"""Craft behaviour on top of the parameter store: palletizing and welding.

Palletizing (0x4201-0x421E): every pallet parameter group is stored per ``robot`` and ``craftID``
(plane patterns also per ``graphic``) in ``<state_dir>/pallet.json``. Defaults have the spec's
shape; sizes and counts are realistic (a 400 x 300 x 200 mm carton, 10 mm gaps, 3 x 2 pieces, two
layers) so a fresh controller previews something sensible.

Preview (0x4218 -> 0x4219): the centres ``X``, ``Y`` (mm) and turn ``t`` (deg) of every piece of a
layer pattern, relative to the layer's lower-left corner, rotated by ``rotationAngleWhole`` about
that corner and shifted by ``transLenX``/``transLenY``:
- 0 rows/columns: ``numX`` x ``numY`` pieces, pitch = size + gap, each turned ``rotationAngleSingle``;
- 1 interlaced: ``numY`` rows of ``numX`` pieces, rows alternately lengthwise (t = 0) and crosswise
  (t = 90), each row as deep as its pieces;
- 2 pinwheel: four pieces around a square hole, turned 0, 90, 180 and 270 degrees;
- 3 custom: the pattern's own ``eachVec``.
A preview that would not fit one frame is sent as several 0x4219 frames (``start``/``count`` say
which pieces each carries; ``sum`` is the total).

State (0x421A set, 0x421B -> 0x421C): totals from the layer patterns (0x4210 ``floorSum``,
``overlapType`` 0 same / 1 alternate / 2 custom ``graphicNum``), progress from 0x421A.

Welding: 0x401A hand operations (1 enable, 2 manual arc, 3 spot weld, 4 feed wire, 5 retract wire,
6 gas, 7 fault reset), 0x4017 spot parameters and 0x4018 current/voltage update the 0x401C state
(pushed on every change); 0x4015 -> 0x4016 weld state: the torch is on while welding is enabled
and the arc is on by hand, or a running job is between ARCON and ARCOF; current and voltage are
the set values while the arc burns; run time and duty ratio accumulate while the arc is on.
"""

from __future__ import annotations

import copy
import math
import time
from typing import Any

from . import refusals as codes
from .registry import handles
from .state import Persistence

_POS6 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

#: group -> (SET word, INQUIRE word, RESPOND word, per-graphic?, default "pallet" object)
PALLET_GROUPS: dict[str, tuple[str, str, str, bool, dict]] = {
    "gripper": ("PAL_GRIPPER_PARM_SET", "PAL_GRIPPER_PARM_INQUIRE", "PAL_GRIPPER_PARM_RESPOND", False,
                {"gripperNum": 1, "gripper": [1, 0, 0, 0]}),
    "pallet": ("PAL_PALLET_PARM_SET", "PAL_PALLET_PARM_INQUIRE", "PAL_PALLET_PARM_RESPOND", False, {"userNum": 1}),
    "pos": ("PAL_POS_PARM_SET", "PAL_POS_PARM_INQUIRE", "PAL_POS_PARM_RESPOND", False,
            {"enterPos": list(_POS6), "shiftPos": list(_POS6), "realPos": list(_POS6)}),
    "workpiece": ("PAL_WORKPIECE_PARM_SET", "PAL_WORKPIECE_PARM_INQUIRE", "PAL_WORKPIECE_PARM_RESPOND", False,
                  {"workpieceLength": 400.0, "workpieceWidth": 300.0, "workpieceHeight": 200.0,
                   "workpieceGapX": 10.0, "workpieceGapY": 10.0}),
    "appro": ("PAL_APPRO_PARM_SET", "PAL_APPRO_PARM_INQUIRE", "PAL_APPRO_PARM_RESPOND", False,
              {"workpieceApproEnable": False, "workpieceApproMode": 0, "workpieceApproLenX": 0.0,
               "workpieceApproLenY": 0.0, "workpieceApproLenZ": 0.0}),
    "overlap": ("PAL_OVERLAP_PARM_SET", "PAL_OVERLAP_PARM_INQUIRE", "PAL_OVERLAP_PARM_RESPOND", False,
                {"floorSum": 2, "overlapType": 0, "layHeightOffset": 0.0, "fixedLayHeight": False, "columnLay": False,
                 "floorAutoJustified": False, "poseAutorotation": False, "graphicNum": [1, 2], "heightRevise": [0.0, 0.0]}),
    "plane": ("PAL_PLANE_PARM_SET", "PAL_PLANE_PARM_INQUIRE", "PAL_PLANE_PARM_RESPOND", True,
              {"graphicType": 0, "transLenX": 0.0, "transLenY": 0.0,
               "ranks": {"numX": 3, "numY": 2, "rotationAngleWhole": 0.0, "rotationAngleSingle": 0.0},
               "intertwining": {"numX": 3, "numY": 2, "rotationAngleWhole": 0.0, "rotationAngleSingle": 0.0},
               "gearType": {"rotationAngleWhole": 0.0, "rotationAngleSingle": 0.0},
               "custom": {"rotationAngleWhole": 0.0, "sum": 0, "start": 1, "count": 0, "eachVec": []}}),
}
_SET_TO_GROUP = {v[0]: k for k, v in PALLET_GROUPS.items()}
_INQ_TO_GROUP = {v[1]: k for k, v in PALLET_GROUPS.items()}
#: pieces per 0x4219 frame: ~40 bytes each keeps a frame well under the 2000-byte promise
PREVIEW_PAGE = 30


def _num(v: Any, default: float = 0.0) -> float:
    if isinstance(v, bool):
        return float(v)
    try:
        f = float(v)
    except (TypeError, ValueError):
        return default
    return f if math.isfinite(f) else default


def _int(v: Any, default: int = 0) -> int:
    return int(_num(v, default))


def _merge(base: dict, new: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in new.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


class CraftStore:
    def __init__(self, state_dir):
        self.persist = Persistence(state_dir)
        data = self.persist.load("pallet", {})
        self.pallet: dict[str, dict] = data.get("groups", {}) if isinstance(data, dict) else {}
        self.progress: dict[str, dict] = data.get("progress", {}) if isinstance(data, dict) else {}
        weld = self.persist.load("weld", {})
        self.handop: dict[str, Any] = {
            "weldEnabled": 0, "handArconMode": 0, "spotWeldCurrent": 100.0, "spotWeldVoltage": 18.0,
            "spotWeldMaxTime": 0.5, "newCurrent": 150.0, "newVoltage": 20.0, "feedWire": 0, "returnWire": 0,
            "aspiration": 0,
        }
        if isinstance(weld, dict):
            for k in ("weldEnabled", "spotWeldCurrent", "spotWeldVoltage", "spotWeldMaxTime", "newCurrent", "newVoltage"):
                if k in weld:
                    self.handop[k] = weld[k]
        self.arc_by_job: set[int] = set()
        self.arc_time = 0.0
        self._arc_since: float | None = None
        self._first = time.monotonic()

    def save(self) -> None:
        self.persist.save("pallet", {"groups": self.pallet, "progress": self.progress})

    def save_weld(self) -> None:
        keep = ("weldEnabled", "spotWeldCurrent", "spotWeldVoltage", "spotWeldMaxTime", "newCurrent", "newVoltage")
        self.persist.save("weld", {k: self.handop[k] for k in keep})

    # --- pallet parameters
    @staticmethod
    def key(group: str, robot: int, craft: int, graphic: int = 1) -> str:
        return f"{group}:{robot}:{craft}:{graphic}" if PALLET_GROUPS[group][3] else f"{group}:{robot}:{craft}"

    def get(self, group: str, robot: int, craft: int, graphic: int = 1) -> dict:
        stored = self.pallet.get(self.key(group, robot, craft, graphic))
        default = PALLET_GROUPS[group][4]
        return _merge(default, stored) if isinstance(stored, dict) else copy.deepcopy(default)

    def put(self, group: str, robot: int, craft: int, graphic: int, value: dict) -> None:
        self.pallet[self.key(group, robot, craft, graphic)] = _merge(self.get(group, robot, craft, graphic), value)
        self.save()

    def clear(self, robot: int, craft: int) -> None:
        for k in [k for k in self.pallet if k.split(":")[1:3] == [str(robot), str(craft)]]:
            del self.pallet[k]
        self.progress.pop(f"{robot}:{craft}", None)
        self.save()

    # --- arc
    def arc_on(self) -> bool:
        return bool(self.handop["weldEnabled"]) and (bool(self.handop["handArconMode"]) or bool(self.arc_by_job))

    def arc_changed(self) -> None:
        now = time.monotonic()
        if self.arc_on() and self._arc_since is None:
            self._arc_since = now
        elif not self.arc_on() and self._arc_since is not None:
            self.arc_time += now - self._arc_since
            self._arc_since = None

    def arc_seconds(self) -> float:
        extra = time.monotonic() - self._arc_since if self._arc_since is not None else 0.0
        return self.arc_time + extra


def crafts(sim) -> CraftStore:
    st = getattr(sim, "_craft_store", None)
    if st is None:
        st = CraftStore(sim.state_dir)
        sim._craft_store = st
    return st


# ------------------------------------------------------------------------------ pallet geometry


def _rot(x: float, y: float, deg: float) -> tuple[float, float]:
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    return x * c - y * s, x * s + y * c


def _norm_angle(t: float) -> float:
    t = math.fmod(t, 360.0)
    return t + 360.0 if t < 0 else t


def layout(plane: dict, workpiece: dict) -> list[dict]:
    """Piece centres of one layer pattern: ``[{X, Y, t}, ...]`` (see the module doc)."""
    L = max(0.0, _num(workpiece.get("workpieceLength")))
    W = max(0.0, _num(workpiece.get("workpieceWidth")))
    gx = _num(workpiece.get("workpieceGapX"))
    gy = _num(workpiece.get("workpieceGapY"))
    kind = _int(plane.get("graphicType", 0))
    pieces: list[tuple[float, float, float]] = []
    if kind == 0:
        p = plane.get("ranks") or {}
        nx, ny = max(0, _int(p.get("numX"))), max(0, _int(p.get("numY")))
        single = _num(p.get("rotationAngleSingle"))
        whole = _num(p.get("rotationAngleWhole"))
        # a piece turned by 90 deg occupies W along X: the pitch follows its footprint
        turned = abs(math.sin(math.radians(single))) > 0.5
        sx, sy = (W, L) if turned else (L, W)
        for j in range(ny):
            for i in range(nx):
                pieces.append((sx / 2 + i * (sx + gx), sy / 2 + j * (sy + gy), single))
    elif kind == 1:
        p = plane.get("intertwining") or {}
        nx, ny = max(0, _int(p.get("numX"))), max(0, _int(p.get("numY")))
        single = _num(p.get("rotationAngleSingle"))
        whole = _num(p.get("rotationAngleWhole"))
        y0 = 0.0
        for j in range(ny):
            cross = j % 2 == 1
            sx, sy = (W, L) if cross else (L, W)
            for i in range(nx):
                pieces.append((sx / 2 + i * (sx + gx), y0 + sy / 2, single + (90.0 if cross else 0.0)))
            y0 += sy + gy
    elif kind == 2:
        p = plane.get("gearType") or {}
        single = _num(p.get("rotationAngleSingle"))
        whole = _num(p.get("rotationAngleWhole"))
        a, b = L, W
        if a < b:
            a, b = b, a
        sx, sy = a + b + gx, a + b + gy
        pieces = [
            (a / 2, b / 2, single),  # bottom, lengthwise
            (sx - b / 2, a / 2, single + 90.0),  # right, crosswise
            (sx - a / 2, sy - b / 2, single + 180.0),  # top
            (b / 2, sy - a / 2, single + 270.0),  # left
        ]
    else:
        p = plane.get("custom") or {}
        whole = _num(p.get("rotationAngleWhole"))
        for v in p.get("eachVec") or []:
            if isinstance(v, dict):
                pieces.append((_num(v.get("X")), _num(v.get("Y")), _num(v.get("t"))))
    tx, ty = _num(plane.get("transLenX")), _num(plane.get("transLenY"))
    out = []
    for x, y, t in pieces:
        if kind != 3:
            x, y = _rot(x, y, whole)
            t = t + whole
        out.append({"X": round(x + tx, 6), "Y": round(y + ty, 6), "t": round(_norm_angle(t), 6)})
    return out


def layer_graphics(overlap: dict) -> list[int]:
    floors = max(0, _int(overlap.get("floorSum", 1), 1))
    kind = _int(overlap.get("overlapType", 0))
    nums = [max(1, _int(g, 1)) for g in (overlap.get("graphicNum") or []) if _num(g) > 0] or [1]
    if kind == 0:
        return [1] * floors
    if kind == 1:
        pair = (nums + [2])[:2] if len(nums) < 2 else nums[:2]
        return [pair[i % 2] for i in range(floors)]
    return [nums[i] if i < len(nums) else nums[-1] for i in range(floors)]


def pallet_state(st: CraftStore, robot: int, craft: int) -> dict:
    overlap = st.get("overlap", robot, craft)
    wp = st.get("workpiece", robot, craft)
    per_layer = [len(layout(st.get("plane", robot, craft, g), wp)) for g in layer_graphics(overlap)]
    prog = st.progress.get(f"{robot}:{craft}", {})
    layers = len(per_layer)
    cur_layer = min(max(1, _int(prog.get("curLayerNum", 1), 1)), max(1, layers))
    layer_sum = per_layer[cur_layer - 1] if per_layer else 0
    done_here = min(max(0, _int(prog.get("curLayerPalletedWpNum", 0))), layer_sum)
    return {
        "robot": robot,
        "craftID": craft,
        "pallet": {
            "totalWpNum": sum(per_layer),
            "totalLayerNum": layers,
            "curPalletedWpSum": sum(per_layer[: cur_layer - 1]) + done_here,
            "curLayerNum": cur_layer,
            "curLayerPalletedWpNum": done_here,
            "curLayerWpSum": layer_sum,
        },
    }


# -------------------------------------------------------------------------------- pallet words


def _ids(req) -> tuple[int, int, int]:
    return req.robot, max(1, _int(req.get("craftID", 1), 1)), max(1, _int(req.get("graphic", 1), 1))


def _group_payload(st: CraftStore, group: str, robot: int, craft: int, graphic: int) -> dict:
    out = {"robot": robot, "craftID": craft, "pallet": st.get(group, robot, craft, graphic)}
    if PALLET_GROUPS[group][3]:
        out["graphic"] = graphic
    return out


def _pallet_set(sim, req):
    group = _SET_TO_GROUP[req.name]
    robot, craft, graphic = _ids(req)
    value = req.get("pallet")
    if not isinstance(value, dict):
        sim.message("error", codes.CRAFT_REFUSED, f"{req.name}: 'pallet' must be an object", f"{req.name}：pallet 格式错误", robot=robot)
        return
    problem = sim.params.validate(req.command, req.payload)  # the spec example's shape: layout() reads it all
    if problem:
        sim.message("error", codes.CRAFT_REFUSED, f"{req.name} refused, nothing changed: {problem}",
                    f"{req.name}被拒绝，未作修改：{problem}", robot=robot)
        return
    st = crafts(sim)
    st.put(group, robot, craft, graphic, value)
    sim.push(PALLET_GROUPS[group][2], _group_payload(st, group, robot, craft, graphic))


def _pallet_get(sim, req):
    group = _INQ_TO_GROUP[req.name]
    robot, craft, graphic = _ids(req)
    sim.reply(req, PALLET_GROUPS[group][2], _group_payload(crafts(sim), group, robot, craft, graphic))


for _g, (_set, _inq, _resp, _per, _d) in PALLET_GROUPS.items():
    handles(_set)(_pallet_set)
    handles(_inq)(_pallet_get)


@handles("PAL_PLANE_PREVIEW_INQUIRE")
def _preview(sim, req):
    robot, craft, graphic = _ids(req)
    st = crafts(sim)
    wp = st.get("workpiece", robot, craft)
    pieces = layout(st.get("plane", robot, craft, graphic), wp)
    pages = [pieces[i : i + PREVIEW_PAGE] for i in range(0, len(pieces), PREVIEW_PAGE)] or [[]]
    for n, page in enumerate(pages):
        sim.reply(
            req,
            "PAL_PLANE_PREVIEW_RESPOND",
            {
                "robot": robot,
                "craftID": craft,
                "graphic": graphic,
                "pallet": {
                    "workpieceLength": _num(wp.get("workpieceLength")),
                    "workpieceWidth": _num(wp.get("workpieceWidth")),
                    "sum": len(pieces),
                    "start": n * PREVIEW_PAGE + 1,
                    "count": len(page),
                    "eachVec": page,
                },
            },
        )


@handles("PAL_PLANE_CUSTOM_TRANS_INQUIRE")
def _to_custom(sim, req):
    """The current pattern as a custom template (graphicType 3) with the same pieces."""
    robot, craft, graphic = _ids(req)
    st = crafts(sim)
    plane = st.get("plane", robot, craft, graphic)
    pieces = layout({**plane, "transLenX": 0, "transLenY": 0}, st.get("workpiece", robot, craft))
    each = [{**p, "dir": 0, "h": 0} for p in pieces]
    sim.reply(
        req,
        "PAL_PLANE_CUSTOM_TRANS_RESPOND",
        {
            "robot": robot,
            "craftID": craft,
            "graphic": graphic,
            "pallet": {
                "graphicType": 3,
                "transLenX": _num(plane.get("transLenX")),
                "transLenY": _num(plane.get("transLenY")),
                "custom": {"sum": len(each), "start": 1, "count": len(each), "eachVec": each},
            },
        },
    )


@handles("PAL_STATE_SET")
def _state_set(sim, req):
    robot, craft, _ = _ids(req)
    p = req.get("pallet")
    if not isinstance(p, dict):
        sim.message("error", codes.CRAFT_REFUSED, "PAL_STATE_SET: 'pallet' must be an object", "码垛状态格式错误", robot=robot)
        return
    st = crafts(sim)
    prog = st.progress.setdefault(f"{robot}:{craft}", {})
    for k in ("curLayerNum", "curLayerPalletedWpNum"):
        if k in p:
            prog[k] = max(0, _int(p[k]))
    st.save()
    sim.push("PAL_STATE_RESPOND", pallet_state(st, robot, craft))


@handles("PAL_STATE_INQUIRE")
def _state_get(sim, req):
    robot, craft, _ = _ids(req)
    sim.reply(req, "PAL_STATE_RESPOND", pallet_state(crafts(sim), robot, craft))


@handles("PAL_PARM_COPY")
def _copy(sim, req):
    robot = req.robot
    src, dst = max(1, _int(req.get("craftID_source", 1), 1)), max(1, _int(req.get("craftID_target", 1), 1))
    st = crafts(sim)
    for k in [k for k in st.pallet if k.split(":")[1:3] == [str(robot), str(src)]]:
        parts = k.split(":")
        parts[2] = str(dst)
        st.pallet[":".join(parts)] = copy.deepcopy(st.pallet[k])
    st.save()


@handles("PAL_PARM_CLEAR")
def _clear(sim, req):
    robot, craft, _ = _ids(req)
    crafts(sim).clear(robot, craft)


@handles("PAL_PLANE_GRAPHIC_COPY")
def _graphic_copy(sim, req):
    robot = req.robot
    st = crafts(sim)
    src = st.get("plane", robot, max(1, _int(req.get("craftID_source", 1), 1)), max(1, _int(req.get("graphic_source", 1), 1)))
    st.put("plane", robot, max(1, _int(req.get("craftID_target", 1), 1)), max(1, _int(req.get("graphic_target", 1), 1)), src)


# -------------------------------------------------------------------------------------- welding

_HANDOP_KEYS = {1: "weldEnabled", 2: "handArconMode", 4: "feedWire", 5: "returnWire", 6: "aspiration"}


def _handop_push(sim) -> None:
    sim.push("WELD_HANDOP_RESPOND", dict(crafts(sim).handop))


def _flag(v: Any) -> int:
    if isinstance(v, str):
        return 1 if v.strip().lower() in ("1", "true", "on") else 0
    return 1 if _num(v) else 0


@handles("WELD_HANDOP_SET")
def _handop(sim, req):
    st = crafts(sim)
    t = _int(req.get("type", 0))
    value = _flag(req.get("value", 0))
    if t in _HANDOP_KEYS:
        st.handop[_HANDOP_KEYS[t]] = value
        if t == 1 and not value:
            st.handop["handArconMode"] = 0  # disabling welding puts the arc out
    elif t == 3:
        pass  # a spot weld is a momentary action: nothing stays on
    elif t == 7:
        for k in ("handArconMode", "feedWire", "returnWire", "aspiration"):
            st.handop[k] = 0
    else:
        sim.message("error", codes.WELD_REFUSED, f"weld hand operation type {t} is unknown (1..7)", f"未知焊接手动操作 {t}", robot=req.robot)
        return
    st.arc_changed()
    st.save_weld()
    _handop_push(sim)


@handles("WELD_HANDOP_INQUIRE")
def _handop_get(sim, req):
    sim.reply(req, "WELD_HANDOP_RESPOND", dict(crafts(sim).handop))


@handles("WELD_SHOTPARM_SET")
def _spot(sim, req):
    st = crafts(sim)
    for k in ("spotWeldCurrent", "spotWeldVoltage", "spotWeldMaxTime"):
        if isinstance(req.payload, dict) and k in req.payload:
            st.handop[k] = _num(req.get(k))
    st.save_weld()
    _handop_push(sim)


@handles("WELD_CURVOL_DIRECTSET")
def _curvol(sim, req):
    st = crafts(sim)
    t = _int(req.get("type", 0))
    if t not in (1, 2):
        sim.message("error", codes.WELD_REFUSED, "WELD_CURVOL_DIRECTSET: type must be 1 (current) or 2 (voltage)", "类型须为1或2", robot=req.robot)
        return
    st.handop["newCurrent" if t == 1 else "newVoltage"] = _num(req.get("value"))
    st.save_weld()
    _handop_push(sim)


def weld_state(sim) -> dict:
    from . import runner

    st = crafts(sim)
    st.arc_by_job = {r for r in st.arc_by_job if runner.is_running(sim, r)}
    st.arc_changed()
    on = st.arc_on()
    run_time = 0.0
    for r in getattr(sim, "robots", {1: None}):
        ctl = getattr(sim, "_job_runs", {}).get(r)
        if ctl is not None and ctl.run is not None:
            run_time = max(run_time, ctl.run.elapsed())
    arc = st.arc_seconds()
    base = max(run_time, time.monotonic() - st._first)
    return {
        "pistolSwitch": 1 if on else 0,
        "arcingSuccess": 1 if on else 0,
        "handWireFeed": 1 if st.handop["feedWire"] else 0,
        "weldCurrent": float(st.handop["newCurrent"]) if on else 0.0,
        "weldVoltage": float(st.handop["newVoltage"]) if on else 0.0,
        "weldRunTime": round(arc, 3),
        "weldRunDutyRatio": round(100.0 * arc / base, 3) if base > 0 else 0.0,
    }


@handles("WELDSTATE_INQUIRE")
def _weld_state(sim, req):
    sim.reply(req, "WELDSTATE_RESPOND", weld_state(sim))


def job_arc(sim, robot: int, on: bool) -> None:
    """ARCON / ARCOF from a running job (called by the runner)."""
    st = crafts(sim)
    if on:
        st.arc_by_job.add(robot)
    else:
        st.arc_by_job.discard(robot)
    st.arc_changed()
    sim.push("WELDSTATE_RESPOND", weld_state(sim))
