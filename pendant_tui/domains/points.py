"""The points domain: global points, global variables, a chosen job's points and local variables,
tool frames 0-9 and user frames 0-9, and the calibration wizards' state (docs/points-and-frames.md).

The controller is the truth: every edit is sent, then read back with its INQUIRE, and the state
shows what the controller answered (``Outcome.readback``), never what was sent. A refusal comes
as a controller message (error/warning) between the SET and the read-back; the intent returns
its text (``Outcome.reason``). Payloads are built and checked by the protocol models before
anything is sent (``Outcome.field`` names the field of a refused value).

Replies of an unexpected shape: what can be read is kept, the rest is listed in ``pt_problems``
(and the page shows how many), never an exception out of a handler or an intent.
"""

from __future__ import annotations

import asyncio
import logging
import time
from dataclasses import dataclass, field
from typing import Any

from protocol.instructions import Instruction
from protocol.models import (
    GlobalPositionSet,
    GlobalVariantSet,
    ModifyValueVar,
    RobotInstruction,
    ToolParameter,
    UserAnnotation,
    UserParameter,
)
from protocol.models.base import PayloadError
from protocol.models.variables import var_type_of

from .base import Domain, first, floats, num

log = logging.getLogger(__name__)

VAR_PREFIX = {1: "GB", 2: "GI", 3: "GD", 4: "GS"}
LOCAL_PREFIX = {1: "B", 2: "I", 3: "D"}
FRAMES = range(10)  # tools 0-9, user frames 0-9
#: How far the job scan looks past the last point / variable it found (jobs number them in order).
JOB_SCAN_GAP = 8
JOB_SCAN_MAX = 999
MAX_PAGES = 200  # 0x5603 pages: a controller that keeps saying "next" is not followed forever


@dataclass
class Point:
    name: str
    coord: int = 0  # 0 joint, 1 base, 2 tool, 3 user
    configuration: int = 0
    values: list[float] = field(default_factory=list)
    note: str = ""
    tool: int | None = None
    user: int | None = None

    @property
    def defined(self) -> bool:
        return bool(self.values)


@dataclass
class Var:
    name: str
    vtype: int  # 1 bool, 2 int, 3 double, 4 string
    value: float = 0.0
    text: str | None = None  # GS variables
    note: str = ""


@dataclass
class Frame:
    num: int
    values: list[float] | None = None  # x y z A B C; None: not read / not defined
    note: str = ""
    defined: bool = True


@dataclass
class Outcome:
    """What an intent did: ``ok``; the controller's values after it (``readback``); why not
    (``reason``, the controller's words or ours) and which field (``field``)."""

    ok: bool
    reason: str = ""
    field: str | None = None
    readback: Any = None


@dataclass
class PointsState:
    gpoints: dict[str, Point] = field(default_factory=dict)
    gpoints_read: bool = False  # the list was read at least once on this link
    gvars: dict[str, Var] = field(default_factory=dict)
    tools: dict[int, Frame] = field(default_factory=dict)
    users: dict[int, Frame] = field(default_factory=dict)
    job_name: str = ""  # the job whose points / variables are shown ("" none)
    job_points: dict[str, Point] = field(default_factory=dict)
    job_vars: dict[str, Var] = field(default_factory=dict)
    job_names: list[str] = field(default_factory=list)  # job names of this robot (0x5532)
    tool_marks: dict[int, list[int]] = field(default_factory=dict)  # tool -> 7 marks
    user_marks: dict[int, dict[str, bool]] = field(default_factory=dict)  # user -> {O, X, Y}
    cal_result: dict | None = None  # the last 0x3804 / 0x3C02 answer
    goto_target: str | None = None  # the point a held go-to moves to (None: none)
    pt_problems: list[str] = field(default_factory=list)  # parts of replies that could not be read
    pt_busy: str = ""  # what is being read now ("" nothing)


