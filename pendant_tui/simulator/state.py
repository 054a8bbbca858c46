"""Simulator state: robots, IO, and a small JSON persistence helper."""

from __future__ import annotations

import asyncio
import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

ROBOT_TYPES = ("R_GENERAL_6S", "R_SCARA")
#: The number the controller reports for a robot type in 0x2E03 (controller enumeration order).
ROBOT_TYPE_CODES = {"R_GENERAL_6S": 1, "R_SCARA": 2}

SERVO_STOP, SERVO_READY, SERVO_ERROR, SERVO_RUNNING = 0, 1, 2, 3
MODE_TEACH, MODE_REMOTE, MODE_RUN = 0, 1, 2
COORD_JOINT, COORD_CART, COORD_TOOL, COORD_USER = 0, 1, 2, 3
RUN_STOP, RUN_PAUSE, RUN_RUNNING = 0, 1, 2
INCH_STEPS = {101: 0.1, 102: 0.01, 103: 0.001}

MAX_TOOLS = 10  # tool 0 (flange) .. 9
MAX_USERS = 10  # user 0 (base) .. 9


def default_state_dir() -> Path:
    """The per-user data directory the CLI uses by default (XDG data home)."""
    base = os.environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return Path(base) / "pendant" / "sim"


@dataclass
class AxisParams:
    """One joint's limits and speeds (0x3B01 JOINTPARAMETER and 0x2604 JOG_JOINTPARAMETER)."""

    pos_limit: float
    neg_limit: float
    max_vel: float  # deg/s (mm/s for a prismatic axis): RatedVel
    max_acc: float  # deg/s^2: MaxAcc
    jog_speed: float  # deg/s at 100 %: 0x2604 MaxSpeed
    jog_acc: float  # deg/s^2: 0x2604 MaxAcc
    extra: dict[str, Any] = field(default_factory=dict)  # the rest of 0x3B01, kept as sent


def default_axes(robot_type: str, external: int = 0) -> list[AxisParams]:
    if robot_type == "R_SCARA":
        axes = [
            AxisParams(132.0, -132.0, 300.0, 1200.0, 30.0, 120.0),
            AxisParams(150.0, -150.0, 400.0, 1600.0, 30.0, 120.0),
            AxisParams(200.0, 0.0, 800.0, 3000.0, 50.0, 200.0),
            AxisParams(360.0, -360.0, 600.0, 2400.0, 60.0, 240.0),
        ]
    else:
        axes = [
            AxisParams(170.0, -170.0, 210.0, 420.0, 30.0, 120.0),
            AxisParams(150.0, -110.0, 180.0, 360.0, 30.0, 120.0),
            AxisParams(170.0, -140.0, 210.0, 420.0, 30.0, 120.0),
            AxisParams(180.0, -180.0, 360.0, 720.0, 45.0, 180.0),
            AxisParams(135.0, -135.0, 360.0, 720.0, 45.0, 180.0),
            AxisParams(360.0, -360.0, 480.0, 960.0, 60.0, 240.0),
        ]
    for _ in range(external):
        axes.append(AxisParams(3600.0, -3600.0, 180.0, 360.0, 30.0, 120.0))
    return axes


