"""The simulated controller's IO: boards, port names, outside wiring and the IO function settings.

- Boards (``SimConfig.io``, ``pendant sim --io``): up to 4 boards of ``DIN/DOUT/AIN/AOUT`` ports
  and one virtual IO board, reported by 0x2F23; port numbers run on from board to board. 0x2F21
  ``simuNum`` switches the virtual board on or off.
- Port reads and writes 0x3601..0x360B (writes refused with a warning naming the cause: no such
  port, not a level, not a number, outside ANALOG_MIN..ANALOG_MAX, a status-indication output).
- Names 0x2F47..0x2F52 and every IO function setting are validated with ``protocol.models`` and
  kept in ``<state_dir>/io_settings.json``.
- Effects: IO reset on stop (0x2F0D) sets the configured DOUTs when a job stops (``job_stopped``),
  status-indication outputs (0x2F09) follow mode, servo and run status, safety monitoring (0x2F31)
  pauses or quick-stops a robot when its input trips, IO-triggered messages (0x2F41/0x2F44) are
  pushed when a port turns to the configured level, and wires (``--wire``) drive a DIN from a DOUT
  after a delay. What the spec leaves open: docs/io.md.
"""

from __future__ import annotations

import asyncio
import logging
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from protocol.catalog import CATALOG
from protocol.models import PayloadError
from protocol.models.io import (
    ANALOG_MAX,
    ANALOG_MIN,
    IO_KINDS,
    IO_NAME_MAX,
    IO_NAME_SLOTS,
    MAX_BOARD_PORTS,
    MAX_IO_BOARDS,
    ROBOT_STATUS_OUTPUTS,
    STATUS_OUTPUTS,
    IoReset,
    IoSafeCheck,
    IoStatusOutputs,
    IoTriggerMessages,
    IoTypeSet,
    QuickStop,
    RobotStatusOutputs,
    SafeScreen,
    SerialAnalog,
)

from . import refusals as codes
from .registry import Request, handles
from .state import MODE_REMOTE, MODE_RUN, MODE_TEACH, RUN_PAUSE, RUN_RUNNING, RUN_STOP, SERVO_ERROR, IOState, normalise_level

if TYPE_CHECKING:  # pragma: no cover
    from .server import Simulator

log = logging.getLogger("pendant.sim.io")

DEFAULT_IO = "16/16/4/4"
#: The virtual board of the spec's 0x2F23 example, used when ``--io`` gives none.
DEFAULT_VIRTUAL = (16, 16, 0, 0)
PHYSICAL_BOARD_TYPE = "IO板R1"  # the spec's 0x2F23 names
VIRTUAL_BOARD_TYPE = "虚拟IO"
#: Half period of a blinking fault lamp (0x2F09 faultIsFickler 1).
BLINK_SECONDS = 0.5
#: Longest wiring delay (s).
MAX_WIRE_DELAY = 3600.0
RESET_CAUSES = {"stop": 1, "mode": 2, "error": 3}  # 0x2F0D type per way a job stops
KIND_UPPER = {k: k.upper() for k in IO_KINDS}
KIND_ZH = {"din": "数字输入", "dout": "数字输出", "ain": "模拟输入", "aout": "模拟输出"}


# --- configuration ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class IoLayout:
    """Boards as configured: ``boards`` [(din, dout, ain, aout)...], ``virtual`` the virtual board's
    size when ``--io`` names one (then it is on at start), else None."""

    boards: tuple[tuple[int, int, int, int], ...]
    virtual: tuple[int, int, int, int] | None = None


def _board(text: str, what: str) -> tuple[int, int, int, int]:
    parts = text.split("/")
    if len(parts) not in (2, 4) or not all(p.strip().isdigit() for p in parts):
        raise ValueError(f"IO board {what} {text!r}: give DIN/DOUT/AIN/AOUT port counts (or DIN/DOUT), e.g. 16/16/4/4")
    counts = [int(p) for p in parts] + [0, 0][: 4 - len(parts)]
    if any(n > MAX_BOARD_PORTS for n in counts):
        raise ValueError(f"IO board {what} {text!r}: at most {MAX_BOARD_PORTS} ports of a kind per board")
    return tuple(counts)  # type: ignore[return-value]


