"""Motion: jogging, interpolated moves and the tick loop that integrates them.

Public API (used by the pendant-facing handlers and by the job runner in jobs.py)::

    await sim.motion.move_joint(robot, joints, speed_pct=10, acc_pct=100)       # joint space
    await sim.motion.move_joint_to_pose(robot, pose, speed_pct, acc_pct=100)    # MOVJ to a Cartesian point
    await sim.motion.move_linear(robot, pose, speed_mm_s, acc_pct=100)          # straight TCP line
    await sim.motion.move_circular(robot, via_pose, end_pose, speed_mm_s, acc_pct=100)
    sim.motion.stop(robot=None)            # stop everything (None: all robots); pending moves raise MotionStopped
    sim.motion.is_moving(robot=None)
    sim.motion.position(robot, coord)      # [6 values] in joint/base/tool/user terms (degrees, mm)
    sim.motion.to_joints(robot, pos, coord)  # target in any frame -> joints (raises MotionError)

Joints are in degrees (mm for a prismatic axis) and include external axes after the robot's;
poses are ``[x, y, z, A, B, C]`` (mm, degrees) of the current tool's TCP in the base frame.
Every move needs the robot's servo running (3); moves raise ``MotionError(text_en, text_zh)`` when
refused (unreachable, beyond a soft limit, servo not running, robot busy) and ``MotionStopped`` (a
``MotionError``) when stopped before the end. Cancelling the awaiting task stops the robot.
"""

from __future__ import annotations

import asyncio
import logging
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

from .kinematics import IKError, Kinematics, build_kinematics, inverse, mat_mul, mat_to_pose, pose_to_mat, rot_axis, rotvec_between
from .state import COORD_CART, COORD_JOINT, COORD_TOOL, COORD_USER, INCH_STEPS, MODE_TEACH, SERVO_RUNNING, RobotState

if TYPE_CHECKING:  # pragma: no cover
    from .server import Simulator

log = logging.getLogger("pendant.sim.motion")

#: Cartesian jog is capped around 250 mm/s on real controllers (docs/protocol.md).
CART_JOG_CAP = 250.0
#: Rotational jog speed in deg/s per mm/s of Cartesian jog speed (250 mm/s ~ 90 deg/s).
ROT_PER_MM = 0.36


class MotionError(Exception):
    """A move or jog that cannot be done; carries the operator text in English and Chinese."""

    def __init__(self, text_en: str, text_zh: str | None = None):
        super().__init__(text_en)
        self.text_en = text_en
        self.text_zh = text_zh or text_en

    def text(self, language: str = "en") -> str:
        return self.text_zh if language.startswith("zh") else self.text_en


class MotionStopped(MotionError):
    """The move was stopped before it reached its target (stop, servo off, pendant lost...)."""


def smooth(u: float) -> float:
    """Smoothstep 3u^2-2u^3: zero velocity at both ends, peak velocity 1.5x the mean."""
    if u <= 0:
        return 0.0
    if u >= 1:
        return 1.0
    return u * u * (3 - 2 * u)


def profile_time(length: float, vmax: float, amax: float) -> float:
    """Duration of a smoothstep move of ``length`` under peak speed ``vmax`` and acceleration ``amax``."""
    if length <= 1e-9:
        return 0.0
    t = 1.5 * length / max(vmax, 1e-6)
    if amax > 0:
        t = max(t, math.sqrt(6 * length / amax))
    return t


@dataclass
class _JogAxis:
    axis: int
    direction: int
    deadline: float
    inch: bool = False
    vel: float = 0.0  # current speed (deg/s or mm/s), ramps up with the jog acceleration


class _Trajectory:
    def __init__(self, robot: int, kind: str, duration: float, at: Callable[[float], list[float]], end: list[float]):
        self.robot = robot
        self.kind = kind
        self.duration = duration
        self.at = at  # s in [0, 1] -> joints
        self.end = end
        self.t0: float | None = None
        self.future: asyncio.Future = asyncio.get_running_loop().create_future()
        #: a held move (hold-to-run): its identity and the jog watchdog's deadline (None: runs to the end)
        self.held: object | None = None
        self.deadline: float | None = None


#: ``_latched`` key of a held move (jog axes are ints): a refused or finished held move stays
#: latched while its refreshes keep coming, like a refused jog press.
HELD = "held"


