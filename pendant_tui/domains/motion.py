"""The motion domain: the robot's status and motion state, and the intents that move it.

State: servo, mode, deadman, speed, frame/tool/user, run status, job and line, the robot
(number, type, limits, external axes), positions and soft limits, motor figures, counters, the
silence/freeze watch of the position answers, direct moves (go home). Polls "positions",
"motor", "counters" and "state". Intents: jog, servo, deadman, mode, speed, frames, robot, go
home, stop a job; ``expected`` (what was just asked for) and ``jog_block_reason``.

``store.motion`` is this domain; the store's own methods of the same names delegate here.
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass, field
from typing import Any

from ..axes import state_layout
from ..state import SPEED_STEPS, Conn
from .base import C, Domain, Poll, first, floats, num


@dataclass
class MotionState:
    """``None`` = not known (yet)."""

    version: str | None = None
    robot_count: int | None = None
    robot: int = 1  # current robot
    multi_robot_mode: int | None = None
    robot_type: Any = None
    controller_limits: dict | None = None  # 0x2E0C as received
    external_axes: dict[int, int] = field(default_factory=dict)  # robot -> external axes (0x2E16 syncSum)
    mode: int | None = None  # 0 teach, 1 remote, 2 run
    servo: int | None = None  # 0 stop, 1 ready, 2 error, 3 running
    deadman: int | None = None  # 0 off, 1 on
    speed: int | None = None  # 1..100 %, 101..103 inching
    coord: int | None = None  # 0 joint, 1 Cartesian, 2 tool, 3 user
    tool: int | None = None
    user: int | None = None
    run_status: int | None = None  # 0 stop, 1 pause, 2 run
    job: str | None = None
    line: int | None = None
    positions: dict[int, list[float]] = field(default_factory=dict)  # coord -> values
    positions_at: float | None = None  # time.monotonic() of the last position answer
    # Connected, but position answers overdue (more than 3 poll periods): the monotonic time of the
    # last answer; None while answers come. ``stale`` is true meanwhile (the link may stay up until
    # the heartbeat timeout, but nothing shown is live).
    silent_since: float | None = None
    # Position answers come but have not changed for more than 3 poll periods while the controller's
    # motor speeds (0x2A05, answered since) say something moves: the monotonic time of the last
    # change; None otherwise. ``stale`` is true meanwhile.
    frozen_since: float | None = None
    # A direct move the pendant started ("home"), while the controller runs it: what is moving when
    # run_status says "running" and no program was started. None otherwise.
    direct_move: str | None = None
    soft_limits: dict[int, tuple[float, float]] = field(default_factory=dict)  # axis -> (neg, pos)
    motor_speed: list[float] | None = None  # 0x2A05 vel
    motor_speed_max: list[float] | None = None
    torque: list[float] | None = None  # 0x2A07 torq
    torque_max: list[float] | None = None
    motor_load: list[float] | None = None  # 0x2A0B motorOverload: load % per robot axis
    cycle_count: int | None = None
    cycle_total: int | None = None
    run_time: float | None = None

    @property
    def inching(self) -> bool:
        return self.speed is not None and self.speed > 100


class MotionDomain(Domain):
    NAME = "motion"
    STATE = MotionState
    # The rates come from the config (``period``); these are the kinds, in the order they start.
    POLLS = {"positions": Poll(None), "motor": Poll(None), "counters": Poll(None), "state": Poll(None)}

    def __init__(self, core) -> None:
        super().__init__(core)
        self.jog_commands_sent = 0
        self._homing = False
        self._direct_move_at = 0.0
        self._silenced = False  # ``stale`` was set because the position answers stopped (or froze)
        self._pos_changed_at = 0.0  # when the joint position last changed
        self._motor_at = 0.0  # when the last motor speed answer came
        self._pos_period = 0.0  # the positions poll period in force when the last poll ended
        self._load_misses = 0  # unanswered motor-load queries in a row on this connection
        self._asked: dict[str, tuple[Any, float, Any]] = {}  # field -> (value asked for, when, value then)

    # ---------------------------------------------------------------- connect, polls, link
    async def sync(self) -> None:
        """The connect-time queries of real pendants (docs/protocol.md), then the positions."""
        self._load_misses = 0
        first_batch = [
            ("VERSIONNUM_INQUIRE", {"version": ""}),
            ("ROBOT_SUM_INQUIRE", None),
            ("ROBOT_INQUIRE", None),
            ("ROBOT_TYPE_INQUIRE", None),
            ("CONTROLLER_LIMIT_INQUIRE", None),
            ("ROBOTTYPE_AXISMAP_INQUIRE", None),  # the external-axis count of each robot
            ("OPERATION_MODE_INQUIRE", None),
        ]
        await asyncio.gather(*(self.ask(n, p) for n, p in first_batch))
        r = {"robot": self.robot}  # the robot as ROBOT_INQUIRE just said
        per_robot = [
            ("SERVO_STATUS_INQUIRE", r),
            ("DEADMAN_STATUS_INQUIRE", None),
            ("SPEED_INQUIRE", r),
            ("COORD_MODE_INQUIRE", r),
            ("TOOLNUMBER_INQUIRE", r),
            ("USERCOORDINATE_INQUIRE", r),
            ("PROGRAMRUN_STATUS_INQUIRE", r),
            ("INSTRUCTION_SHOW_INQUIRE", {}),
            ("CYCLE_COUNT_INQUIRE", r),
            ("RUNNING_TIME_INQUIRE", r),
        ]
        await asyncio.gather(*(self.ask(n, p) for n, p in per_robot))
        await self._poll_positions()

    def period(self, kind: str, wanted: bool) -> float | None:
        p = self.core.config.poll
        if kind == "positions":
            return 1.0 / max(p.positions_hz, 0.5) if wanted else p.background_positions_s
        if kind == "motor":
            return 1.0 / max(p.telemetry_hz, 0.2) if wanted else None
        if kind == "counters":
            return 1.0 if wanted else None
        if kind == "state":
            return p.state_s
        return None

    async def poll(self, kind: str) -> None:
        r = {"robot": self.robot}
        if kind == "positions":
            # The period in force as this poll starts (the core computed the same just now).
            period = self.core._period(kind)
            await self._poll_positions()
            self._pos_period = period
        elif kind == "motor":
            await self.ask("CURRENTVEL_INQUIRE", r, timeout=1.0)
            await self.ask("CURRENTTORQ_INQUIR", r, timeout=1.0)
            if self._load_misses < 2:  # a controller that never answers it must not slow the motor poll
                ans = await self.ask("MOTOR_LOAD_", r, timeout=1.0)
                self._load_misses = 0 if ans is not None else self._load_misses + 1
        elif kind == "counters":
            await self.ask("CYCLE_COUNT_INQUIRE", r, timeout=1.0)
            await self.ask("RUNNING_TIME_INQUIRE", r, timeout=1.0)
            await self.ask("INSTRUCTION_SHOW_INQUIRE", {}, timeout=1.0)
        elif kind == "state":
            for n, p in (("SERVO_STATUS_INQUIRE", r), ("OPERATION_MODE_INQUIRE", None), ("DEADMAN_STATUS_INQUIRE", None), ("PROGRAMRUN_STATUS_INQUIRE", r)):
                await self.ask(n, p, timeout=1.0)

    def live_tasks(self) -> list:
        return [self._silence_watch(), self._read_limits()]

    def link_lost(self) -> None:
        self.set("silent_since", None)
        self.set("frozen_since", None)
        self.set("direct_move", None)
        self._silenced = False

    def stop(self) -> list[tuple[str, Any]]:
        """A go-home or a running program stops with STOP_JOB_RUN (jogs: the core's JOG stop)."""
        if self._homing or self.state.run_status in (1, 2):
            return [("STOP_JOB_RUN", {"robot": self.robot})]
        return []

    def stopped(self) -> None:
        """STOP went out: no direct move is running any more, and no go-home needs a job stop."""
        if self.state.direct_move is not None:
            self.set("direct_move", None)
            self.flush()
        self._homing = False

    async def _poll_positions(self) -> None:
        robot = self.robot
        coords = [0, 1]
        if self.state.coord == 3:  # the tool frame (2) is answered with the base pose: nothing new
            coords.append(3)
        for coord in coords:  # one at a time: the replies all use the same word
            await self.ask("CURRENTPOS_INQUIRE", {"robot": robot, "coord": coord}, timeout=1.0)

    async def _read_limits(self) -> None:
        # Only the robot's own joints (0x3B02 knows no external axis: a SCARA's "J5" was E1).
        joints = [a.joint for a in state_layout(self.core.state, 0) if a.joint is not None]
        for axis in joints:
            ans = await self.ask("JOINTPARAMETER_INQUIRE", {"AxisNum": axis, "robot": self.robot}, timeout=0.7)
            if ans is None:
                break  # controller does not answer this: limits stay unknown
        self.flush()

    async def _silence_watch(self) -> None:
        """Position answers overdue for more than 3 poll periods: mark everything stale at once
        (``silent_since``), not only when the heartbeat timeout drops the link. An answer clears it
        (``position`` handler)."""
        stalls: list[tuple[float, float]] = []  # (from, to): when this loop itself could not run
        while True:
            s = self.state
            period = self.core._period("positions") or 1.0
            # A page that just asked for the fast rate: the slower period is in force until a
            # poll under the new one has ended.
            limit = 3 * max(period, self._pos_period)
            last = s.positions_at
            now = time.monotonic()
            # Silence is counted while this pendant could listen: while its own loop stalled (a
            # loaded machine) it could neither ask nor read, so that time is no silence.
            stalls = [(a, b) for a, b in stalls if b > now - 4 * limit]
            stalled = sum(max(0.0, b - max(a, last)) for a, b in stalls) if last is not None else 0.0
            if last is not None and s.silent_since is None and now - last - stalled > limit:
                self.set("silent_since", last)
                self._mark_silenced()
            changed = self._pos_changed_at
            if (
                s.frozen_since is None
                and s.silent_since is None
                and last is not None
                and last - changed > limit  # answers kept coming, unchanged, for 3 periods...
                and self._motor_at > changed + period  # ...a motor answer well after the last change
                and last > self._motor_at  # (and a position answer after that one, still unchanged)
                and _moving(s.motor_speed)  # says the motors turn
            ):
                self.set("frozen_since", changed)
                self._mark_silenced()
            nap = min(period / 4, 0.05)
            due = time.monotonic() + nap
            await asyncio.sleep(nap)
            woke = time.monotonic()
            if woke - due > 0.02:
                stalls.append((due, woke))

    def _mark_silenced(self) -> None:
        if not self.core.state.stale:
            self._silenced = True
            self.core._set("stale", True)
        self.flush()

    def _unsilence(self) -> None:
        """Answers (or changing positions, or motors at rest) are back: live again."""
        s = self.state
        if s.silent_since is None and s.frozen_since is None and self._silenced:
            self._silenced = False
            if self.core.state.conn is Conn.CONNECTED:
                self.core._set("stale", False)

    def silent_for(self) -> float | None:
        """Seconds since the last position answer while the answers are overdue, else None."""
        since = self.state.silent_since
        return None if since is None else time.monotonic() - since

    # ---------------------------------------------------------------- inbound
    def handlers(self):
        h: dict = {}
        st = lambda: self.state  # noqa: E731 (the state object may be replaced)

        def field_handler(fieldname: str, *keys: str, robot_scoped: bool = True, kind=int):
            def fn(p, _code, _raw):
                if robot_scoped and self.for_other_robot(p):
                    return
                v = num(first(p, *keys), kind)
                if v is not None:
                    self.set(fieldname, v)

            return fn

        h[C("SERVO_STATUS_RESPOND")] = field_handler("servo", "status")
        h[C("OPERATION_MODE_RESPOND")] = field_handler("mode", "mode", robot_scoped=False)
        h[C("COORD_MODE_RESPOND")] = field_handler("coord", "coord")
        h[C("DEADMAN_STATUS_RESPOND")] = field_handler("deadman", "deadman", robot_scoped=False)
        h[C("SPEED_RESPOND")] = field_handler("speed", "speed")
        h[C("TOOLNUMBER_RESPOND")] = field_handler("tool", "curToolNum", "toolNum")
        h[C("USERCOORDINATE_RESPOND")] = field_handler("user", "curUserNum", "userNum")
        run_status = field_handler("run_status", "status", "runStatus", "state")

        def run_status_and_home(p, code, raw):
            before = st().run_status
            run_status(p, code, raw)
            now_rs = st().run_status
            if now_rs == 0:
                self._homing = False  # a go-home (or job) has ended: STOP needs no job stop any more
            if st().direct_move is not None:
                # The move ran and ended; or it never started (refused) and this run is something else.
                ended = before == 2 and now_rs != 2
                other = now_rs == 2 and before != 2 and time.monotonic() - self._direct_move_at > 3.0
                if ended or other:
                    self.set("direct_move", None)

        h[C("PROGRAMRUN_STATUS_RESPOND")] = run_status_and_home
        h[C("ROBOT_SUM_RESPOND")] = field_handler("robot_count", "sum", robot_scoped=False)

        def version(p, _c, raw):
            v = p.get("version") if p else (raw if isinstance(raw, str) else None)
            if v is not None:
                self.set("version", str(v))

        h[C("VERSIONNUM_RESPOND")] = version

        def robot(p, _c, _r):
            rb = num(p.get("robot"))
            if rb:
                self.set("robot", rb)
            md = num(p.get("mode"))
            if md is not None:
                self.set("multi_robot_mode", md)

        h[C("ROBOT_RESPOND")] = robot

        def robot_type(p, _c, _r):
            self.set("robot_type", first(p, "type", "robotType"))

        h[C("ROBOT_TYPE_RESPOND")] = robot_type

        def limits(p, _c, _r):
            self.set("controller_limits", p)
            n = num(p.get("robotsum"))
            if n and st().robot_count is None:
                self.set("robot_count", n)

        h[C("CONTROLLER_LIMIT_RESPOND")] = limits

        def axis_map(p, _c, _r):
            robots = p.get("robot")
            if not isinstance(robots, list):
                return
            counts = {}
            for i, r in enumerate(robots, start=1):
                n = num(r.get("syncSum")) if isinstance(r, dict) else None
                if n is not None and n >= 0:
                    counts[i] = n
            self.set("external_axes", counts)

        h[C("ROBOTTYPE_AXISMAP_RESPOND")] = axis_map

        def line(p, _c, _r):
            if self.for_other_robot(p):
                return
            job = first(p, "jobname", "jobName")
            if job is not None:
                self.set("job", str(job))
            n = num(first(p, "num", "line"))
            if n is not None:
                self.set("line", n)

        h[C("INSTRUCTION_COMPLETION")] = line
        h[C("INSTRUCTION_SHOW_RESPOND")] = line

        def position(p, _c, _r):
            if self.for_other_robot(p):
                return
            pos = floats(p.get("pos"))
            if pos is None:
                return
            s = st()
            coord = num(p.get("coord"), default=-1)
            if coord == -1:
                coord = s.coord if s.coord is not None else 0
            old = s.positions.get(coord)
            now = time.monotonic()
            s.positions_at = now
            if coord == 0 and old != pos:
                self._pos_changed_at = now
                self.set("frozen_since", None)
            self.set("silent_since", None)  # answering again
            self._unsilence()
            if old != pos:
                s.positions = {**s.positions, coord: pos}
                self.touch("positions")

        h[C("CURRENTPOS_RESPOND")] = position

        def joint_params(p, _c, _r):
            j = p.get("Joint", p)
            if isinstance(j, list):
                j = j[0] if j else {}
            if not isinstance(j, dict):
                return
            axis = num(j.get("AxisNum"))
            lo, hi = num(j.get("NegSWLimit"), float), num(j.get("PosSWLimit"), float)
            if axis and lo is not None and hi is not None and hi > lo:
                s = st()
                s.soft_limits = {**s.soft_limits, axis: (lo, hi)}
                self.touch("soft_limits")

        h[C("JOINTPARAMETER_RESPOND")] = joint_params

        def vel(p, _c, _r):
            self._motor_at = time.monotonic()
            self.set("motor_speed", floats(p.get("vel")))
            if st().frozen_since is not None and not _moving(st().motor_speed):
                self.set("frozen_since", None)  # at rest: unchanged positions are right
                self._unsilence()
            self.set("motor_speed_max", floats(p.get("maxVel")))

        h[C("CURRENTVEL_RESPOND")] = vel

        def torq(p, _c, _r):
            self.set("torque", floats(p.get("torq")))
            self.set("torque_max", floats(p.get("maxTorq")))

        h[C("CURRENTTORQ_RESPON")] = torq

        def load(p, _c, _r):
            if not self.for_other_robot(p):
                self.set("motor_load", floats(first(p, "motorOverload", "load")))

        h[C("MOTOR_LOAD__2A0B")] = load

        def cycle(p, _c, _r):
            if self.for_other_robot(p):
                return
            self.set("cycle_count", num(p.get("count")))
            self.set("cycle_total", num(p.get("index")))

        h[C("CYCLE_COUNT_RESPOND")] = cycle

        def runtime(p, _c, _r):
            if not self.for_other_robot(p):
                self.set("run_time", num(p.get("time"), float))

        h[C("RUNNING_TIME_RESPOND")] = runtime
        return h

    # ---------------------------------------------------------------- intents
    def jog(self, axis: int, direction: int) -> bool:
        """Start (or keep alive) a jog of one axis. The caller (the jog engine) re-sends it.
        An axis the robot does not have in the current frame is never sent (False)."""
        if all(a.wire != axis for a in state_layout(self.core.state)):
            return False
        self.jog_commands_sent += 1
        return self.queue("JOG_OPERATION_MOVE", {"axis": int(axis), "direction": 1 if direction > 0 else -1})

    def jog_stop(self, axis: int | None = None) -> bool:
        return self.queue("JOG_OPERATION_STOP", {"axis": int(axis)} if axis else {})

    def _ask_for(self, name: str, value: Any, ok: bool) -> bool:
        if ok:
            self._asked[name] = (value, time.monotonic(), getattr(self.state, name))
        return ok

    def expected(self, name: str, within: float = 1.5) -> Any:
        """A state field as it will be: the value just asked for (``set_mode``, ``set_servo_ready``,
        ``set_deadman``) until the controller answers (or ``within`` s pass), else the known value.
        Keys typed in quick succession (m, v, b) are checked against what the previous ones asked for."""
        asked = self._asked.get(name)
        now_value = getattr(self.core.state, name)
        if asked is not None and time.monotonic() - asked[1] < within and now_value == asked[2]:
            return asked[0]
        return now_value

    def set_servo_ready(self) -> bool:
        return self._ask_for("servo", 1, self.queue("SERVO_STATUS_SET", {"robot": self.robot, "status": 1}))

    def set_servo_off(self) -> bool:
        return self._ask_for("servo", 0, self.queue("SERVO_STATUS_SET", {"robot": self.robot, "status": 0}))

    def set_deadman(self, on: bool) -> bool:
        return self._ask_for("deadman", 1 if on else 0, self.queue("DEADMAN_STATUS_SET", {"deadman": 1 if on else 0}))

    def set_mode(self, mode: int) -> bool:
        return self._ask_for("mode", int(mode), self.queue("OPERATION_MODE_SET", {"mode": int(mode)}))

    def set_speed(self, speed: int) -> bool:
        return self.queue("SPEED_SET", {"robot": self.robot, "speed": int(speed)})

    def speed_step(self, delta: int) -> bool:
        """Move through SPEED_STEPS (inching 0.001 -> 0.1, then 1..100 %)."""
        cur = self.state.speed
        if cur is None:
            return False
        order = list(SPEED_STEPS)
        if cur in order:
            i = order.index(cur)
        else:  # a % value between the steps
            i = max((k for k, s in enumerate(order) if s <= 100 and s <= cur), default=3)
            if delta < 0 and order[i] < cur:
                i += 1
        i = min(max(i + delta, 0), len(order) - 1)
        return self.set_speed(order[i])

    def set_coord(self, coord: int) -> bool:
        return self.queue("COORD_MODE_SET", {"robot": self.robot, "coord": int(coord)})

    def cycle_coord(self) -> bool:
        return self.set_coord(((self.state.coord or 0) + 1) % 4)

    def set_tool(self, number: int) -> bool:
        return self.queue("TOOLNUMBER_SWITCH", {"robot": self.robot, "curToolNum": int(number)})

    def set_user(self, number: int) -> bool:
        return self.queue("USERCOORDINATE_SWITCH", {"robot": self.robot, "userNum": int(number)})

    def select_robot(self, robot: int) -> bool:
        return self.queue("ROBOT_SWITCH", {"mode": self.state.multi_robot_mode or 0, "robot": int(robot)})

    def go_home(self) -> bool:
        """Motion: only call after the operator confirmed; STOP (stop_all) ends it."""
        ok = self.queue("GO_HOME", {"robot": self.robot, "type": 0})
        self._homing = ok
        if ok:  # what the status bar and the Jog page show while the controller says "running"
            self._direct_move_at = time.monotonic()
            self.set("direct_move", "home")
            self.flush()
        return ok

    def stop_job(self) -> bool:
        return self.queue("STOP_JOB_RUN", {"robot": self.robot})

    def jog_block_reason(self) -> str | None:
        """Why jogging is impossible now (an i18n id ``why.*``), or None when it is possible."""
        s = self.core.state
        if s.wrong_generation is not None:
            return "why.wrong_generation"
        if not s.connected or s.conn is Conn.LOST:
            return "why.disconnected"
        if s.no_answer:
            return "why.no_answer"
        if s.silent_since is not None:
            return "why.silent"
        if s.frozen_since is not None:
            return "why.frozen"
        if s.stale or s.conn is Conn.SYNCING:
            return "why.syncing"
        if s.mode != 0:
            return "why.not_teach"
        if s.run_status == 2:
            return "why.moving_home" if s.direct_move == "home" else "why.program_running"
        if s.servo == 2:
            return "why.servo_error"
        if s.servo == 0 or s.servo is None:
            return "why.servo_stop"
        if s.deadman != 1:
            return "why.deadman_off"
        if s.servo != 3:
            return "why.servo_not_running"
        return None


def _moving(motor_speed: list[float] | None) -> bool:
    """Motor speeds (rpm) that say something moves (not the noise of a motor at rest)."""
    return bool(motor_speed) and any(abs(v) > 0.5 for v in motor_speed)