def parse_io(text: str | IoLayout | None) -> IoLayout:
    """``"16/16/4/4"``, ``"16/16/4/4,32/32/8/8,virtual:16/16"``: up to 4 boards and one virtual board.
    Raises ValueError saying what is wrong."""
    if isinstance(text, IoLayout):
        return text
    text = (text or DEFAULT_IO).strip()
    boards: list[tuple[int, int, int, int]] = []
    virtual = None
    for i, item in enumerate(x.strip() for x in text.split(",")):
        if not item:
            raise ValueError(f"IO boards {text!r}: an empty board entry")
        low = item.lower()
        if low.startswith(("virtual:", "v:")):
            if virtual is not None:
                raise ValueError(f"IO boards {text!r}: one virtual IO board at most")
            virtual = _board(item.split(":", 1)[1], "virtual")
            continue
        if virtual is not None:
            raise ValueError(f"IO boards {text!r}: the virtual board comes last")
        boards.append(_board(item, str(i + 1)))
    if not boards:
        raise ValueError(f"IO boards {text!r}: at least one board")
    if len(boards) > MAX_IO_BOARDS:
        raise ValueError(f"IO boards {text!r}: at most {MAX_IO_BOARDS} boards (and one virtual board)")
    return IoLayout(tuple(boards), virtual)


@dataclass(frozen=True)
class Wire:
    """DOUT ``dout`` drives DIN ``din`` ``delay`` seconds after it changes (``invert``: the opposite level)."""

    dout: int
    din: int
    delay: float = 0.0
    invert: bool = False

    def text(self) -> str:
        return f"{self.dout}:{'!' if self.invert else ''}{self.din}:{self.delay:g}"


_WIRE_RE = re.compile(r"^\s*(\d+)\s*:\s*(!?)\s*(\d+)\s*(?::\s*([0-9.]+)\s*)?$")


def parse_wire(text: str | Wire) -> Wire:
    """``"5:7:0.3"`` (DOUT 5 drives DIN 7 after 0.3 s), ``"5:!8:0.3"`` (inverted), ``"5:7"`` (at once)."""
    if isinstance(text, Wire):
        return text
    m = _WIRE_RE.match(str(text))
    if not m:
        raise ValueError(f"wire {text!r}: give DOUT:DIN[:DELAY], e.g. 5:7:0.3 (DOUT 5 drives DIN 7 after 0.3 s; !7 inverts)")
    try:
        delay = float(m.group(4)) if m.group(4) else 0.0
    except ValueError:
        raise ValueError(f"wire {text!r}: the delay {m.group(4)!r} is not a number of seconds") from None
    if not 0 <= delay <= MAX_WIRE_DELAY:
        raise ValueError(f"wire {text!r}: the delay must be 0-{MAX_WIRE_DELAY:g} s")
    return Wire(int(m.group(1)), int(m.group(3)), delay, bool(m.group(2)))


class IoRefused(codes.Refusal):
    code = codes.IO_REFUSED


def _port(value: Any) -> int:
    if isinstance(value, bool) or value is None:
        raise IoRefused(f"port {value!r} is not a port number", "端口号无效")
    try:
        f = float(value)
    except (TypeError, ValueError):
        raise IoRefused(f"port {value!r} is not a port number", "端口号无效") from None
    if not f.is_integer():
        raise IoRefused(f"port {value!r} is not a port number", "端口号无效")
    return int(f)


def _pad(values: list, n: int, fill: Any) -> list:
    return (list(values) + [fill] * n)[: max(n, len(values))]


# --- the IO functions of one simulator -------------------------------------------------------------------