@dataclass
class RobotState:
    index: int
    robot_type: str = "R_GENERAL_6S"
    external_axes: int = 0
    joints: list[float] = field(default_factory=list)  # robot axes then external axes (deg / mm)
    servo: int = SERVO_STOP
    speed: int = 10
    coord: int = COORD_JOINT
    tool: int = 0
    user: int = 0
    run_status: int = RUN_STOP
    axis: list[AxisParams] = field(default_factory=list)
    cart_max_vel: float = 1000.0  # mm/s (0x3B04 MaxVel)
    cart_max_acc: float = 3000.0
    jog_rect_speed: float = 100.0  # mm/s at 100 % (0x2607 MaxSpeed)
    jog_rect_acc: float = 400.0
    #: tool frames 0..9 (0x3805), user frames 0..9 (0x3C07): [x, y, z, A, B, C]
    tools: dict[int, list[float]] = field(default_factory=dict)
    users: dict[int, list[float]] = field(default_factory=dict)
    dh: dict[str, Any] = field(default_factory=dict)
    upside_down: bool = False
    # derived motion values (not persisted)
    velocity: list[float] = field(default_factory=list)  # deg/s per axis
    accel: list[float] = field(default_factory=list)

    def __post_init__(self) -> None:
        n = self.axes + self.external_axes
        if not self.axis:
            self.axis = default_axes(self.robot_type, self.external_axes)
        if not self.joints:
            self.joints = [0.0] * n
        if self.robot_type == "R_SCARA" and not any(self.joints):
            # a SCARA at all zeros is stretched out (a singularity): start with the elbow bent
            self.joints[1] = 60.0
        self.velocity = [0.0] * n
        self.accel = [0.0] * n

    @property
    def axes(self) -> int:
        """Robot axes (external axes not counted)."""
        return 4 if self.robot_type == "R_SCARA" else 6

    @property
    def all_axes(self) -> int:
        return self.axes + self.external_axes

    def tool_frame(self, num: int | None = None) -> list[float]:
        return list(self.tools.get(self.tool if num is None else num, [0.0] * 6))

    def user_frame(self, num: int | None = None) -> list[float]:
        return list(self.users.get(self.user if num is None else num, [0.0] * 6))

    def limits(self) -> list[tuple[float, float]]:
        return [(a.neg_limit, a.pos_limit) for a in self.axis]

    # persistence ------------------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        return {
            "robot_type": self.robot_type,
            "joints": list(self.joints),
            "speed": self.speed,
            "coord": self.coord,
            "tool": self.tool,
            "user": self.user,
        }

    def load_json(self, data: Any) -> list[str]:
        """Take saved values that are valid; returns what was wrong (those fields keep their defaults)."""
        if not isinstance(data, dict):
            return [f"robot {self.index}: not a JSON object, defaults used"]
        if data.get("robot_type") != self.robot_type:
            return []  # a different robot type was saved: its joints mean nothing here
        problems = []
        joints = data.get("joints")
        if joints is not None:
            bad = _list_problem(joints, self.all_axes, _finite_number, "a number")
            if bad is None:
                self.joints = [float(x) for x in joints]
            elif not (isinstance(joints, list) and len(joints) != self.all_axes):  # other axis counts: another setup
                problems.append(f"robot {self.index}: joints {bad}, defaults used")
        valid = {"speed": lambda v: 1 <= v <= 100 or v in INCH_STEPS, "coord": lambda v: 0 <= v <= 3,
                 "tool": lambda v: 0 <= v < MAX_TOOLS, "user": lambda v: 0 <= v < MAX_USERS}
        for key, ok in valid.items():
            if key not in data:
                continue
            v = data[key]
            if isinstance(v, int) and not isinstance(v, bool) and ok(v):
                setattr(self, key, v)
            else:
                problems.append(f"robot {self.index}: {key} {v!r} is not valid, default {getattr(self, key)} used")
        return problems


def _finite_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _list_problem(vals: Any, n: int, ok: Callable[[Any], bool], what: str) -> str | None:
    """None when ``vals`` is a list of ``n`` items that pass ``ok``, else what is wrong, in words."""
    if not isinstance(vals, list):
        return f"is {type(vals).__name__} {str(vals)[:40]}, not a list"
    if len(vals) != n:
        return f"has {len(vals)} values, not {n}"
    for i, v in enumerate(vals):
        if not ok(v):
            return f"value {i + 1} is {v!r:.40}, not {what}"
    return None