class PointsDomain(Domain):
    NAME = "points"
    STATE = PointsState
    POLLS: dict = {}

    def __init__(self, core) -> None:
        super().__init__(core)
        self._cal_waiter: asyncio.Future | None = None
        self._goto_at = 0.0

    # ---------------------------------------------------------------- inbound
    def handlers(self):
        from protocol.catalog import CATALOG

        C = CATALOG.code
        return {
            C("GLOBAL_POSITION_RESPOUND"): self._on_point,
            C("GLOBAL_VARIANT_RESPOUND"): self._on_var,
            C("TOOLPARAMETER_RESPOND"): self._on_tool,
            C("USERPOSDATA_RESPOND"): self._on_user,
            C("USERANNOTATION_RESPOND"): self._on_user_note,
            C("TOOLCALIBRATION_RESULT"): self._on_cal_result,
            C("TOOL_CALIBRATION_MARK_RESPOND"): self._on_tool_marks,
        }

    def _problem(self, text: str) -> None:
        log.warning("points: %s", text)
        self.state.pt_problems = [*self.state.pt_problems, text][-50:]
        self.touch("pt_problems")

    def _point_from(self, name: str, wire: Any, note: Any = "", tool: Any = None, user: Any = None) -> Point | None:
        vals = floats(wire)
        if vals is None:
            self._problem(f"point {name}: values {wire!r} are not numbers")
            return None
        if not vals:
            return Point(name)
        if len(vals) < 3:
            self._problem(f"point {name}: {len(vals)} values, expected [coord, configuration, values...]")
            return None
        coord = int(vals[0]) if int(vals[0]) in (0, 1, 2, 3) else 0
        return Point(name, coord, int(vals[1]), vals[2:], str(note or ""), num(tool), num(user))

    def _on_point(self, p: dict, _c, _raw) -> None:
        if self.for_other_robot(p):
            return
        name = str(p.get("posName") or "").strip().upper()
        if not name:
            self._problem(f"0x5606 without a point name: {p!r}"[:200])
            return
        pt = self._point_from(name, p.get("posValue", []), p.get("posNote", ""), p.get("tool"), p.get("user"))
        if pt is None:
            return
        pts = dict(self.state.gpoints)
        if pt.defined:
            pts[name] = pt
        else:
            pts.pop(name, None)
        self.set("gpoints", pts)

    def _var_from(self, item: Any, vtype: int) -> Var | None:
        if not isinstance(item, dict) or not item.get("varName"):
            self._problem(f"variable entry {item!r} has no name"[:200])
            return None
        name = str(item["varName"]).strip().upper()
        value = num(item.get("varValue", 0), float, None)
        if value is None and vtype != 4:
            self._problem(f"variable {name}: value {item.get('varValue')!r} is not a number")
            value = 0.0
        text = item.get("varString")
        return Var(name, vtype, value or 0.0, None if text is None else str(text), str(item.get("varNote") or ""))

    def _on_var(self, p: dict, _c, _raw) -> None:
        vtype = num(p.get("varType"))
        name = str(p.get("varName") or "").strip().upper()
        if not name:
            return
        if vtype not in VAR_PREFIX:
            vtype = var_type_of(name)
            if vtype is None:
                self._problem(f"variable {name}: unknown type {p.get('varType')!r}")
                return
        v = self._var_from(p, vtype)
        if v is not None:
            self.set("gvars", {**self.state.gvars, name: v})

    def _on_tool(self, p: dict, _c, _raw) -> None:
        n = num(p.get("toolNum"))
        tool = p.get("tool")
        if n not in FRAMES or not isinstance(tool, dict):
            self._problem(f"tool answer {p!r} is not a tool 0-9 with values"[:200])
            return
        vals = [num(tool.get(k), float, None) for k in ("x", "y", "z", "A", "B", "C")]
        if any(v is None for v in vals):
            self._problem(f"tool {n}: values {tool!r} are not all numbers"[:200])
        self.set("tools", {**self.state.tools, n: Frame(n, [v or 0.0 for v in vals], str(tool.get("note") or ""))})

    def _on_user(self, p: dict, _c, _raw) -> None:
        n = num(p.get("userNum"))
        if n not in FRAMES or str(p.get("inquire", "Calibration")) != "Calibration":
            return  # a calibration point's answer (O/X/Y): the wizard reads it from its reply
        vals = floats(p.get("pos"))
        old = self.state.users.get(n) or Frame(n)
        ok = bool(first(p, "status", default=True))
        if vals is None or (vals and len(vals) < 6):
            self._problem(f"user frame {n}: values {p.get('pos')!r} are not six numbers"[:200])
            vals = None
        self.set("users", {**self.state.users, n: Frame(n, vals[:6] if vals else None, old.note, ok and bool(vals))})

    def _on_user_note(self, p: dict, _c, _raw) -> None:
        n = num(p.get("userNum"))
        if n not in FRAMES:
            return
        old = self.state.users.get(n) or Frame(n, None, "", False)
        self.set("users", {**self.state.users, n: Frame(n, old.values, str(p.get("note") or ""), old.defined)})

    def _on_cal_result(self, p: dict, _c, _raw) -> None:
        self.set("cal_result", dict(p))
        w = self._cal_waiter
        if w is not None and not w.done():
            w.set_result(dict(p))

    def _on_tool_marks(self, p: dict, _c, _raw) -> None:
        pass  # read from the reply by the caller (the reply names no tool)

    # ---------------------------------------------------------------- sync and link
    # No connect-time queries: every store would pay for them before it is live. The Positions
    # page reads what it shows when it opens (``read_points``, ``read_vars``, ``read_frames``).

    def link_lost(self) -> None:
        self.set("gpoints_read", False)
        self.set("goto_target", None)
        w = self._cal_waiter
        if w is not None and not w.done():
            w.set_result(None)

    def stop(self) -> list[tuple[str, Any]]:
        # A held go-to moves like a jog: the jog stop ends it at once (docs/points-and-frames.md).
        if self.state.goto_target is not None:
            self.set("goto_target", None)
            return [("JOG_OPERATION_STOP", {})]
        return []

    # ---------------------------------------------------------------- helpers
    def _errors_since(self, t0: float) -> list[str]:
        """The controller's refusals (error / warning messages) heard since ``t0`` (epoch s)."""
        out = []
        for m in reversed(list(self.core.messages)):  # oldest first: the recent ones are at the end
            if m.time < t0:
                break
            if m.severity in ("error", "warning"):
                out.append(m.text)
        return out[::-1]

    async def _set_then_read(self, set_name: str, payload: Any, read_name: str, read_payload: Any) -> tuple[Any, list[str]]:
        """Send a SET (no reply of its own), then its INQUIRE: (the read-back, refusals heard)."""
        t0 = time.time()
        await self.ask(set_name, payload)  # the core sends a word without a reply and returns None
        back = await self.ask(read_name, read_payload)
        return back, self._errors_since(t0)

    @staticmethod
    def _strict(model: type, data: dict) -> tuple[Any, Outcome | None]:
        try:
            return model.strict(data), None
        except PayloadError as exc:
            problems = list(getattr(exc, "problems", []) or [])
            if problems:
                fld, msg = problems[0]
                return None, Outcome(False, f"{fld}: {msg}", fld)
            return None, Outcome(False, str(exc))

    def _link_down(self) -> Outcome | None:
        if not self.core.state.connected:
            from ..i18n import t

            return Outcome(False, t("why.disconnected"))
        return None

    # ---------------------------------------------------------------- global points
    async def read_points(self) -> Outcome:
        """Every global point of this robot: every page of 0x5603 (``start``/``next``)."""
        if (down := self._link_down()) is not None:
            return down
        self.set("pt_busy", "points")
        self.flush()
        out: dict[str, Point] = {}
        start: str | None = None
        try:
            for _ in range(MAX_PAGES):
                req = {"robot": self.robot} if start is None else {"robot": self.robot, "start": start}
                page = await self.ask("GLOBAL_ALLPOSITION_INQUIRE", req, timeout=5.0)
                if not isinstance(page, dict):
                    return Outcome(False, _t("pts.err.no_list"))
                points = page.get("globalPosition")
                if not isinstance(points, dict):
                    self._problem(f"0x5603 globalPosition is {type(points).__name__}, not a table")
                    points = {}
                notes = page.get("note") if isinstance(page.get("note"), dict) else {}
                tools = page.get("tool") if isinstance(page.get("tool"), dict) else {}
                users = page.get("user") if isinstance(page.get("user"), dict) else {}
                for name, wire in points.items():
                    key = str(name).strip().upper()
                    pt = self._point_from(key, wire, notes.get(name, ""), tools.get(name), users.get(name))
                    if pt is not None and pt.defined:
                        out[key] = pt
                nxt = page.get("next")
                if not nxt or str(nxt) == start:
                    break
                start = str(nxt)
            self.set("gpoints", out)
            self.set("gpoints_read", True)
            return Outcome(True, readback=out)
        finally:
            self.set("pt_busy", "")
            self.flush()

    async def read_point(self, name: str) -> Point | None:
        back = await self.ask("GLOBAL_POSITION_INQUIRE", {"robot": self.robot, "posName": name})
        if not isinstance(back, dict):
            return None
        key = str(back.get("posName") or name).strip().upper()
        return self._point_from(key, back.get("posValue", []), back.get("posNote", ""), back.get("tool"), back.get("user"))

    def point_payload(self, name: str, coord: int, values: list[float], note: str = "", *, configuration: int | None = None,
                      tool: int | None = None, user: int | None = None) -> dict:
        data: dict[str, Any] = {"robot": self.robot, "posName": name, "coord": coord, "pos": values, "note": note}
        if configuration is not None:
            data["configuration"] = configuration
        if tool is not None and coord != 0:
            data["tool"] = tool
        if user is not None and coord == 3:
            data["user"] = user
        return data

    def frame_problem(self, data: dict) -> Outcome | None:
        """A Cartesian point in a tool / user frame that is not defined: refused before sending."""
        from ..i18n import t

        coord = data.get("coord", 0)
        tool, user = data.get("tool"), data.get("user")
        if coord != 0 and tool not in (None, 0):
            f = self.state.tools.get(tool)
            if f is not None and f.values is not None and not any(f.values):
                return Outcome(False, t("pts.err.tool_undefined", n=tool), "tool")
        if coord == 3 and user not in (None, 0):
            f = self.state.users.get(user)
            if f is not None and not f.defined:
                return Outcome(False, t("pts.err.user_undefined", n=user), "user")
        return None

    async def set_point(self, data: dict) -> Outcome:
        """0x5604 with a wire dict (GlobalPositionSet), read back with 0x5605."""
        if (down := self._link_down()) is not None:
            return down
        model, bad = self._strict(GlobalPositionSet, data)
        if bad is not None:
            return bad
        coord, tool, user = data.get("coord", 0), data.get("tool"), data.get("user")
        if coord != 0 and tool not in (None, 0) and tool not in self.state.tools:
            await self.ask("TOOLPARAMETER_INQUIRE", {"toolNum": tool}, timeout=1.0)  # known before judging
        if coord == 3 and user not in (None, 0) and user not in self.state.users:
            await self.ask("USERPOSDATA_INQUIRE", {"userNum": user, "inquire": "Calibration"}, timeout=1.0)
        bad = self.frame_problem(data)
        if bad is not None:
            return bad
        wire = model.wire_dict()
        name = str(wire["posName"]).upper()
        back, refusals = await self._set_then_read("GLOBAL_POSITION_SET", wire, "GLOBAL_POSITION_INQUIRE",
                                                   {"robot": self.robot, "posName": name})
        if not isinstance(back, dict):
            return Outcome(False, "; ".join(refusals) or _t("pts.err.no_answer"))
        key = str(back.get("posName") or name).strip().upper()
        pt = self._point_from(key, back.get("posValue", []), back.get("posNote", ""), back.get("tool"), back.get("user"))
        if pt is None:
            return Outcome(False, _t("pts.err.unreadable"), readback=back)
        pts = dict(self.state.gpoints)
        if pt.defined:
            pts[key] = pt
        else:
            pts.pop(key, None)
        self.set("gpoints", pts)
        self.flush()
        want = [float(x) for x in wire["pos"]]
        took = (not want and not pt.defined) or (pt.defined and len(pt.values) >= len(want)
                                                 and all(abs(a - b) < 1e-6 for a, b in zip(pt.values, want)) and pt.note == wire.get("note", ""))
        if refusals or not took:
            return Outcome(False, "; ".join(refusals) or "the controller did not take it", readback=pt)
        return Outcome(True, readback=pt)

    def learn_values(self) -> tuple[int, list[float]] | None:
        """(coord, values) of the current position in the current frame (tool frame: the base pose,
        which is what the controller reports there), or None when not known."""
        s = self.core.state
        coord = s.coord if s.coord in (0, 1, 2, 3) else 0
        src = 1 if coord == 2 else coord
        vals = s.positions.get(src)
        if not vals:
            return None
        n = max(6, len(vals)) if src == 0 else 6
        return (1 if coord == 2 else coord), list(vals[:n])

    async def learn_point(self, name: str, note: str | None = None) -> Outcome:
        """Record the current position into global point ``name`` (its note kept unless given)."""
        got = self.learn_values()
        if got is None or self.core.state.stale:
            from ..i18n import t

            return Outcome(False, t("pts.err.no_position"))
        coord, values = got
        old = self.state.gpoints.get(name.upper())
        s = self.core.state
        data = self.point_payload(name, coord, values, old.note if (note is None and old) else (note or ""),
                                  tool=s.tool if coord else None, user=s.user if coord == 3 else None)
        return await self.set_point(data)

    async def clear_point(self, name: str) -> Outcome:
        return await self.set_point({"robot": self.robot, "posName": name, "coord": 0, "pos": [], "note": ""})

    # ---------------------------------------------------------------- go to a point (held)
    def goto_payload(self, name: str) -> dict:
        # MOVJ at the speed the controller uses for a go-to: the current speed % (the instruction's
        # ParaV is not used: docs/points-and-frames.md)
        speed = self.core.state.speed if self.core.state.speed and self.core.state.speed <= 100 else 10
        return RobotInstruction(robot=self.robot, cmd=Instruction.move("MOVJ", name, speed)).wire_dict()

    def goto_send(self, name: str) -> bool:
        """Start / keep alive a held go-to (the hold engine re-sends it while the key repeats)."""
        self._goto_at = time.monotonic()
        if self.state.goto_target != name:
            self.set("goto_target", name)
            self.flush()
        return self.queue("GO_POSITION", self.goto_payload(name))

    def goto_stop(self) -> bool:
        was = self.state.goto_target
        self.set("goto_target", None)
        self.flush()
        # Sent even when nothing was held: a stop of nothing is harmless, a missed one is not.
        return self.queue("JOG_OPERATION_STOP", {}) or was is None

    def goto_refusal(self, name: str) -> str | None:
        """Why a go-to cannot start, before anything is sent: an i18n id (``why.*`` takes the
        page's ``key``, ``pts.err.undefined`` the point's ``name``), or None when it may."""
        s = self.core.state
        if not s.connected or s.stale:
            return "why.disconnected" if not s.connected else "why.syncing"
        if s.mode != 0:
            return "why.not_teach"
        if s.servo == 2:
            return "why.servo_error"
        if s.servo != 3:
            return "why.deadman_off" if s.servo == 1 and s.deadman != 1 else ("why.servo_stop" if s.servo in (0, None) else "why.servo_not_running")
        if s.run_status == 2 and self.state.goto_target is None:
            return "why.program_running"
        pt = self.state.gpoints.get(name.upper())
        if pt is None or not pt.defined:
            return "pts.err.undefined"
        return None

    # ---------------------------------------------------------------- global variables
    async def read_vars(self) -> Outcome:
        if (down := self._link_down()) is not None:
            return down
        out: dict[str, Var] = {}
        for vtype in VAR_PREFIX:
            start = None
            for _ in range(MAX_PAGES):
                req = {"varType": vtype} if start is None else {"varType": vtype, "start": start}
                page = await self.ask("GLOBAL_VARIANT_INQUIRE", req, timeout=5.0)
                if not isinstance(page, dict):
                    break
                items = page.get("varList")
                if not isinstance(items, list):
                    self._problem(f"0x5609 varList is {type(items).__name__}, not a list")
                    items = []
                for item in items:
                    v = self._var_from(item, vtype)
                    if v is not None:
                        out[v.name] = v
                nxt = page.get("next")
                if not nxt or str(nxt) == start:
                    break
                start = str(nxt)
        self.set("gvars", out)
        self.flush()
        return Outcome(True, readback=out)

    async def set_var(self, data: dict) -> Outcome:
        """0x5607 with a wire dict (GlobalVariantSet), read back with 0x560B."""
        if (down := self._link_down()) is not None:
            return down
        model, bad = self._strict(GlobalVariantSet, data)
        if bad is not None:
            return bad
        wire = model.wire_dict()
        name = str(wire["varName"]).upper()
        back, refusals = await self._set_then_read("GLOBAL_VARIANT_SET", wire, "GLOBAL_VARIANT_INQUIRE_560B",
                                                   {"varType": wire["varType"], "varName": name})
        if not isinstance(back, dict):
            return Outcome(False, "; ".join(refusals) or _t("pts.err.no_answer"))
        v = self._var_from({**back, "varName": back.get("varName") or name}, int(wire["varType"]))
        if v is None:
            return Outcome(False, _t("pts.err.unreadable"), readback=back)
        self.set("gvars", {**self.state.gvars, v.name: v})
        self.flush()
        if refusals:
            return Outcome(False, "; ".join(refusals), readback=v)
        return Outcome(True, readback=v)

    # ---------------------------------------------------------------- job points and variables
    async def read_jobs(self) -> list[str]:
        reply = await self.ask("JOBFILE_LIST_INQUIRE", None, timeout=5.0)
        names: list[str] = []
        parts = reply.get("parts", []) if isinstance(reply, dict) else []
        for part in parts if isinstance(parts, list) else []:
            if not isinstance(part, dict) or num(part.get("robot", 1)) != self.robot:
                continue
            for entry in part.get("jobfilelist") or []:
                name = entry.get("name") if isinstance(entry, dict) else entry
                if isinstance(name, str) and name:
                    names.append(name)
        self.set("job_names", sorted(set(names)))
        self.flush()
        return self.state.job_names

    def job_running(self) -> bool:
        s = self.core.state
        name = self.state.job_name.split(".")[0].upper()
        return bool(name) and s.run_status in (1, 2) and str(s.job or "").split(".")[0].upper() == name

    async def _job_point(self, job: str, name: str) -> Point | None:
        back = await self.ask("LOCAL_POS_P_VAR_INQUIRE", {"robot": self.robot, "varname": name, "jobname": job})
        if not isinstance(back, dict):
            return None
        return self._point_from(name, back.get("pos", []))

    async def _job_var(self, job: str, vtype: int, name: str) -> Var | None:
        back = await self.ask("LOCAL_POS_VALUE_VAR_INQUIRE", {"robot": self.robot, "vartype": vtype, "varname": name, "jobname": job})
        if not isinstance(back, dict) or not back.get("isExist"):
            return None
        value = num(back.get("value"), float)
        if value is None:
            self._problem(f"job variable {name}: value {back.get('value')!r} is not a number")
            return None
        return Var(name, vtype, value)

    async def read_job(self, job: str) -> Outcome:
        """The points P0001... and variables B/I/D001... of ``job``. The protocol has no list of a
        job's points: they are read one by one until JOB_SCAN_GAP names in a row are not there."""
        if (down := self._link_down()) is not None:
            return down
        stem = job.split(".")[0].strip()
        if not stem:
            return Outcome(False, _t("pts.err.no_job_name"), "jobName")
        self.set("pt_busy", "job")
        self.set("job_name", stem)
        self.flush()
        points: dict[str, Point] = {}
        variables: dict[str, Var] = {}
        try:
            miss, i = 0, 1
            while miss < JOB_SCAN_GAP and i <= JOB_SCAN_MAX:
                name = f"P{i:04d}"
                pt = await self._job_point(stem, name)
                if pt is not None and pt.defined:
                    points[name] = pt
                    miss = 0
                else:
                    miss += 1
                i += 1
            for vtype, prefix in LOCAL_PREFIX.items():
                miss, i = 0, 1
                while miss < JOB_SCAN_GAP and i <= JOB_SCAN_MAX:
                    name = f"{prefix}{i:03d}"
                    v = await self._job_var(stem, vtype, name)
                    if v is not None:
                        variables[name] = v
                        miss = 0
                    else:
                        miss += 1
                    i += 1
        finally:
            self.set("job_points", points)
            self.set("job_vars", variables)
            self.set("pt_busy", "")
            self.flush()
        return Outcome(True)

    async def set_job_point(self, name: str, coord: int, values: list[float], *, insert: bool = False) -> Outcome:
        """0x3125 (0x3124 when new) on the shown job, which is opened first; read back with 0x5612."""
        from ..i18n import t

        if (down := self._link_down()) is not None:
            return down
        job = self.state.job_name
        if not job:
            return Outcome(False, t("pts.err.no_job"))
        if self.job_running():
            return Outcome(False, t("pts.err.job_running", job=job))
        from protocol.models import PositionEdit

        model, bad = self._strict(PositionEdit, {"robotpos": {"key": name, "ctype": coord, "data": values}})
        if bad is not None:
            return bad
        t0 = time.time()
        await self.ask("JOBFILE_OPEN", {"robot": self.robot, "jobName": job})
        await self.ask("JOB_INSERT_POS" if insert else "JOB_MODIFY_POS", model.wire_dict())
        pt = await self._job_point(job, name)
        refusals = self._errors_since(t0)
        if pt is not None and pt.defined:
            self.set("job_points", {**self.state.job_points, name: pt})
            self.flush()
        if refusals or pt is None or not pt.defined or any(abs(a - b) > 1e-6 for a, b in zip(pt.values, values)):
            return Outcome(False, "; ".join(refusals) or "the controller did not take it", readback=pt)
        return Outcome(True, readback=pt)

    async def set_job_var(self, data: dict) -> Outcome:
        """0x3127 (ModifyValueVar) on the shown job, opened first; read back with 0x5618."""
        from ..i18n import t

        if (down := self._link_down()) is not None:
            return down
        job = self.state.job_name
        if not job:
            return Outcome(False, t("pts.err.no_job"))
        if self.job_running():
            return Outcome(False, t("pts.err.job_running", job=job))
        model, bad = self._strict(ModifyValueVar, data)
        if bad is not None:
            return bad
        wire = model.wire_dict()
        t0 = time.time()
        await self.ask("JOBFILE_OPEN", {"robot": self.robot, "jobName": job})
        await self.ask("JOB_MODIFY_VALUEVAR", wire)
        v = await self._job_var(job, int(wire["varType"]), str(wire["varName"]).upper())
        refusals = self._errors_since(t0)
        if v is not None:
            self.set("job_vars", {**self.state.job_vars, v.name: v})
            self.flush()
        if refusals or v is None or abs(v.value - float(wire["varValue"])) > 1e-9:
            return Outcome(False, "; ".join(refusals) or "the controller did not take it", readback=v)
        return Outcome(True, readback=v)

    # ---------------------------------------------------------------- tool and user frames
    async def read_frames(self) -> None:
        for n in FRAMES:
            await self.ask("TOOLPARAMETER_INQUIRE", {"toolNum": n}, timeout=1.0)
        for n in FRAMES:
            await self.ask("USERPOSDATA_INQUIRE", {"userNum": n, "inquire": "Calibration"}, timeout=1.0)
            await self.ask("USERANNOTATION_INQUIRE", {"userNum": n}, timeout=1.0)
        self.flush()

    async def set_tool(self, data: dict) -> Outcome:
        """0x3805 (ToolParameter wire dict), read back with 0x3806."""
        if (down := self._link_down()) is not None:
            return down
        model, bad = self._strict(ToolParameter, data)
        if bad is not None:
            return bad
        wire = model.wire_dict()
        back, refusals = await self._set_then_read("TOOLPARAMETER_SET", wire, "TOOLPARAMETER_INQUIRE", {"toolNum": wire["toolNum"]})
        if refusals or not isinstance(back, dict):
            return Outcome(False, "; ".join(refusals) or "no answer", readback=back)
        return Outcome(True, readback=back)

    async def set_user(self, num_: int, pos: list[float], note: str | None = None) -> Outcome:
        """0x3C07 (and 0x3C0D for the note), read back with 0x3C08 / 0x3C0E."""
        if (down := self._link_down()) is not None:
            return down
        model, bad = self._strict(UserParameter, {"userNum": num_, "pos": pos})
        if bad is not None:
            return bad
        nmodel = None
        if note is not None:
            nmodel, bad = self._strict(UserAnnotation, {"userNum": num_, "note": note})
            if bad is not None:
                return bad
        t0 = time.time()
        await self.ask("USERPARAMETER_SET", model.wire_dict())
        if nmodel is not None:
            await self.ask("USERANNOTATION_SET", nmodel.wire_dict())
            await self.ask("USERANNOTATION_INQUIRE", {"userNum": num_})
        back = await self.ask("USERPOSDATA_INQUIRE", {"userNum": num_, "inquire": "Calibration"})
        refusals = self._errors_since(t0)
        if refusals or not isinstance(back, dict):
            return Outcome(False, "; ".join(refusals) or "no answer", readback=back)
        return Outcome(True, readback=back)

    # ---------------------------------------------------------------- calibration
    async def tool_marks(self, tool: int) -> list[int]:
        back = await self.ask("TOOL_CALIBRATION_MARK_INQUIRE", {"toolNum": tool})
        marks = back.get("state") if isinstance(back, dict) else None
        vals = [1 if num(m) else 0 for m in marks] if isinstance(marks, list) else []
        vals = (vals + [0] * 7)[:7]
        self.set("tool_marks", {**self.state.tool_marks, tool: vals})
        self.flush()
        return vals

    async def record_tool_point(self, tool: int, point: int) -> Outcome:
        """0x3802: the robot's joints now become calibration point ``point`` (0-6) of ``tool``."""
        if (down := self._link_down()) is not None:
            return down
        t0 = time.time()
        back = await self.ask("TOOLCALIBRATION_INQUIRE", {"toolNum": tool, "pointNum": point})
        refusals = self._errors_since(t0)
        await self.tool_marks(tool)
        if refusals or not isinstance(back, dict):
            return Outcome(False, "; ".join(refusals) or _t("pts.err.no_answer"))
        return Outcome(True, readback=back)

    async def calibrate_tool(self, tool: int) -> Outcome:
        """0x3801: the controller computes and sets the tool; the old values are kept in the
        outcome (``readback["old"]``) so that the page can write them back if the operator declines."""
        if (down := self._link_down()) is not None:
            return down
        old = await self.ask("TOOLPARAMETER_INQUIRE", {"toolNum": tool})
        loop = asyncio.get_running_loop()
        self._cal_waiter = loop.create_future()
        t0 = time.time()
        await self.ask("TOOLCALIBRATION_SET", {"toolNum": tool})
        try:
            result = await asyncio.wait_for(self._cal_waiter, 5.0)
        except asyncio.TimeoutError:
            result = None
        finally:
            self._cal_waiter = None
        refusals = self._errors_since(t0)
        if not isinstance(result, dict):
            return Outcome(False, "; ".join(refusals) or "no result")
        info = {"result": result, "old": old.get("tool") if isinstance(old, dict) else None}
        if not result.get("result"):
            return Outcome(False, str(result.get("reason") or "; ".join(refusals) or "refused"), readback=info)
        await self.ask("TOOLPARAMETER_INQUIRE", {"toolNum": tool})
        return Outcome(True, readback=info)

    async def restore_tool(self, tool: int, old: dict) -> Outcome:
        return await self.set_tool({"toolNum": tool, "tool": old})

    async def user_marks(self, user: int) -> dict[str, bool]:
        marks = {}
        for which in "OXY":
            back = await self.ask("USERPOSDATA_INQUIRE", {"userNum": user, "inquire": which})
            marks[which] = bool(isinstance(back, dict) and back.get("status"))
        self.set("user_marks", {**self.state.user_marks, user: marks})
        self.flush()
        return marks

    async def record_user_point(self, user: int, which: str) -> Outcome:
        """0x3C03: the TCP now (base frame, current tool) becomes point O, X or Y of ``user``."""
        if (down := self._link_down()) is not None:
            return down
        t0 = time.time()
        back = await self.ask("USERCALIBRATION_RECORD", {"userNum": user, "inquire": which})
        refusals = self._errors_since(t0)
        await self.user_marks(user)
        if refusals or not isinstance(back, dict) or not back.get("status"):
            return Outcome(False, "; ".join(refusals) or "not recorded")
        return Outcome(True, readback=back)

    async def calibrate_user(self, user: int) -> Outcome:
        """0x3C01 from the recorded points; the old frame in ``readback["old"]`` as for tools."""
        if (down := self._link_down()) is not None:
            return down
        old = await self.ask("USERPOSDATA_INQUIRE", {"userNum": user, "inquire": "Calibration"})
        t0 = time.time()
        result = await self.ask("USERCALIBRATION_CALC", {"userNum": user}, timeout=5.0)
        refusals = self._errors_since(t0)
        if not isinstance(result, dict):
            return Outcome(False, "; ".join(refusals) or "no result")
        self.set("cal_result", dict(result))
        old_pos = floats(old.get("pos")) if isinstance(old, dict) and old.get("status") else None
        info = {"result": result, "old": old_pos}
        if not result.get("result"):
            return Outcome(False, str(result.get("reason") or "; ".join(refusals) or "refused"), readback=info)
        await self.ask("USERPOSDATA_INQUIRE", {"userNum": user, "inquire": "Calibration"})
        return Outcome(True, readback=info)

    async def restore_user(self, user: int, old: list[float] | None) -> Outcome:
        # A frame that was not defined before is written back as the identity (the base frame):
        # the protocol has no word that undefines a user frame.
        return await self.set_user(user, list(old[:6]) if old else [0.0] * 6)