class IoFunctions:
    """Everything IO beyond the port values themselves (those are ``sim.io``, an ``IOState``)."""

    def __init__(self, sim: "Simulator"):
        self.sim = sim
        cfg = sim.config
        self.layout = parse_io(getattr(cfg, "io", None))
        self.virtual_size = self.layout.virtual or DEFAULT_VIRTUAL
        self.settings: dict[str, Any] = {}
        self._load()
        if self.layout.virtual is not None:
            self.settings["simuNum"] = 1  # named on the command line: on, whatever was saved
        self._pending: dict[Wire, asyncio.TimerHandle] = {}
        self._blink: asyncio.Task | None = None
        self._blink_on = True
        self._tripped: dict[tuple[int, str, int], bool] = {}
        self._quick_tripped: dict[tuple[int, int], bool] = {}
        self._started = False
        self._applying = False
        self.wires: list[Wire] = []
        for w in getattr(cfg, "wires", ()) or ():
            self.add_wire(parse_wire(w), counts=self.counts())

    # layout ---------------------------------------------------------------------------------------------
    @property
    def simu_num(self) -> int:
        return 1 if self.settings.get("simuNum") else 0

    def boards(self) -> list[tuple[int, int, int, int]]:
        return list(self.layout.boards) + ([self.virtual_size] if self.simu_num else [])

    def counts(self) -> dict[str, int]:
        out = dict.fromkeys(IO_KINDS, 0)
        for board in self.boards():
            for kind, n in zip(IO_KINDS, board):
                out[kind] += n
        return out

    def make_io(self) -> IOState:
        c = self.counts()
        return IOState(c["din"], c["dout"], c["ain"], c["aout"])

    def io_type(self) -> dict[str, Any]:
        """The 0x2F23 payload."""
        boards = self.boards()
        types = [PHYSICAL_BOARD_TYPE] * len(self.layout.boards) + [VIRTUAL_BOARD_TYPE] * self.simu_num
        serial = dict(self.settings.get("serialAnalog") or SerialAnalog().wire_dict())
        serial["isConnect"] = False  # no serial analog module on a simulator
        return {"num": len(boards), "type": types, "portNum": [list(b) for b in boards], "simuNum": self.simu_num,
                "serialAnalog": serial}

    def _check_port(self, kind: str, port: int) -> None:
        n = len(getattr(self.sim.io, kind))
        if not 1 <= port <= n:
            raise IoRefused(f"{KIND_UPPER[kind]} {port} does not exist (this controller has {KIND_UPPER[kind]} 1..{n})",
                            f"{KIND_ZH[kind]}{port}不存在（1..{n}）")

    # persistence ----------------------------------------------------------------------------------------
    def _load(self) -> None:
        data = self.sim.persist.load("io_settings", {})
        if not isinstance(data, dict):
            log.warning("io_settings.json is not an object: ignored")
            return
        out: dict[str, Any] = {}
        if data.get("simuNum") in (0, 1):
            out["simuNum"] = data["simuNum"]
        checks = {"serialAnalog": SerialAnalog, "status_outputs": IoStatusOutputs}
        for key, cls in checks.items():
            if key in data:
                try:
                    out[key] = cls.strict(data[key]).wire_dict()
                except PayloadError as exc:
                    log.warning("io_settings.json %s ignored: %s", key, exc)
        names = data.get("names")
        if isinstance(names, dict):
            # a damaged entry becomes "" (dropping it would shift every later name to the wrong port)
            out["names"] = {k: [x[:IO_NAME_MAX] if isinstance(x, str) else "" for x in v]
                            for k, v in names.items() if k in IO_KINDS and isinstance(v, list)}
        for key, cls in (("reset", IoReset), ("safety", IoSafeCheck)):
            section = data.get(key)
            if isinstance(section, dict):
                kept = {}
                for sub, doc in section.items():
                    try:
                        kept[sub] = cls.strict(doc).wire_dict()
                    except PayloadError as exc:
                        log.warning("io_settings.json %s %s ignored: %s", key, sub, exc)
                out[key] = kept
        msgs = data.get("messages")
        if isinstance(msgs, dict):
            out["messages"] = {}
            for kind in ("din", "dout"):
                if kind in msgs:
                    try:
                        out["messages"][kind] = IoTriggerMessages.strict(msgs[kind]).wire_dict()
                    except PayloadError as exc:
                        log.warning("io_settings.json messages %s ignored: %s", kind, exc)
        self.settings = out

    def save(self) -> None:
        try:
            self.sim.persist.save("io_settings", self.settings)
        except OSError as exc:
            log.warning("could not save the IO settings to %s: %s", self.sim.state_dir, exc)

    # names ----------------------------------------------------------------------------------------------
    def names(self, kind: str) -> list[str]:
        stored = self.settings.get("names", {}).get(kind, [])
        return _pad(stored, max(IO_NAME_SLOTS, len(getattr(self.sim.io, kind))), "")

    def set_names(self, kind: str, names: Any) -> None:
        if not isinstance(names, list) or not all(isinstance(x, str) for x in names):
            raise IoRefused("'name' must be a list of texts", "name必须是文本列表")
        n = len(getattr(self.sim.io, kind))
        slots = max(IO_NAME_SLOTS, n)
        if len(names) > slots:
            raise IoRefused(f"{len(names)} names for {n} {KIND_UPPER[kind]} ports (at most {slots})",
                            f"名称数量{len(names)}超过{slots}")
        for i, text in enumerate(names, 1):
            if len(text) > IO_NAME_MAX:
                raise IoRefused(f"the name of {KIND_UPPER[kind]} {i} is {len(text)} characters long (at most {IO_NAME_MAX})",
                                f"{KIND_ZH[kind]}{i}的名称过长（最多{IO_NAME_MAX}个字符）")
            if text and i > n:
                raise IoRefused(f"{KIND_UPPER[kind]} {i} does not exist (1..{n}): it cannot have a name",
                                f"{KIND_ZH[kind]}{i}不存在，不能命名")
        self.settings.setdefault("names", {})[kind] = list(names)
        self.save()

    # status-indication outputs --------------------------------------------------------------------------
    def status_outputs(self) -> dict[str, Any]:
        """The 0x2F0B payload: stored values, 0 (no port) for everything not set."""
        stored = self.settings.get("status_outputs", {})
        out = {k: int(stored.get(k, 0) or 0) for k in STATUS_OUTPUTS}
        robots = list(stored.get("outPut") or [])
        out["outPut"] = []
        for i in range(4):
            r = robots[i] if i < len(robots) else {}
            out["outPut"].append({f: int(r.get(f, 0) or 0) for f in RobotStatusOutputs.model_fields})
        return out

    def status_ports(self) -> dict[int, str]:
        """DOUT port -> the status function driving it (for the refusal of a pendant write)."""
        cfg = self.status_outputs()
        out: dict[int, str] = {}
        for k in STATUS_OUTPUTS:
            if cfg[k]:
                out.setdefault(cfg[k], k)
        for i, r in enumerate(cfg["outPut"][: len(self.sim.robots)], 1):
            for f in ROBOT_STATUS_OUTPUTS:
                if r[f] and self._drives(f):
                    out.setdefault(r[f], f"{f} of robot {i}")
        return out

    @staticmethod
    def _drives(field: str) -> bool:
        """Status functions the simulator drives (the rest are stored only: docs/io.md)."""
        return field in ("fault", "running", "suspeed", "stop", "quickStopOut1", "quickStopOut2", "continuable")

    def set_status_outputs(self, payload: Any) -> None:
        try:
            doc = IoStatusOutputs.strict(payload).wire_dict()
        except PayloadError as exc:
            raise IoRefused(str(exc), str(exc)) from None
        n = len(self.sim.io.dout)
        ports = [(k, doc.get(k)) for k in STATUS_OUTPUTS]
        for i, r in enumerate(doc.get("outPut") or [], 1):
            ports += [(f"outPut.{i - 1}.{f}", r.get(f)) for f in ROBOT_STATUS_OUTPUTS]
        for field, port in ports:
            if port and port > n:
                raise IoRefused(f"{field}: DOUT {port} does not exist (1..{n})", f"{field}：数字输出{port}不存在")
        merged = self.status_outputs()
        for k in STATUS_OUTPUTS:
            if k in doc:
                merged[k] = doc[k]
        for i, r in enumerate(doc.get("outPut") or []):
            merged["outPut"][i].update(r)
        self.settings["status_outputs"] = merged
        self.save()
        self.apply_status()

    def _wanted_status(self) -> dict[int, int]:
        sim = self.sim
        cfg = self.status_outputs()
        want: dict[int, int] = {}

        def put(port: int, on: bool) -> None:
            if port:
                want[port] = want.get(port, 0) | (1 if on else 0)

        put(cfg["startUp"], self._started)
        put(cfg["teachOut"], sim.mode == MODE_TEACH)
        put(cfg["runOut"], sim.mode == MODE_RUN)
        put(cfg["remoteOut"], sim.mode == MODE_REMOTE)
        for i, r in enumerate(cfg["outPut"][: len(sim.robots)], 1):
            rs = sim.robots[i]
            fault = rs.servo == SERVO_ERROR
            put(r["fault"], fault and (self._blink_on or not r["faultIsFickler"]))
            put(r["running"], rs.run_status == RUN_RUNNING)
            put(r["suspeed"], rs.run_status == RUN_PAUSE)
            put(r["stop"], rs.run_status == RUN_STOP)
            put(r["continuable"], rs.run_status == RUN_PAUSE)
            put(r["quickStopOut1"], self._quick_tripped.get((i, 1), False))
            put(r["quickStopOut2"], self._quick_tripped.get((i, 2), False))
        return want

    def _blinking(self) -> bool:
        cfg = self.status_outputs()
        return any(r["fault"] and r["faultIsFickler"] and self.sim.robots[i].servo == SERVO_ERROR
                   for i, r in enumerate(cfg["outPut"][: len(self.sim.robots)], 1))

    def apply_status(self) -> None:
        """Drive the status-indication outputs from the current state (on every state change)."""
        if not self._started or self._applying:
            return
        self._applying = True
        try:
            dout = self.sim.io.dout
            for port, level in self._wanted_status().items():
                if port <= len(dout) and dout[port - 1] != level:
                    self.sim.set_dout(port, level)
        finally:
            self._applying = False
        if self._blinking():
            if self._blink is None or self._blink.done():
                self._blink = self.sim._spawn(self._blink_loop(), "sim-io-blink")
        elif self._blink is not None:
            self._blink.cancel()
            self._blink = None
            self._blink_on = True

    async def _blink_loop(self) -> None:
        try:
            while self._blinking():
                await asyncio.sleep(BLINK_SECONDS)
                self._blink_on = not self._blink_on
                self.apply_status()
        finally:
            self._blink_on = True

    # IO reset on stop -----------------------------------------------------------------------------------
    def reset_table(self, robot: int, rtype: int) -> dict[str, Any]:
        n = max(16, len(self.sim.io.dout))
        stored = self.settings.get("reset", {}).get(f"{robot}/{rtype}", {})
        return {"robot": robot, "type": rtype, "enable": _pad(stored.get("enable", []), n, 0),
                "value": _pad(stored.get("value", []), n, 0)}

    def set_reset(self, payload: Any) -> int:
        try:
            doc = IoReset.strict(payload).wire_dict()
        except PayloadError as exc:
            raise IoRefused(str(exc), str(exc)) from None
        robot = self._robot(doc.get("robot", 1))
        n = len(self.sim.io.dout)
        if len(doc["enable"]) > max(16, n):
            raise IoRefused(f"{len(doc['enable'])} entries for {n} DOUT ports", f"条目数{len(doc['enable'])}超过数字输出数{n}")
        for i, on in enumerate(doc["enable"], 1):
            if on and i > n:
                raise IoRefused(f"enable.{i - 1}: DOUT {i} does not exist (1..{n})", f"数字输出{i}不存在")
        doc["robot"] = robot
        self.settings.setdefault("reset", {})[f"{robot}/{doc['type']}"] = doc
        self.save()
        return robot

    def job_stopped(self, robot: int, cause: str) -> None:
        """A job of ``robot`` stopped (``cause`` "stop", "mode" or "error"): apply its IO reset table."""
        rtype = RESET_CAUSES.get(cause)
        if rtype is None:
            return
        table = self.reset_table(robot, rtype)
        dout = self.sim.io.dout
        changed = []
        for i, (on, level) in enumerate(zip(table["enable"], table["value"]), 1):
            if on and i <= len(dout):
                if dout[i - 1] != level:
                    changed.append(f"DOUT {i}={level}")
                self.sim.set_dout(i, level)
        if changed:
            log.info("robot %d: job stopped (%s): IO reset %s", robot, cause, ", ".join(changed))

    # safety monitoring ----------------------------------------------------------------------------------
    def safety(self, robot: int) -> dict[str, Any]:
        stored = self.settings.get("safety", {}).get(str(robot), {})
        return {"robot": robot,
                "safeScreen": {**SafeScreen().wire_dict(), **(stored.get("safeScreen") or {})},
                "quickStop": {**QuickStop().wire_dict(), **(stored.get("quickStop") or {})}}

    def set_safety(self, payload: Any) -> int:
        try:
            doc = IoSafeCheck.strict(payload).wire_dict()
        except PayloadError as exc:
            raise IoRefused(str(exc), str(exc)) from None
        robot = self._robot(doc.get("robot", 1))
        n = len(self.sim.io.din)
        merged = self.safety(robot)
        for part in ("safeScreen", "quickStop"):
            if part in doc:
                merged[part].update(doc[part])
            for ch in (1, 2):
                port = merged[part][f"port{ch}"]
                if merged[part]["enable"] and port > n:
                    raise IoRefused(f"{part}.port{ch}: DIN {port} does not exist (1..{n})", f"{part}.port{ch}：数字输入{port}不存在")
        self.settings.setdefault("safety", {})[str(robot)] = merged
        self.save()
        self._check_safety(initial=True)  # the current input levels, without acting on them
        return robot

    def _channels(self, robot: int):
        cfg = self.safety(robot)
        screen, quick = cfg["safeScreen"], cfg["quickStop"]
        for ch in (1, 2):
            if screen["enable"] and screen[f"port{ch}"]:
                yield "screen", ch, screen[f"port{ch}"], screen[f"value{ch}"]
            if quick["enable"] and quick[f"port{ch}"] and not quick[f"shieldFlag{ch}"]:
                yield "quick", ch, quick[f"port{ch}"], quick[f"value{ch}"]

    def _check_safety(self, initial: bool = False) -> None:
        from . import runner

        sim = self.sim
        din = sim.io.din
        quick_before = dict(self._quick_tripped)
        self._quick_tripped = {}
        seen = set()
        for robot in sim.robots:
            for part, ch, port, level in self._channels(robot):
                key = (robot, part, ch)
                seen.add(key)
                now = port <= len(din) and din[port - 1] == level
                was = self._tripped.get(key, False)
                self._tripped[key] = now
                if part == "quick":
                    self._quick_tripped[(robot, ch)] = now
                if not now or was or initial:
                    continue
                if part == "screen":
                    paused = runner.pause(sim, robot)
                    if sim.motion is not None:
                        sim.motion.stop(robot, "safety screen")
                    en = f"safety screen: DIN {port} = {level}: robot {robot} stopped" + (", job paused" if paused else "")
                    zh = f"安全光幕：数字输入{port}={level}，机器人{robot}已停止" + ("，作业已暂停" if paused else "")
                    sim.message("warning", codes.IO_SAFETY, en, zh, robot=robot)
                else:
                    runner.stop(sim, robot)
                    if sim.motion is not None:
                        sim.motion.stop(robot, "IO quick stop")
                    sim.set_servo(robot, SERVO_ERROR)
                    sim.message("error", codes.IO_SAFETY,
                                f"IO quick stop: DIN {port} = {level}: robot {robot} stopped, servo error",
                                f"IO急停：数字输入{port}={level}，机器人{robot}已停止", robot=robot)
        for key in [k for k in self._tripped if k not in seen]:
            del self._tripped[key]
        if self._quick_tripped != quick_before:
            self.apply_status()

    # IO-triggered messages ------------------------------------------------------------------------------
    def trigger_messages(self, kind: str) -> dict[str, Any]:
        n = max(IO_NAME_SLOTS, len(getattr(self.sim.io, kind)))
        stored = self.settings.get("messages", {}).get(kind, {})
        return {"enable": _pad(stored.get("enable", []), n, 0), "value": _pad(stored.get("value", []), n, 0),
                "msg": _pad(stored.get("msg", []), n, "")}

    def set_trigger_messages(self, kind: str, payload: Any) -> None:
        try:
            doc = IoTriggerMessages.strict(payload).wire_dict()
        except PayloadError as exc:
            raise IoRefused(str(exc), str(exc)) from None
        n = len(getattr(self.sim.io, kind))
        slots = max(IO_NAME_SLOTS, n)
        for key in ("enable", "value", "msg"):
            if len(doc[key]) > slots:
                raise IoRefused(f"{key}: {len(doc[key])} entries for {n} {KIND_UPPER[kind]} ports (at most {slots})",
                                f"{key}条目过多")
        msgs = IoTriggerMessages.inbound(doc)
        for port in range(1, len(doc["enable"]) + 1):
            on, _, text = msgs.entry(port)
            if on and port > n:
                raise IoRefused(f"enable.{port - 1}: {KIND_UPPER[kind]} {port} does not exist (1..{n})",
                                f"{KIND_ZH[kind]}{port}不存在")
            if on and not text.strip():
                raise IoRefused(f"msg.{port - 1}: {KIND_UPPER[kind]} {port} is enabled without a message",
                                f"{KIND_ZH[kind]}{port}已启用但没有消息")
        self.settings.setdefault("messages", {})[kind] = doc
        self.save()

    # wiring ---------------------------------------------------------------------------------------------
    def add_wire(self, wire: Wire, counts: dict[str, int] | None = None) -> Wire:
        counts = counts or {k: len(getattr(self.sim.io, k)) for k in IO_KINDS}
        for kind, port in (("dout", wire.dout), ("din", wire.din)):
            if not 1 <= port <= counts[kind]:
                raise ValueError(f"wire {wire.text()}: {KIND_UPPER[kind]} {port} does not exist (1..{counts[kind]})")
        if any(w.din == wire.din and w.dout != wire.dout for w in self.wires):
            raise ValueError(f"wire {wire.text()}: DIN {wire.din} is already driven by another DOUT")
        self.wires = [w for w in self.wires if not (w.dout == wire.dout and w.din == wire.din)] + [wire]
        if self._started:
            self._drive(wire, self.sim.io.dout[wire.dout - 1], at_once=True)
        return wire

    def remove_wires(self, dout: int) -> int:
        gone = [w for w in self.wires if w.dout == dout]
        for w in gone:
            handle = self._pending.pop(w, None)
            if handle is not None:
                handle.cancel()
        self.wires = [w for w in self.wires if w.dout != dout]
        return len(gone)

    def _drive(self, wire: Wire, level: int, at_once: bool = False) -> None:
        old = self._pending.pop(wire, None)
        if old is not None:
            old.cancel()  # the valve switched back before the sensor saw the first change
        target = (1 - level) if wire.invert else level

        def fire() -> None:
            self._pending.pop(wire, None)
            if wire.din <= len(self.sim.io.din):
                self.sim.set_din(wire.din, target)

        if at_once or wire.delay <= 0:
            fire()
            return
        self._pending[wire] = asyncio.get_running_loop().call_later(wire.delay, fire)

    # events ---------------------------------------------------------------------------------------------
    def on_io_change(self, kind: str, port: int, value: Any) -> None:
        if kind == "dout":
            for w in self.wires:
                if w.dout == port:
                    self._drive(w, int(value))
        stored = self.settings.get("messages", {}).get(kind) if kind in ("din", "dout") else None
        if stored:
            on, level, text = IoTriggerMessages.model_construct(**stored).entry(port)
            if on and int(value) == level and text:
                self.sim.message("info", codes.IO_MESSAGE, text, text)
        if kind == "din":
            self._check_safety()

    def on_state_change(self) -> None:
        self.apply_status()

    def start(self) -> None:
        """The simulator is up: inputs wired to outputs take their level, status outputs their state."""
        self._started = True
        for w in self.wires:
            self._drive(w, self.sim.io.dout[w.dout - 1], at_once=True)
        self._check_safety(initial=True)
        self.apply_status()

    def stop(self) -> None:
        for handle in self._pending.values():
            handle.cancel()
        self._pending.clear()
        if self._blink is not None:
            self._blink.cancel()
            self._blink = None

    def set_simu_num(self, payload: Any) -> None:
        try:
            doc = IoTypeSet.strict(payload).wire_dict()
        except PayloadError as exc:
            raise IoRefused(str(exc), str(exc)) from None
        if "serialAnalog" in doc:
            self.settings["serialAnalog"] = {k: v for k, v in doc["serialAnalog"].items() if k != "isConnect"}
        old = self.simu_num
        self.settings["simuNum"] = doc.get("simuNum", old)
        self.save()
        if self.simu_num != old:
            c = self.counts()
            self.sim.io.resize(c["din"], c["dout"], c["ain"], c["aout"])
            self.wires = [w for w in self.wires if w.dout <= c["dout"] and w.din <= c["din"]]
            for kind in IO_KINDS:
                self.sim._io_changed(kind, 0, None)  # the arrays changed length: push them

    def _robot(self, value: Any) -> int:
        robot = _port(value)
        if robot not in self.sim.robots:
            raise IoRefused(f"robot {robot} does not exist (this controller has {len(self.sim.robots)})", f"机器人{robot}不存在")
        return robot