class MotionEngine:
    TICK = 0.01  # 100 Hz while something moves; the loop sleeps on an event when idle

    def __init__(self, sim: "Simulator"):
        self.sim = sim
        self._kin: dict[int, Kinematics] = {}
        self._jogs: dict[int, dict[int, _JogAxis]] = {}
        self.stops = 0  #: counts stop() calls (see Request.stops)
        #: presses that were refused or stopped (limit, singularity): robot -> axis -> (direction, deadline).
        #: Refreshes of such a press stay silent and motionless until it is released (0x2902 or a gap
        #: longer than the watchdog), so a held key gives one warning, not twenty a second.
        self._latched: dict[int, dict[int, tuple[int, float]]] = {}
        self._traj: dict[int, _Trajectory] = {}
        self._wake = asyncio.Event()
        self._task: asyncio.Task | None = None
        # figures for bench/bench_sim.py
        self.ticks = 0
        self.tick_seconds = 0.0

    # lifecycle ------------------------------------------------------------------------------------------
    def start(self) -> None:
        if self._task is None:
            self._task = asyncio.get_running_loop().create_task(self._run(), name="sim-motion")

    async def close(self) -> None:
        self.stop()
        if self._task is not None:
            self._task.cancel()
            try:
                await self._task
            except asyncio.CancelledError:
                pass
            self._task = None

    # kinematics -----------------------------------------------------------------------------------------
    def kin(self, robot: int) -> Kinematics:
        k = self._kin.get(robot)
        if k is None:
            r = self.sim.robot(robot)
            k = build_kinematics(r.robot_type, r.dh, r.upside_down)
            self._kin[robot] = k
        # limits may change at any time (0x3B01): always take the current ones
        k.limits = self.sim.robot(robot).limits()[: k.axes]
        return k

    def invalidate(self, robot: int | None = None) -> None:
        """Forget cached kinematics (after a DH change)."""
        if robot is None:
            self._kin.clear()
        else:
            self._kin.pop(robot, None)

    def tcp(self, robot: int, joints: list[float] | None = None):
        r = self.sim.robot(robot)
        return self.kin(robot).fk_mat((joints or r.joints)[: r.axes], r.tool_frame())

    def position(self, robot: int, coord: int) -> list[float]:
        """Current position: joints (coord 0) or TCP pose in base (1), tool (2: base pose), user (3)."""
        r = self.sim.robot(robot)
        if coord == COORD_JOINT:
            return list(r.joints)
        t = self.tcp(robot)
        if coord == COORD_USER:
            t = mat_mul(inverse(pose_to_mat(r.user_frame())), t)
        return mat_to_pose(t)

    def to_joints(self, robot: int, pos: list[float], coord: int, *, seed: list[float] | None = None) -> list[float]:
        """Joints for a target given in joint (0), Cartesian/tool (1, 2) or user (3) terms."""
        r = self.sim.robot(robot)
        pos = [float(x) for x in pos]
        if coord == COORD_JOINT:
            n = r.all_axes
            joints = list(r.joints)
            for i, v in enumerate(pos[:n]):
                joints[i] = v
            if r.robot_type == "R_SCARA" and len(pos) >= 6 and r.all_axes == 4:
                joints = pos[:4]  # clients send six values for four axes
            self._check_limits(r, joints)
            return joints
        if len(pos) < 6:
            raise MotionError(f"a Cartesian target needs 6 values, got {len(pos)}", f"笛卡尔目标需要6个数值，收到{len(pos)}个")
        t = pose_to_mat(pos[:6])
        if coord == COORD_USER:
            t = mat_mul(pose_to_mat(r.user_frame()), t)
        k = self.kin(robot)
        try:
            q = k.ik_mat(t, list(seed or r.joints)[: r.axes], r.tool_frame())
        except IKError as exc:
            raise MotionError(f"target unreachable: {exc}", f"目标点不可达：{exc}") from None
        joints = q + list(r.joints[r.axes :])
        # external axes ride along from any extra values
        for i, v in enumerate(pos[6 : 6 + r.external_axes]):
            joints[r.axes + i] = v
        return joints

    def _check_limits(self, r: RobotState, joints: list[float]) -> None:
        for i, (lo, hi) in enumerate(r.limits()):
            if i < len(joints) and not lo - 1e-6 <= joints[i] <= hi + 1e-6:
                raise MotionError(
                    f"axis {i + 1} target {joints[i]:.3f} is beyond its soft limit [{lo:g}, {hi:g}]",
                    f"轴{i + 1}目标{joints[i]:.3f}超出软限位[{lo:g}, {hi:g}]",
                )

    # state ----------------------------------------------------------------------------------------------
    def is_moving(self, robot: int | None = None) -> bool:
        if robot is None:
            return bool(self._traj) or any(self._jogs.values())
        return robot in self._traj or bool(self._jogs.get(robot))

    def is_jogging(self, robot: int) -> bool:
        return bool(self._jogs.get(robot))

    def stop(self, robot: int | None = None, reason: str = "stop") -> None:
        """Stop jogs and moves at once; a pending move's awaiter gets MotionStopped."""
        robots = list(self.sim.robots) if robot is None else [robot]
        self.stops += 1
        for ri in robots:
            if self._jogs.get(ri):
                log.info("robot %d: jog stopped (%s)", ri, reason)
                self._jogs[ri] = {}
            tr = self._traj.pop(ri, None)
            if tr is not None:
                log.info("robot %d: %s move stopped (%s)", ri, tr.kind, reason)
                if not tr.future.done():
                    tr.future.set_exception(MotionStopped(f"motion stopped: {reason}", f"运动已停止：{reason}"))
                    tr.future.exception()  # mark retrieved: nobody may be awaiting a pendant move
            r = self.sim.robots.get(ri)
            if r is not None:
                r.velocity = [0.0] * r.all_axes
                r.accel = [0.0] * r.all_axes

    # moves ----------------------------------------------------------------------------------------------
    def _ready_for_move(self, robot: int) -> RobotState:
        r = self.sim.robot(robot)
        if r.servo != SERVO_RUNNING:
            raise MotionError(
                f"robot {robot}: servo is not running (status {r.servo})",
                f"机器人{robot}：伺服未运行（状态{r.servo}）",
            )
        if robot in self._traj:
            raise MotionError(f"robot {robot} is already executing a move", f"机器人{robot}正在运动")
        if self._jogs.get(robot):
            raise MotionError(f"robot {robot} is jogging", f"机器人{robot}正在点动")
        return r

    def watchdog_deadline(self) -> float:
        """When a jog axis or a held move refreshed now stops if no refresh follows."""
        return asyncio.get_running_loop().time() + self.sim.config.jog_timeout

    async def _execute(self, tr: _Trajectory, on_start: Callable[[], None] | None = None, held: object | None = None) -> None:
        if held is not None:
            # hold-to-run: the move lives only while the pendant keeps resending it (see hold())
            tr.held, tr.deadline = held, self.watchdog_deadline()
        if on_start is not None:
            on_start()
        if tr.duration <= 0:
            self.sim.robot(tr.robot).joints = list(tr.end)
            return
        self._traj[tr.robot] = tr
        self._wake.set()
        try:
            await asyncio.shield(tr.future)
        except asyncio.CancelledError:
            # the awaiting job was cancelled: a robot must never keep moving on its own
            if self._traj.get(tr.robot) is tr:
                self.stop(tr.robot, "cancelled")
            raise

    async def move_joint(self, robot: int, joints: list[float], speed_pct: float = 10.0, acc_pct: float = 100.0, *, on_start: Callable[[], None] | None = None, held: object | None = None) -> None:
        """Joint-interpolated move to ``joints`` (degrees); all axes start and arrive together."""
        r = self._ready_for_move(robot)
        target = self.to_joints(robot, joints, COORD_JOINT)
        pct = max(0.1, min(100.0, float(speed_pct))) / 100.0
        apct = max(1.0, min(100.0, float(acc_pct or 100))) / 100.0
        start = list(r.joints)
        duration = 0.0
        for i, (a, b) in enumerate(zip(start, target)):
            ax = r.axis[i]
            duration = max(duration, profile_time(abs(b - a), ax.max_vel * pct, ax.max_acc * apct))

        def at(s: float) -> list[float]:
            return [a + (b - a) * s for a, b in zip(start, target)]

        await self._execute(_Trajectory(robot, "joint", duration, at, target), on_start, held)

    async def move_joint_to_pose(self, robot: int, pose: list[float], speed_pct: float = 10.0, acc_pct: float = 100.0, coord: int = COORD_CART, *, on_start: Callable[[], None] | None = None) -> None:
        """MOVJ to a Cartesian target: IK once, then a joint-space move."""
        self._ready_for_move(robot)
        joints = self.to_joints(robot, pose, coord)
        await self.move_joint(robot, joints, speed_pct, acc_pct, on_start=on_start)

    def _cart_path(self, robot: int, r: RobotState, kind: str, length: float, rot_deg: float, speed: float, acc_pct: float, pose_at: Callable[[float], list[list[float]]]):
        speed = max(0.1, min(float(speed), r.cart_max_vel))
        acc = r.cart_max_acc * max(1.0, min(100.0, float(acc_pct or 100))) / 100.0
        rot_speed = max(10.0, min(180.0, speed * 0.5))
        duration = max(profile_time(length, speed, acc), profile_time(rot_deg, rot_speed, rot_speed * 4))
        k = self.kin(robot)
        tool = r.tool_frame()
        ext = list(r.joints[r.axes :])
        # check the whole path before moving: an unreachable segment is refused, not half-run
        seed = list(r.joints[: r.axes])
        samples = max(8, min(200, int(length / 5) + int(rot_deg / 3)))
        end_joints = seed
        worst = 0.0  # the largest (joint speed needed / rated speed) along the path
        for i in range(1, samples + 1):
            try:
                q = k.ik_mat(pose_at(i / samples), seed, tool, max_iter=30)
            except IKError as exc:
                raise MotionError(
                    f"{kind} move unreachable at {100 * i // samples}% of the path: {exc}",
                    f"{'直线' if kind == 'linear' else '圆弧'}运动在路径{100 * i // samples}%处不可达：{exc}",
                ) from None
            if duration > 0:
                # smoothstep peaks at 1.5x the mean speed
                for j in range(r.axes):
                    need = abs(q[j] - seed[j]) * samples * 1.5 / duration
                    worst = max(worst, need / max(r.axis[j].max_vel, 1e-6))
            seed = q
            end_joints = q
        if worst > 25.0:
            raise MotionError(
                f"{kind} move passes through a singularity (a joint would need {worst:.0f}x its rated speed): use MOVJ",
                f"{'直线' if kind == 'linear' else '圆弧'}运动经过奇异点：请使用关节运动",
            )
        if worst > 1.0:
            duration *= worst  # like a controller: slow the whole move so no joint exceeds its rated speed
        state = {"q": list(r.joints[: r.axes])}

        def at(s: float) -> list[float]:
            q = k.ik_mat(pose_at(s), state["q"], tool, max_iter=20)
            state["q"] = q
            return q + ext

        return _Trajectory(robot, kind, duration, at, end_joints + ext)

    async def move_linear(self, robot: int, pose: list[float], speed_mm_s: float, acc_pct: float = 100.0, *, on_start: Callable[[], None] | None = None, held: object | None = None) -> None:
        """Straight-line TCP move to ``pose`` (base frame) at ``speed_mm_s``; orientation slerped."""
        r = self._ready_for_move(robot)
        t0 = self.tcp(robot)
        t1 = pose_to_mat([float(x) for x in pose[:6]])
        p0 = [t0[i][3] for i in range(3)]
        p1 = [t1[i][3] for i in range(3)]
        d = [b - a for a, b in zip(p0, p1)]
        length = math.sqrt(sum(x * x for x in d))
        rv = rotvec_between(t0, t1)
        ang = math.sqrt(sum(x * x for x in rv))
        axis = [x / ang for x in rv] if ang > 1e-12 else [0.0, 0.0, 1.0]

        def pose_at(s: float):
            rot = rot_axis(axis, math.degrees(ang) * s)
            m = mat_mul(rot, [row[:3] + [0.0] for row in t0[:3]] + [[0.0, 0.0, 0.0, 1.0]])
            for i in range(3):
                m[i][3] = p0[i] + d[i] * s
            return m

        tr = self._cart_path(robot, r, "linear", length, math.degrees(ang), speed_mm_s, acc_pct, pose_at)
        await self._execute(tr, on_start, held)

    async def move_circular(self, robot: int, via_pose: list[float], end_pose: list[float], speed_mm_s: float, acc_pct: float = 100.0, *, on_start: Callable[[], None] | None = None) -> None:
        """Circular arc through ``via_pose`` to ``end_pose`` (base frame); orientation slerped start->end."""
        r = self._ready_for_move(robot)
        t0 = self.tcp(robot)
        p0 = [t0[i][3] for i in range(3)]
        p1 = [float(x) for x in via_pose[:3]]
        t2 = pose_to_mat([float(x) for x in end_pose[:6]])
        p2 = [t2[i][3] for i in range(3)]
        a = _sub(p1, p0)
        b = _sub(p2, p0)
        n = _cross(a, b)
        nn = _dot(n, n)
        if nn < 1e-6 * max(1.0, _dot(a, a) * _dot(b, b)):
            raise MotionError("circular move: the three points are on one line (or coincide)", "圆弧运动：三点共线或重合")
        # circumcentre of p0, p1, p2
        c_off = _scale(_add(_scale(_cross(b, n), _dot(a, a)), _scale(_cross(n, a), _dot(b, b))), 1 / (2 * nn))
        c = _add(p0, c_off)
        radius = math.sqrt(_dot(c_off, c_off))
        u = _scale(_sub(p0, c), 1 / radius)
        nhat = _scale(n, 1 / math.sqrt(nn))
        v = _cross(nhat, u)

        def angle_of(p):
            w = _sub(p, c)
            th = math.atan2(_dot(w, v), _dot(w, u))
            return th if th >= 0 else th + 2 * math.pi

        total = angle_of(p2)
        length = radius * total
        rv = rotvec_between(t0, t2)
        ang = math.sqrt(sum(x * x for x in rv))
        axis = [x / ang for x in rv] if ang > 1e-12 else [0.0, 0.0, 1.0]

        def pose_at(s: float):
            th = total * s
            p = _add(c, _add(_scale(u, radius * math.cos(th)), _scale(v, radius * math.sin(th))))
            rot = rot_axis(axis, math.degrees(ang) * s)
            m = mat_mul(rot, [row[:3] + [0.0] for row in t0[:3]] + [[0.0, 0.0, 0.0, 1.0]])
            for i in range(3):
                m[i][3] = p[i]
            return m

        tr = self._cart_path(robot, r, "circular", length, math.degrees(ang), speed_mm_s, acc_pct, pose_at)
        await self._execute(tr, on_start)

    # jogging --------------------------------------------------------------------------------------------
    def jog_check(self, robot: int, axis: int) -> MotionError | None:
        """Why a jog of ``axis`` cannot start now, or None."""
        sim = self.sim
        r = sim.robot(robot)
        if sim.mode != MODE_TEACH:
            return MotionError(
                f"jog refused: the controller is in {('teach', 'remote', 'run')[sim.mode]} mode; jogging needs teach mode",
                f"点动被拒绝：当前为{('示教', '远程', '运行')[sim.mode]}模式，点动需要示教模式",
            )
        if r.servo != SERVO_RUNNING:
            why = {0: "stopped", 1: "ready but the deadman is not held", 2: "in error (fault reset first)"}.get(r.servo, str(r.servo))
            why_zh = {0: "伺服停止", 1: "伺服就绪但未按下使能", 2: "伺服错误（请先清除报警）"}.get(r.servo, str(r.servo))
            return MotionError(f"jog refused: robot {robot} servo is {why}", f"点动被拒绝：机器人{robot}{why_zh}")
        if robot in self._traj:
            return MotionError(f"jog refused: robot {robot} is executing a move", f"点动被拒绝：机器人{robot}正在运动")
        if axis >= 8:
            if axis - 8 >= r.external_axes:
                return MotionError(
                    f"jog refused: external axis {axis} is not configured (robot {robot} has {r.external_axes})",
                    f"点动被拒绝：外部轴{axis}未配置",
                )
            return None
        if not 1 <= axis <= 7:
            return MotionError(f"jog refused: no axis {axis}", f"点动被拒绝：没有轴{axis}")
        if r.coord == COORD_JOINT:
            if axis > r.axes:
                return MotionError(f"jog refused: robot {robot} has {r.axes} axes, no J{axis}", f"点动被拒绝：机器人{robot}只有{r.axes}个轴")
        else:
            if axis == 7:
                return MotionError(f"jog refused: robot {robot} has no psi (7th) axis", f"点动被拒绝：机器人{robot}没有psi轴")
            if r.robot_type == "R_SCARA" and axis in (4, 5):
                return MotionError("jog refused: a SCARA cannot rotate about X or Y", "点动被拒绝：SCARA不能绕X或Y旋转")
        return None

    def _latch(self, robot: int, axis, direction) -> None:
        self._latched.setdefault(robot, {})[axis] = (direction, self.watchdog_deadline())

    # held moves (hold-to-run: go to a point) --------------------------------------------------------------
    def hold(self, robot: int, held: object) -> bool:
        """A refresh of the held move ``held`` (the pendant resends it while the key is held):
        True when that move is running (its watchdog deadline moves on) or latched (refused or
        arrived, and refreshed within the watchdog): the refresh is then absorbed."""
        tr = self._traj.get(robot)
        if tr is not None and tr.held is not None:
            if tr.held != held:
                return False
            tr.deadline = self.watchdog_deadline()
            return True
        latched = self._latched.get(robot, {})
        hold = latched.get(HELD)
        if hold is not None:
            if hold[0] == held and asyncio.get_running_loop().time() <= hold[1]:
                latched[HELD] = (held, self.watchdog_deadline())
                return True
            latched.pop(HELD, None)
        return False

    def latch_held(self, robot: int, held: object) -> None:
        """Refreshes of ``held`` stay silent and motionless until it is released."""
        self._latch(robot, HELD, held)

    def stop_held(self, robot: int, reason: str = "released") -> None:
        """Stop a held move of ``robot`` (any 0x2902 releases it) and forget its latch."""
        self._latched.get(robot, {}).pop(HELD, None)
        tr = self._traj.get(robot)
        if tr is not None and tr.held is not None:
            self.stop(robot, reason)

    def jog(self, robot: int, axis: int, direction: int) -> MotionError | None:
        """Start or refresh a jog (one 0x2901). Returns the refusal, or None."""
        now = asyncio.get_running_loop().time()
        deadline = self.watchdog_deadline()
        latched = self._latched.get(robot, {})
        hold = latched.get(axis)
        if hold is not None:
            if hold[0] == direction and now <= hold[1]:
                latched[axis] = (direction, deadline)  # still the refused/stopped press
                return None
            latched.pop(axis, None)
        err = self.jog_check(robot, axis)
        if err is not None:
            self._latch(robot, axis, direction)
            return err
        r = self.sim.robot(robot)
        jogs = self._jogs.setdefault(robot, {})
        held = jogs.get(axis)
        if held is not None and held.direction == direction:
            held.deadline = deadline  # a refresh while held: no new inching step
            return None
        inch = INCH_STEPS.get(r.speed)
        jogs[axis] = _JogAxis(axis, direction, deadline, inch=inch is not None)
        if inch is not None:
            err = self._inch(robot, r, axis, direction, inch)
            if err is not None:
                jogs.pop(axis, None)
                self._latch(robot, axis, direction)
                return err
        self._wake.set()
        return None

    def jog_stop(self, robot: int, axis: int | None = None) -> None:
        latched = self._latched.get(robot)
        if latched:
            if axis is None:
                latched.clear()
            else:
                latched.pop(axis, None)
        jogs = self._jogs.get(robot)
        if not jogs:
            return
        if axis is None:
            jogs.clear()
        else:
            jogs.pop(axis, None)
        if not jogs:
            r = self.sim.robot(robot)
            r.velocity = [0.0] * r.all_axes
            r.accel = [0.0] * r.all_axes

    def _inch(self, robot: int, r: RobotState, axis: int, direction: int, step: float) -> MotionError | None:
        if axis >= 8 or r.coord == COORD_JOINT:
            i = axis - 8 + r.axes if axis >= 8 else axis - 1
            q = list(r.joints)
            q[i] += direction * step
            lo, hi = r.axis[i].neg_limit, r.axis[i].pos_limit
            if not lo - 1e-9 <= q[i] <= hi + 1e-9:
                return self._limit_warning(robot, i, lo if q[i] < lo else hi)
            r.joints = q
            return None
        lin = [0.0, 0.0, 0.0]
        ang = [0.0, 0.0, 0.0]
        (lin if axis <= 3 else ang)[(axis - 1) % 3] = direction * step
        return self._cart_step(robot, r, lin, ang)

    def _limit_warning(self, robot: int, i: int, limit: float) -> MotionError:
        err = MotionError(
            f"robot {robot} J{i + 1} reached its soft limit ({limit:g}): motion stopped",
            f"机器人{robot}轴{i + 1}到达软限位（{limit:g}），运动停止",
        )
        return err

    def _frame_rotation(self, robot: int, r: RobotState):
        if r.coord == COORD_TOOL:
            return self.tcp(robot)
        if r.coord == COORD_USER:
            return pose_to_mat(r.user_frame())
        return None  # base

    def _cart_step(self, robot: int, r: RobotState, lin: list[float], ang: list[float], dt: float | None = None) -> MotionError | None:
        """Move the TCP by ``lin`` mm and rotate it by ``ang`` deg (about the jog frame's axes).

        With ``dt`` (continuous jog), a joint that would have to exceed its rated speed means the TCP is
        near a singularity: the jog stops there instead of whipping the wrist around."""
        f = self._frame_rotation(robot, r)
        if f is not None:
            lin = [sum(f[i][k] * lin[k] for k in range(3)) for i in range(3)]
            ang = [sum(f[i][k] * ang[k] for k in range(3)) for i in range(3)]
        t = self.tcp(robot)
        mag = math.sqrt(sum(x * x for x in ang))
        if mag > 1e-12:
            rot = rot_axis([x / mag for x in ang], mag)
            p = [t[i][3] for i in range(3)]
            t = mat_mul(rot, [row[:3] + [0.0] for row in t[:3]] + [[0.0, 0.0, 0.0, 1.0]])
            for i in range(3):
                t[i][3] = p[i]
        for i in range(3):
            t[i][3] += lin[i]
        k = self.kin(robot)
        try:
            q = k.ik_mat(t, r.joints[: r.axes], r.tool_frame(), max_iter=12, check_limits=False)
        except IKError as exc:
            return MotionError(
                f"robot {robot}: cannot move further ({exc}, near a singularity or the edge of reach): motion stopped",
                f"机器人{robot}：无法继续运动（{exc}，接近奇异点或工作空间边界），运动停止",
            )
        for i, (lo, hi) in enumerate(r.limits()[: r.axes]):
            if not lo - 1e-9 <= q[i] <= hi + 1e-9:
                return self._limit_warning(robot, i, lo if q[i] < lo else hi)
        # a big joint jump for a tiny Cartesian step means we are at a singularity
        too_fast = dt is not None and any(
            abs(a - b) > r.axis[i].max_vel * dt * 1.2 for i, (a, b) in enumerate(zip(q, r.joints[: r.axes]))
        )
        if too_fast or max(abs(a - b) for a, b in zip(q, r.joints)) > 10.0:
            return MotionError(
                f"robot {robot}: singular position, Cartesian jog stopped; jog in joint frame",
                f"机器人{robot}：奇异位置，笛卡尔点动停止；请使用关节坐标点动",
            )
        r.joints = q + r.joints[r.axes :]
        return None

    # the tick loop --------------------------------------------------------------------------------------
    async def _run(self) -> None:
        loop = asyncio.get_running_loop()
        last = loop.time()
        while True:
            if not self.is_moving():
                await self._wake.wait()
                self._wake.clear()
                last = loop.time()
                continue
            await asyncio.sleep(self.TICK)
            now = loop.time()
            dt = min(now - last, 0.1)
            last = now
            t_start = time.perf_counter()
            for robot in list(self._traj) + [ri for ri, j in self._jogs.items() if j and ri not in self._traj]:
                try:
                    self._step(robot, now, dt)
                except Exception:  # a bug in one step must not leave the robot moving
                    log.exception("motion step failed for robot %d", robot)
                    self.stop(robot, "internal error")
                    self.sim.message("error", 9001, f"robot {robot}: internal motion error, motion stopped", f"机器人{robot}：内部运动错误，运动停止", robot=robot)
            self.ticks += 1
            self.tick_seconds += time.perf_counter() - t_start

    def _step(self, robot: int, now: float, dt: float) -> None:
        r = self.sim.robot(robot)
        prev = list(r.joints)
        tr = self._traj.get(robot)
        if tr is not None and tr.deadline is not None and now > tr.deadline:
            # the jog watchdog, for a held move: no refresh in time means the operator let go
            log.info("robot %d: held %s move stopped by the watchdog (no refresh in %.2fs)", robot, tr.kind, self.sim.config.jog_timeout)
            self.stop(robot, f"released (no refresh within {self.sim.config.jog_timeout:g} s)")
            return
        if tr is not None:
            if tr.t0 is None:
                tr.t0 = now - dt
            u = (now - tr.t0) / tr.duration
            if u >= 1.0:
                r.joints = list(tr.end)
                self._traj.pop(robot, None)
                if not tr.future.done():
                    tr.future.set_result(None)
            else:
                try:
                    r.joints = tr.at(smooth(u))
                except IKError as exc:
                    self._traj.pop(robot, None)
                    if not tr.future.done():
                        tr.future.set_exception(MotionError(f"path unreachable: {exc}", f"路径不可达：{exc}"))
                        tr.future.exception()
        else:
            self._step_jog(robot, r, now, dt)
        if not self.is_moving(robot):
            # Arrived (or the jog ended on its own): at rest. The last step's difference is not a
            # speed the motors keep (0x2A05/0x2A07 showed -0.54 rpm after a go-home for good).
            r.velocity = [0.0] * r.all_axes
            r.accel = [0.0] * r.all_axes
            return
        vel = [(a - b) / dt for a, b in zip(r.joints, prev)] if dt > 0 else [0.0] * r.all_axes
        r.accel = [(a - b) / dt for a, b in zip(vel, r.velocity)] if dt > 0 else [0.0] * r.all_axes
        r.velocity = vel

    def _step_jog(self, robot: int, r: RobotState, now: float, dt: float) -> None:
        jogs = self._jogs.get(robot) or {}
        for axis, j in list(jogs.items()):
            if now > j.deadline:
                # the watchdog: no 0x2901 refresh in time means the operator let go (or the link died)
                log.info("robot %d: jog axis %d stopped by the watchdog (no refresh in %.2fs)", robot, axis, self.sim.config.jog_timeout)
                jogs.pop(axis, None)
        if not jogs:
            return
        pct = max(1, min(100, r.speed)) / 100.0
        lin = [0.0, 0.0, 0.0]
        ang = [0.0, 0.0, 0.0]
        err: MotionError | None = None
        cart_speed = min(r.jog_rect_speed * pct, CART_JOG_CAP, r.cart_max_vel)
        for axis, j in list(jogs.items()):
            if j.inch:
                continue
            joint_axis = axis >= 8 or r.coord == COORD_JOINT
            if joint_axis:
                i = axis - 8 + r.axes if axis >= 8 else axis - 1
                ap = r.axis[i]
                vmax = ap.jog_speed * pct
                j.vel = min(vmax, j.vel + ap.jog_acc * dt)
                q = r.joints[i] + j.direction * j.vel * dt
                lo, hi = ap.neg_limit, ap.pos_limit
                if q > hi or q < lo:
                    r.joints[i] = hi if q > hi else lo
                    jogs.pop(axis, None)
                    self._latch(robot, axis, j.direction)
                    err = self._limit_warning(robot, i, r.joints[i])
                else:
                    r.joints[i] = q
            else:
                vmax = cart_speed if axis <= 3 else cart_speed * ROT_PER_MM
                acc = r.jog_rect_acc if axis <= 3 else r.jog_rect_acc * ROT_PER_MM
                j.vel = min(vmax, j.vel + acc * dt)
                (lin if axis <= 3 else ang)[(axis - 1) % 3] += j.direction * j.vel * dt
        if any(lin) or any(ang):
            e = self._cart_step(robot, r, lin, ang, dt)
            if e is not None:
                for axis in [a for a in jogs if a < 8]:
                    self._latch(robot, axis, jogs.pop(axis).direction)
                err = e
        if err is not None:
            log.info("%s", err.text_en)
            self.sim.message("warning", 4001, err.text_en, err.text_zh, robot=robot)


def _sub(a, b):
    return [x - y for x, y in zip(a, b)]


def _add(a, b):
    return [x + y for x, y in zip(a, b)]


def _scale(a, k):
    return [x * k for x in a]


def _dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