class IOState:
    """Digital and analog IO. Port numbers are 1-based on the wire and in this API."""

    ARRAY_LEN = 16

    def __init__(self, din: int = 16, dout: int = 16, ain: int = 4, aout: int = 4):
        self.din = [0] * din
        self.dout = [0] * dout
        self.ain = [0.0] * ain
        self.aout = [0.0] * aout
        self._changed = asyncio.Event()  # binds to a loop lazily (Python 3.10+)
        self._listeners: list[Callable[[str, int, Any], None]] = []

    def wire(self, kind: str) -> list:
        """A 16-element array, -1 for ports that do not exist (0x3603/0x3606/0x3609/0x360B)."""
        values = getattr(self, kind)
        out = list(values[: self.ARRAY_LEN])
        out += [-1] * (self.ARRAY_LEN - len(out))
        if len(values) > self.ARRAY_LEN:
            out = list(values)
        return out

    def load_json(self, data: Any) -> list[str]:
        """Saved outputs (``io.json``: dout levels 0/1, aout finite volts); returns what was wrong
        (a list that does not fit keeps its defaults)."""
        if not isinstance(data, dict):
            return ["io.json: not a JSON object, defaults used"]
        problems = []
        checks = {"dout": lambda v: v in (0, 1) and not isinstance(v, float), "aout": _finite_number}
        for kind, ok in checks.items():
            vals = data.get(kind)
            if vals is None:
                continue
            cur = getattr(self, kind)
            what = "a level 0/1" if kind == "dout" else "a number (volts)"
            bad = _list_problem(vals, len(cur), lambda v: ok(v) and not isinstance(v, bool), what)
            if bad is None:
                cur[:] = [int(v) for v in vals] if kind == "dout" else [float(v) for v in vals]
            else:
                problems.append(f"io.json: {kind} {bad}, defaults used")
        return problems
    def resize(self, din: int, dout: int, ain: int, aout: int) -> None:
        """New port counts (0x2F21 virtual IO on/off): values of the ports that remain are kept."""
        for kind, n, zero in (("din", din, 0), ("dout", dout, 0), ("ain", ain, 0.0), ("aout", aout, 0.0)):
            values = getattr(self, kind)
            setattr(self, kind, (values + [zero] * n)[:n])
        self._notify()

    def on_change(self, callback: Callable[[str, int, Any], None]) -> None:
        self._listeners.append(callback)

    def _set(self, kind: str, port: int, value: Any) -> bool:
        values = getattr(self, kind)
        if not 1 <= port <= len(values):
            raise ValueError(f"{kind.upper()} port {port} does not exist (1..{len(values)})")
        if values[port - 1] == value:
            return False
        values[port - 1] = value
        for cb in self._listeners:
            cb(kind, port, value)
        self._notify()
        return True

    def _notify(self) -> None:
        ev = self._changed
        self._changed = asyncio.Event()
        ev.set()

    async def wait_change(self, timeout: float | None = None) -> bool:
        """Wait until any IO value changes; False on timeout. (For WAIT instructions.)"""
        ev = self._changed
        try:
            await asyncio.wait_for(ev.wait(), timeout)
            return True
        except asyncio.TimeoutError:
            return False

    async def wait_for(self, predicate: Callable[[], bool], timeout: float | None = None) -> bool:
        """Wait until ``predicate()`` is true (checked on every IO change); False on timeout."""
        loop = asyncio.get_running_loop()
        deadline = None if timeout is None else loop.time() + timeout
        while not predicate():
            left = None if deadline is None else deadline - loop.time()
            if left is not None and left <= 0:
                return False
            await self.wait_change(left)
        return True


def normalise_level(value: Any) -> int:
    """IO levels arrive as 1, "1", 1.0, true: anything non-zero is high."""
    if value is None or isinstance(value, (list, dict)):  # say it in words, not float()'s
        raise ValueError(f"the level must be 0/1 (or on/off), got {value!r}")
    if isinstance(value, str):
        value = value.strip().lower()
        if value in ("true", "on", "high"):
            return 1
        if value in ("false", "off", "low", ""):
            return 0
        try:
            value = float(value)
        except ValueError:
            raise ValueError(f"the level must be 0/1 (or on/off), got {value!r}") from None
    return 1 if float(value) else 0


class Persistence:
    """JSON documents in the state directory, written atomically (write temp + rename).

    ``load("params", {})`` / ``save("params", data)`` map to ``<state_dir>/params.json``.
    Also usable for sub-directories: ``path("job", "R1")`` makes and returns that directory.
    """

    def __init__(self, root: Path):
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)

    def path(self, *parts: str) -> Path:
        p = self.root.joinpath(*parts)
        p.mkdir(parents=True, exist_ok=True)
        return p

    def file(self, name: str) -> Path:
        return self.root / (name if name.endswith(".json") else name + ".json")

    def load(self, name: str, default: Any = None) -> Any:
        f = self.file(name)
        try:
            return json.loads(f.read_text("utf-8"))
        except FileNotFoundError:
            return default
        except (OSError, ValueError) as exc:
            # a damaged state file must not stop the simulator from starting
            import logging

            logging.getLogger("pendant.sim").warning("ignoring unreadable state file %s: %s", f, exc)
            return default

    def save(self, name: str, data: Any) -> None:
        # allow_nan=False: NaN/Infinity are not JSON; a state file must stay readable by anything
        write_atomic(self.file(name), json.dumps(data, ensure_ascii=False, indent=1, sort_keys=True,
                                                 allow_nan=False).encode("utf-8"))


def write_atomic(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name, dir=str(path.parent))
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