def functions(sim) -> IoFunctions:
    return sim.io_functions


# --- handlers ------------------------------------------------------------------------------------------------


def _refused(sim, req: Request, exc: codes.Refusal) -> None:
    what = {"GPIO_DOUT_SET": "DOUT", "ANALOG_OUT_SET": "AOUT"}.get(req.name, req.name)
    sim.message("warning", exc.code or codes.IO_REFUSED, f"{what} refused, nothing changed: {exc.en}",
                f"{what}被拒绝，未作修改：{exc.zh}", robot=sim.robot_of(req))


def _guarded(fn):
    def wrapper(sim, req: Request):
        try:
            return fn(sim, req)
        except codes.Refusal as exc:
            _refused(sim, req, exc)

    wrapper.__name__ = fn.__name__
    wrapper.__doc__ = fn.__doc__
    return wrapper


def _obj(req: Request) -> dict:
    if req.payload is None:
        return {}
    if not isinstance(req.payload, dict):
        raise IoRefused("the payload is not a JSON object", "数据不是JSON对象")
    return req.payload


@handles("GPIO_DOUT_SET")
@_guarded
def dout_set(sim, req: Request) -> None:
    p = _obj(req)
    port = _port(p.get("port"))
    f = functions(sim)
    f._check_port("dout", port)
    try:
        level = normalise_level(p.get("status", p.get("value")))
    except ValueError as exc:
        raise IoRefused(f"DOUT {port}: {exc}", f"数字输出{port}：电平必须为0/1") from None
    driven = f.status_ports().get(port)
    if driven is not None:
        raise IoRefused(f"DOUT {port} is the status-indication output '{driven}' (0x2F09): the controller drives it",
                        f"数字输出{port}是状态提示输出（{driven}），由控制器驱动")
    sim.set_dout(port, level)