#: The words of the outcomes this domain gives (the Positions page has the rest).
STRINGS: dict[str, tuple[str, str]] = {
    "pts.err.undefined": ("Cannot go to {name}: the point is not defined.", "无法移到 {name}：该点未定义。"),
    "pts.err.no_position": ("The current position is not known (not live): nothing recorded.", "当前位置未知（非实时）：未记录。"),
    "pts.err.no_job": ("No job chosen: press o.", "未选择作业：按 o。"),
    "pts.err.job_running": ("Job {job} is running: its points and variables are read-only.", "作业 {job} 正在运行：其点和变量只读。"),
    "pts.err.tool_undefined": ("tool {n} is not defined: set or calibrate it first", "工具 {n} 未定义：请先设置或标定"),
    "pts.err.user_undefined": ("user frame {n} is not defined: set or calibrate it first", "用户坐标 {n} 未定义：请先设置或标定"),
    "pts.err.no_list": ("no answer to the point list", "点列表无应答"),
    "pts.err.no_answer": ("no answer", "无应答"),
    "pts.err.unreadable": ("the controller's answer could not be read", "无法读取控制器的应答"),
    "pts.err.no_job_name": ("no job name", "没有作业名"),
}


def _t(key: str, **kw: Any) -> str:
    from ..i18n import t

    return t(key, **kw)


def _register() -> None:
    from .. import i18n

    for k, v in STRINGS.items():
        i18n.STRINGS.setdefault(k, v)


_register()