@handles("ANALOG_OUT_SET")
@_guarded
def aout_set(sim, req: Request) -> None:
    p = _obj(req)
    port = _port(p.get("port"))
    functions(sim)._check_port("aout", port)
    try:
        sim.set_aout(port, p.get("value"))
    except (TypeError, ValueError) as exc:
        raise IoRefused(f"AOUT {port}: {exc}", f"模拟输出{port}：数值无效（{ANALOG_MIN:g}..{ANALOG_MAX:g} V）") from None


@handles("GPIO_DOUT_INQUIRE")
def dout_inquire(sim, req: Request) -> None:
    sim.reply(req, "GPIO_DOUT_RESPOND", {"status": sim.io.wire("dout")})


@handles("GPIO_DIN_INQUIRE")
def din_inquire(sim, req: Request) -> None:
    sim.reply(req, "GPIO_DIN_RESPOND", {"status": sim.io.wire("din")})


@handles("ANALOG_OUT_INQUIRE")
def aout_inquire(sim, req: Request) -> None:
    sim.reply(req, "ANALOG_OUT_RESPOND", {"value": [float(x) for x in sim.io.wire("aout")]})


@handles("ANALOG_IN_INQUIRE")
def ain_inquire(sim, req: Request) -> None:
    sim.reply(req, "ANALOG_IN_RESPOND", {"value": [float(x) for x in sim.io.wire("ain")]})


#: kind -> (SET, INQUIRE, RESPOND) of the IO names
NAME_WORDS = {
    kind: tuple(f"{kind.upper()}_ANNOTATION_NAME_{w}" for w in ("SET", "INQUIRE", "RESPOND")) for kind in IO_KINDS
}
_NAME_KIND = {word: kind for kind, words in NAME_WORDS.items() for word in words}


@handles(*(w[1] for w in NAME_WORDS.values()))
def names_inquire(sim, req: Request) -> None:
    kind = _NAME_KIND[req.name]
    sim.reply(req, NAME_WORDS[kind][2], {"name": functions(sim).names(kind)})


@handles(*(w[0] for w in NAME_WORDS.values()))
@_guarded
def names_set(sim, req: Request) -> None:
    kind = _NAME_KIND[req.name]
    f = functions(sim)
    f.set_names(kind, _obj(req).get("name"))
    sim.push(NAME_WORDS[kind][2], {"name": f.names(kind)})


@handles("IO_TYPE_INQUIRE")
def io_type_inquire(sim, req: Request) -> None:
    sim.reply(req, "IO_TYPE_RESPOND", functions(sim).io_type())


@handles("IO_TYPE_SET")
@_guarded
def io_type_set(sim, req: Request) -> None:
    f = functions(sim)
    f.set_simu_num(_obj(req))
    sim.push("IO_TYPE_RESPOND", f.io_type())


@handles("IO_CONTROL_OUTPUT_INQUIRE")
def status_outputs_inquire(sim, req: Request) -> None:
    sim.reply(req, "IO_CONTROL_OUTPUT_RESPOND", functions(sim).status_outputs())


@handles("IO_CONTROL_OUTPUT_SET")
@_guarded
def status_outputs_set(sim, req: Request) -> None:
    f = functions(sim)
    f.set_status_outputs(_obj(req))
    sim.push("IO_CONTROL_OUTPUT_RESPOND", f.status_outputs())


@handles("IO_CONTROL_IORESET_INQUIRE")
@_guarded
def reset_inquire(sim, req: Request) -> None:
    p = _obj(req)
    f = functions(sim)
    try:
        which = {k: v for k, v in p.items() if k in ("robot", "type")}
        q = IoReset.strict({"robot": 1, "type": 1, **which, "enable": [], "value": []})
    except PayloadError as exc:
        raise IoRefused(str(exc), str(exc)) from None
    sim.reply(req, "IO_CONTROL_IORESET_RESPOND", f.reset_table(f._robot(q.robot), q.type))


@handles("IO_CONTROL_IORESET_SET")
@_guarded
def reset_set(sim, req: Request) -> None:
    f = functions(sim)
    p = _obj(req)
    robot = f.set_reset(p)
    sim.push("IO_CONTROL_IORESET_RESPOND", f.reset_table(robot, int(p.get("type", 1))))


@handles("IO_SAFE_CHECK_INQUIRE")
@_guarded
def safety_inquire(sim, req: Request) -> None:
    f = functions(sim)
    sim.reply(req, "IO_SAFE_CHECK_RESPOND", f.safety(f._robot(_obj(req).get("robot", 1))))


@handles("IO_SAFE_CHECK_SET")
@_guarded
def safety_set(sim, req: Request) -> None:
    f = functions(sim)
    robot = f.set_safety(_obj(req))
    sim.push("IO_SAFE_CHECK_RESPOND", f.safety(robot))


_MSG_WORDS = {"IN_TRIGGER_MSG_SET": ("din", "DIN_TRIGGER_MSG_RESPOND"),
              "DOUT_TRIGGER_MSG_SET": ("dout", "DOUT_TRIGGER_MSG_RESPOND"),
              "DIN_TRIGGER_MSG_INQUIRE": ("din", "DIN_TRIGGER_MSG_RESPOND"),
              "DOUT_TRIGGER_MSG_INQUIRE": ("dout", "DOUT_TRIGGER_MSG_RESPOND")}


@handles("DIN_TRIGGER_MSG_INQUIRE", "DOUT_TRIGGER_MSG_INQUIRE")
def trigger_inquire(sim, req: Request) -> None:
    kind, word = _MSG_WORDS[req.name]
    sim.reply(req, word, functions(sim).trigger_messages(kind))


@handles("IN_TRIGGER_MSG_SET", "DOUT_TRIGGER_MSG_SET")
@_guarded
def trigger_set(sim, req: Request) -> None:
    kind, word = _MSG_WORDS[req.name]
    f = functions(sim)
    f.set_trigger_messages(kind, _obj(req))
    sim.push(word, f.trigger_messages(kind))

