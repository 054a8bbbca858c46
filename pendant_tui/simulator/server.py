"""The simulated controller: TCP command server, dispatch, state machine entry points, faults.

One pendant at a time on the command port: a second connection gets one 0x2B03 error frame saying
the port is busy and is closed (and the simulator logs a line naming both peers), unless the connected
pendant has been silent past the link timeout, in which case the newcomer replaces it. A loopback
*control* socket (JSON lines, see ``control.py``) lets tests, demos and ``pendant sim-io`` /
``pendant sim-fault`` change inputs and inject faults from outside.
"""

from __future__ import annotations

import asyncio
import inspect
import json
import logging
import math
import os
import shutil
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from protocol.catalog import CATALOG
from protocol.frames import MAX_RECV_LEN, DEFAULT_MAX_SEND_LEN, Frame, FrameDecoder, encode_frame

from . import rtl2403 as _rtl2403
from .motion import MotionEngine, MotionError
from .params import ParamStore
from .registry import HANDLERS, Request
from .state import (
    MODE_TEACH,
    ROBOT_TYPES,
    SERVO_ERROR,
    SERVO_READY,
    SERVO_RUNNING,
    IOState,
    Persistence,
    RobotState,
)

log = logging.getLogger("pendant.sim")

MESSAGE_WORDS = {"error": "ERROR_CODE", "warning": "WARING_CODE", "info": "INFO_CODE"}
#: words the input gate never refuses (safety: a stop always stops)
_STOP_WORDS = ("JOG_OPERATION_STOP", "STOP_JOB_RUN")
#: ``kind`` inside a message payload, as in 0x2B01: 0 info, 1 warning, 2 error, 3 important.
MESSAGE_KINDS = {"info": 0, "warning": 1, "error": 2, "important": 3}


@dataclass
class SimConfig:
    host: str = "127.0.0.1"
    port: int = 6000
    file_port: int = 5000
    #: loopback control socket for sim-io / sim-fault (0: ephemeral, None: no control socket)
    control_port: int | None = 0
    #: where parameters, positions, jobs... persist; None: a temporary directory removed on stop
    state_dir: str | Path | None = None
    #: path of a JSONL trace of every frame in and out (protocol.trace format)
    trace: str | Path | None = None
    robots: int = 1
    robot_type: str = "R_GENERAL_6S"
    external_axes: int = 0
    preset: str = "idle"  # "idle" | "ready"
    jog_timeout: float = 0.4
    language: str = "en"
    link_timeout: float = 6.0
    #: protocol generation spoken: "22.07" (everything above), or "24.03": a controller of the
    #: renumbered protocol that answers only its version word and heartbeat (rtl2403.py)
    generation: str = "22.07"
    #: IO boards "DIN/DOUT/AIN/AOUT,...[,virtual:DIN/DOUT]" (iofunc.parse_io) and wires "DOUT:DIN[:DELAY]"
    io: str = "16/16/4/4"
    wires: tuple = ()


def respond_word(code: int) -> int | None:
    """The word answering ``code``: an INQUIRE's reply (xx02 -> xx03), a SET's pushed RESPOND."""
    entry = CATALOG.get(code)
    if entry is not None and entry.answer is not None:
        return entry.answer
    for c in (code + 1, code + 2):
        e = CATALOG.get(c)
        if e is not None and e.kind == "respond":
            return c
    return None


def wire_bytes(payload: Any) -> bytes:
    """Controller reply style: compact JSON, sorted keys, raw UTF-8, trailing newline."""
    if payload is None:
        return b""
    if isinstance(payload, (bytes, bytearray)):
        return bytes(payload)
    # allow_nan=False: NaN/Infinity are not JSON; a reply holding one fails loudly instead of going out
    return json.dumps(payload, separators=(",", ":"), sort_keys=True, ensure_ascii=False, allow_nan=False).encode("utf-8") + b"\n"


class Connection:
    def __init__(self, sim: "Simulator", reader: asyncio.StreamReader, writer: asyncio.StreamWriter):
        self.sim = sim
        self.reader = reader
        self.writer = writer
        self.decoder = FrameDecoder()
        peer = writer.get_extra_info("peername")
        self.peer = f"{peer[0]}:{peer[1]}" if isinstance(peer, tuple) else str(peer)
        self.last_rx = time.monotonic()
        self.closed = False
        self.link_lost = False

    #: a pendant that stops reading is dropped once this much is queued for it
    MAX_BUFFERED = 4 * 1024 * 1024

    def send_raw(self, data: bytes) -> None:
        if self.closed or self.writer.is_closing():
            return
        try:
            self.writer.write(data)
        except (ConnectionError, RuntimeError):
            self.closed = True
            return
        if self.writer.transport.get_write_buffer_size() > self.MAX_BUFFERED:
            log.warning("pendant %s is not reading (over %d bytes queued): closing the connection", self.peer, self.MAX_BUFFERED)
            self.writer.transport.abort()
            self.closed = True

    def close(self) -> None:
        self.closed = True
        try:
            self.writer.close()
        except RuntimeError:
            pass


def _register_handler_modules() -> None:
    """Import the handler modules (they register with registry.handles on import).

    Done here rather than in the package ``__init__`` so that ``pendant send`` and friends do not
    pay for importing the whole simulator just to list its sub-commands.
    """
    from . import core, crafts, files, iofunc, jobs  # noqa: F401


class Simulator:
    """A controller on loopback. See docs/INTERFACES.md for the Python API."""

    def __init__(self, config: SimConfig | None = None):
        _register_handler_modules()
        self.config = config = config or SimConfig()
        if config.robot_type not in ROBOT_TYPES:
            raise ValueError(f"unknown robot type {config.robot_type!r} (choose {', '.join(ROBOT_TYPES)})")
        if not 1 <= config.robots <= 4:
            raise ValueError("robots must be 1 to 4")
        if config.language not in ("en", "zh"):
            raise ValueError("language must be en or zh")
        if not config.jog_timeout > 0 or not config.link_timeout > 0:
            raise ValueError("jog_timeout and link_timeout must be positive seconds")
        if config.preset not in ("idle", "ready"):
            raise ValueError("preset must be idle or ready")
        if not 0 <= config.external_axes <= 5:
            raise ValueError("external_axes must be 0 to 5")
        from .rtl2403 import GENERATIONS

        if config.generation not in GENERATIONS:
            raise ValueError(f"generation must be one of {', '.join(GENERATIONS)}, not {config.generation!r}")
        for what, port in (("port", config.port), ("file port", config.file_port), ("control port", config.control_port)):
            # out of range, bind() raises OverflowError, which no caller expects from start()
            if port is not None and not (isinstance(port, int) and 0 <= port <= 65535):
                raise ValueError(f"{what} must be 0 to 65535 (0: any free port), not {port!r}")
        self.host = config.host
        self.port: int | None = None
        self.file_port: int | None = None
        self.control_port: int | None = None
        self._tmp_state: str | None = None
        if config.state_dir is None:
            self._tmp_state = tempfile.mkdtemp(prefix="pendant-sim-")
            self.state_dir = Path(self._tmp_state)
        else:
            self.state_dir = Path(config.state_dir).expanduser()
        self.persist = Persistence(self.state_dir)
        self.robots: dict[int, RobotState] = {
            i: RobotState(i, config.robot_type, config.external_axes) for i in range(1, config.robots + 1)
        }
        self.mode = MODE_TEACH
        self.deadman = 0
        self.current_robot = 1
        self.multi_mode = 0
        from .iofunc import IoFunctions

        self.io_functions = IoFunctions(self)  # boards, names, wiring, IO function settings (iofunc.py)
        self.io: IOState = self.io_functions.make_io()
        self.params = ParamStore(self)
        self.motion: MotionEngine | None = None  # made in start(): needs the loop
        self.messages: list[dict[str, Any]] = []  # every message pushed, newest last (for tests/demos)
        self.pendant: Connection | None = None
        self.refused = 0
        self.faults = _Faults()
        self._server: asyncio.base_events.Server | None = None
        self._control = None
        self._file_server = None
        self._tasks: set[asyncio.Task] = set()
        self._trace = None
        self._stopped = asyncio.Event()
        self._load_state()
        self.io.on_change(self._io_changed)
        self.io.on_change(self.io_functions.on_io_change)

    # lifecycle ------------------------------------------------------------------------------------------
    async def start(self) -> None:
        try:
            await self._start()
        except BaseException:
            await self.stop()  # nothing half-bound stays behind
            raise

    async def _start(self) -> None:
        cfg = self.config
        from . import logs

        self._log_handler = logs.attach(self.state_dir, asyncio.get_running_loop())
        self.save_state()  # the configuration files 0x5507 lists exist from the start, not from the first stop
        self.motion = MotionEngine(self)
        self.motion.start()
        if cfg.trace:
            self._trace = _open_trace(cfg.trace)
        self._server = await asyncio.start_server(self._on_client, cfg.host, cfg.port)
        self.port = self._server.sockets[0].getsockname()[1]
        from . import files

        file_server_cls = getattr(files, "FileServer", None)
        if file_server_cls is not None and cfg.file_port is not None:
            self._file_server = file_server_cls(self)
            await self._file_server.start(cfg.host, cfg.file_port)
            self.file_port = getattr(self._file_server, "port", None)
        elif file_server_cls is None:
            log.warning("file port not started: pendant_tui.simulator.files has no FileServer yet")
        if cfg.control_port is not None:
            from .control import ControlServer

            self._control = ControlServer(self)
            self.control_port = await self._control.start("127.0.0.1", cfg.control_port)
        self._spawn(self._link_watch(), "sim-link-watch")
        if cfg.preset == "ready":
            # demo/test start: teach mode, enabling switch held, the current robot running, others ready
            for i, r in self.robots.items():
                r.servo = SERVO_RUNNING if i == self.current_robot else SERVO_READY
            self.deadman = 1
        self.io_functions.start()
        log.info(
            "simulator listening on %s:%s (files %s, control %s), %d x %s, state in %s",
            cfg.host, self.port, self.file_port, self.control_port, cfg.robots, cfg.robot_type, self.state_dir,
        )

    async def stop(self) -> None:
        self.io_functions.stop()
        if self.motion is not None:
            await self.motion.close()
        self.save_state()
        if self._server is not None:
            self._server.close()
        if self.pendant is not None:
            self.pendant.close()
            self.pendant = None
        if self._server is not None:
            try:
                await asyncio.wait_for(self._server.wait_closed(), 2.0)
            except asyncio.TimeoutError:
                pass
            self._server = None
        if self._file_server is not None:
            await self._file_server.stop()
            self._file_server = None
        if self._control is not None:
            await self._control.stop()
            self._control = None
        for task in list(self._tasks):
            task.cancel()
        for task in list(self._tasks):
            try:
                await task
            except (asyncio.CancelledError, Exception):
                pass
        if self._trace is not None:
            self._trace.close()
            self._trace = None
        log.info("simulator stopping")
        from . import logs

        logs.detach(getattr(self, "_log_handler", None))  # before a temporary state dir goes
        self._log_handler = None
        if self._tmp_state is not None:
            shutil.rmtree(self._tmp_state, ignore_errors=True)
        self._stopped.set()
        log.info("simulator stopped")

    async def serve_forever(self) -> None:
        await self._stopped.wait()

    def _spawn(self, coro, name: str) -> asyncio.Task:
        task = asyncio.get_running_loop().create_task(coro, name=name)
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)
        return task

    # persistence ----------------------------------------------------------------------------------------
    def _load_state(self) -> None:
        # every state file is checked: a value that fails is reported and replaced by its default
        problems: list[str] = []
        data = self.persist.load("robots", {})
        if isinstance(data, dict):
            for i, r in self.robots.items():
                problems += [f"robots.json: {p}" for p in r.load_json(data.get(str(i), {}))]
        else:
            problems.append("robots.json: not a JSON object, defaults used")
        problems += self.io.load_json(self.persist.load("io", {}))
        for p in problems:
            log.warning("simulator state: %s", p)
        self.params.load()
        #: what was wrong with the saved state at start-up (each also logged), params.json's included
        self.state_problems = problems + self.params.problems
        for code_name in ("DHPARAMETER_SET", "JOINTPARAMETER_SET", "DECAREPARAMETER_SET", "JOG_JOINTPARAMETER_SET",
                          "JOG_RECTPARAMETER_SET", "TOOLPARAMETER_SET", "USERPARAMETER_SET"):
            from .core import apply_stored

            apply_stored(self, code_name)

    def _robots_snapshot(self) -> dict:
        return {str(i): r.to_json() for i, r in self.robots.items()}

    def save_state(self) -> None:
        try:
            self.persist.save("robots", self._robots_snapshot())
            self.persist.save("io", {"dout": self.io.dout, "aout": self.io.aout})
            self.params.flush()
        except OSError as exc:
            log.warning("could not save simulator state to %s: %s", self.state_dir, exc)

    # robots ---------------------------------------------------------------------------------------------
    def robot(self, robot: int | None = None) -> RobotState:
        r = self.robots.get(robot or self.current_robot)
        if r is None:
            raise MotionError(f"no robot {robot} (this controller has {len(self.robots)})", f"没有机器人{robot}")
        return r

    def kin(self, robot: int):
        return self.motion.kin(robot)

    def robot_of(self, req: Request) -> int:
        """The robot a request means: its ``robot`` field, else the current robot."""
        if isinstance(req.payload, dict) and "robot" in req.payload:
            try:
                n = int(float(req.payload["robot"]))
            except (TypeError, ValueError, OverflowError):
                return self.current_robot
            return n if n in self.robots else self.current_robot
        return self.current_robot

    # pushes of state (every change, whoever caused it) ------------------------------------------------------
    def set_servo(self, robot: int, value: int, *, force: bool = False) -> None:
        """Set a robot's servo status (0 stop, 1 ready, 2 error, 3 running) and push 0x2003."""
        r = self.robot(robot)
        if value != SERVO_RUNNING and self.motion is not None:
            self.motion.stop(robot, f"servo {value}")
        if r.servo == value and not force:
            return
        r.servo = value
        self.push("SERVO_STATUS_RESPOND", {"mode": self.multi_mode, "robot": robot, "status": value})
        self.io_functions.on_state_change()  # status-indication outputs follow

    def set_deadman(self, value: int) -> None:
        value = 1 if value else 0
        changed = value != self.deadman
        self.deadman = value
        if changed:
            self.push("DEADMAN_STATUS_RESPOND", {"deadman": value})
        if self.mode != MODE_TEACH:
            return
        for i, r in self.robots.items():
            if value and r.servo == SERVO_READY and i == self.current_robot:
                self.set_servo(i, SERVO_RUNNING)
            elif not value and r.servo == SERVO_RUNNING:
                self.set_servo(i, SERVO_READY)

    def set_mode(self, mode: int) -> None:
        if mode == self.mode:
            self.push("OPERATION_MODE_RESPOND", {"mode": mode})
            return
        if self.motion is not None:
            self.motion.stop(None, "mode change")
        self.mode = mode
        self.push("OPERATION_MODE_RESPOND", {"mode": mode})
        # a mode switch drops the enabling switch; running servos fall back to ready
        if self.deadman:
            self.deadman = 0
            self.push("DEADMAN_STATUS_RESPOND", {"deadman": 0})
        for i, r in self.robots.items():
            if r.servo == SERVO_RUNNING:
                self.set_servo(i, SERVO_READY)
        self.io_functions.on_state_change()

    def set_speed(self, robot: int, speed: int) -> None:
        """Speed 1-100 % or 101/102/103 inching; pushes 0x2603. Raises ValueError for other values."""
        from .state import INCH_STEPS

        speed = int(speed)
        if not (1 <= speed <= 100 or speed in INCH_STEPS):
            raise ValueError(f"speed must be 1-100 or 101/102/103, not {speed}")
        r = self.robot(robot)
        if speed == r.speed:
            return
        if self.motion is not None and (speed in INCH_STEPS) != (r.speed in INCH_STEPS):
            self.motion.jog_stop(robot)  # switching between continuous and inching ends any jog
        r.speed = speed
        self.push("SPEED_RESPOND", {"robot": robot, "speed": speed})

    def set_coord(self, robot: int, coord: int) -> None:
        """Jog/position frame 0 joint, 1 Cartesian, 2 tool, 3 user; pushes 0x2203."""
        if coord not in (0, 1, 2, 3):
            raise ValueError(f"coordinate must be 0-3, not {coord}")
        r = self.robot(robot)
        if coord != r.coord:
            if self.motion is not None:
                self.motion.jog_stop(robot)
            r.coord = coord
            self.push("COORD_MODE_RESPOND", {"coord": coord, "robot": robot})

    def set_tool(self, robot: int, num: int) -> None:
        """Current tool 0-9; pushes 0x380C."""
        from .state import MAX_TOOLS

        if not 0 <= int(num) < MAX_TOOLS:
            raise ValueError(f"tool number must be 0-{MAX_TOOLS - 1}, not {num}")
        r = self.robot(robot)
        if int(num) != r.tool:
            if self.motion is not None:
                self.motion.jog_stop(robot)
            r.tool = int(num)
            self.push("TOOLNUMBER_RESPOND", {"curToolNum": r.tool, "robot": robot})

    def set_user(self, robot: int, num: int) -> None:
        """Current user frame 0-9; pushes 0x3C0C."""
        from .state import MAX_USERS

        if not 0 <= int(num) < MAX_USERS:
            raise ValueError(f"user frame number must be 0-{MAX_USERS - 1}, not {num}")
        r = self.robot(robot)
        if int(num) != r.user:
            if self.motion is not None:
                self.motion.jog_stop(robot)
            r.user = int(num)
            self.push("USERCOORDINATE_RESPOND", {"curUserNum": r.user, "robot": robot})

    def set_run_status(self, robot: int, status: int) -> None:
        """Program/motion run status 0 stop, 1 pause, 2 run; pushes 0x3D03 when it changes."""
        r = self.robot(robot)
        if r.run_status != status:
            r.run_status = status
            self.push("PROGRAMRUN_STATUS_RESPOND", {"robot": robot, "status": status})
            self.io_functions.on_state_change()

    # IO -------------------------------------------------------------------------------------------------
    def set_din(self, port: int, value: Any) -> None:
        from .state import normalise_level

        self.io._set("din", port, normalise_level(value))

    def set_dout(self, port: int, value: Any) -> None:
        from .state import normalise_level

        self.io._set("dout", port, normalise_level(value))

    def set_ain(self, port: int, value: float) -> None:
        self.io._set("ain", port, _volts(value))

    def set_aout(self, port: int, value: float) -> None:
        self.io._set("aout", port, _volts(value))

    def _io_changed(self, kind: str, port: int, value: Any) -> None:
        word, key = {
            "din": ("GPIO_DIN_RESPOND", "status"),
            "dout": ("GPIO_DOUT_RESPOND", "status"),
            "ain": ("ANALOG_IN_RESPOND", "value"),
            "aout": ("ANALOG_OUT_RESPOND", "value"),
        }[kind]
        self.push(word, {key: self.io.wire(kind)})

    # sending ----------------------------------------------------------------------------------------------
    def _send(self, conn: Connection | None, command: int, payload: Any) -> None:
        if conn is None or conn.closed:
            return
        if self.config.generation != "22.07" and not _rtl2403.is_word(command):
            return  # a 24.03 controller has no such word to push (state pushes, messages)
        if self.faults.silent():
            return
        data = wire_bytes(payload)
        if len(data) > DEFAULT_MAX_SEND_LEN:
            log.warning("reply 0x%04X is %d bytes, over the controller's 2000-byte frame promise", command, len(data))
        frame = encode_frame(command, data, max_len=MAX_RECV_LEN)
        delay = self.faults.delay
        if self._trace is not None:
            self._trace.write("tx", Frame(command, data))
        if delay > 0:
            asyncio.get_running_loop().call_later(delay, conn.send_raw, frame)
        else:
            conn.send_raw(frame)

    def reply(self, req: Request, name: str | int, payload: Any = None) -> None:
        """Answer the sender of ``req`` with command ``name``."""
        self._send(req.connection, CATALOG.code(name), payload)

    def push(self, name: str | int, payload: Any = None) -> None:
        """Send an unsolicited frame to the connected pendant (dropped when none is connected)."""
        self._send(self.pendant, CATALOG.code(name), payload)

    def message(self, kind: str, code: int, text_en: str, text_zh: str | None = None, robot: int = 1) -> None:
        """Push 0x2B03 (error) / 0x2B04 (warning) / 0x2B05 (info) ``{code, data, kind, robot}``."""
        text = (text_zh or text_en) if self.config.language == "zh" else text_en
        payload = {"code": int(code), "data": text, "kind": MESSAGE_KINDS.get(kind, 0), "robot": int(robot)}
        self.messages.append({"kind": kind, **payload, "time": time.time()})
        del self.messages[:-200]
        log.info("message %s %s: %s", kind, code, text_en)
        self.push(MESSAGE_WORDS.get(kind, "INFO_CODE"), payload)

    def refuse(self, err: MotionError, robot: int = 1, code: int = 4000) -> None:
        self.message("warning", code, err.text_en, err.text_zh, robot=robot)

    # connections ----------------------------------------------------------------------------------------
    async def _on_client(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        conn = Connection(self, reader, writer)
        old = self.pendant
        if old is not None and not old.closed and old.link_lost:
            # the old link went silent past link_timeout (a pulled cable leaves a half-open socket):
            # a pendant reconnecting must not be locked out by its own dead connection
            log.warning("pendant %s replaces %s, which has been silent for over %.1fs", conn.peer, old.peer, self.config.link_timeout)
            self.pendant = None
            old.writer.transport.abort()
            old.close()
        if self.pendant is not None and not self.pendant.closed:
            self.refused += 1
            log.warning(
                "refusing connection from %s: port %s accepts one pendant at a time and %s is connected",
                conn.peer, self.port, self.pendant.peer,
            )
            text = "控制器忙：已有示教器连接" if self.config.language == "zh" else "controller busy: another pendant is connected"
            payload = {"code": 1001, "data": text, "kind": 2, "robot": 1}
            conn.send_raw(encode_frame(CATALOG.code("ERROR_CODE"), wire_bytes(payload)))
            try:
                await asyncio.wait_for(writer.drain(), 1.0)
            except (asyncio.TimeoutError, ConnectionError):
                pass
            conn.close()
            return
        self.pendant = conn
        log.info("pendant connected from %s", conn.peer)
        try:
            while not conn.closed:
                try:
                    data = await reader.read(65536)
                except (ConnectionError, OSError):
                    break
                if not data:
                    break
                for frame in conn.decoder.feed(data):
                    conn.last_rx = time.monotonic()
                    if conn.link_lost:
                        conn.link_lost = False
                        log.info("pendant %s is talking again", conn.peer)
                    await self._dispatch(conn, frame)
                if not self.faults.silent():
                    try:
                        await writer.drain()
                    except (ConnectionError, OSError):
                        break
        finally:
            if self.pendant is conn:
                self.pendant = None
                self._pendant_lost("pendant disconnected")
            conn.close()
            log.info("pendant %s disconnected", conn.peer)

    def _pendant_lost(self, why: str) -> None:
        """Safety: without a pendant nothing moves and the enabling switch is released."""
        if self.motion is not None:
            self.motion.stop(None, why)
        if self.deadman:
            # say it: from a shell, "servo back to ready after my send" is otherwise a mystery
            log.info("%s: deadman released", why)
            self.set_deadman(0)
        elif self.mode == MODE_TEACH:
            for i, r in self.robots.items():
                if r.servo == SERVO_RUNNING:
                    self.set_servo(i, SERVO_READY)

    async def _link_watch(self) -> None:
        saved = self._robots_snapshot()
        while True:
            await asyncio.sleep(min(0.5, self.config.link_timeout / 4))
            snap = self._robots_snapshot()
            if snap != saved and not (self.motion and self.motion.is_moving()):
                # positions survive even a kill -9: save once motion has settled
                saved = snap
                try:
                    self.persist.save("robots", snap)
                except OSError as exc:
                    log.warning("could not save robot state: %s", exc)
            conn = self.pendant
            if conn is None or conn.link_lost or self.faults.silent():
                continue
            if time.monotonic() - conn.last_rx > self.config.link_timeout:
                conn.link_lost = True
                log.warning("no frame from pendant %s for %.1fs: stopping motion, deadman off", conn.peer, self.config.link_timeout)
                self._pendant_lost("pendant link timeout")

    async def _dispatch(self, conn: Connection, frame: Frame) -> None:
        if self._trace is not None:
            self._trace.write("rx", frame)
        if self.faults.silent():
            return  # a hung controller reads and ignores
        try:
            payload = frame.json()
        except Exception:
            payload = frame.data
        if self.config.generation != "22.07":
            for code, answer in _rtl2403.answer(frame.command, payload):
                self._send(conn, code, answer)
            return
        req = Request(frame.command, CATALOG.name(frame.command), payload, frame.data, conn)
        if self.motion is not None:
            req.stops = self.motion.stops
        handler = HANDLERS.get(frame.command)
        try:
            problem = self.params.check_input(req)  # NaN anywhere; a SET against its model: before any change
            if problem is not None and req.name in _STOP_WORDS:
                # a stop is never refused: one with an unreadable field stops what {} stops
                self.message("warning", 1003, f"{req.name}: {problem}; read as {{}}", f"{req.name}：{problem}；按{{}}处理",
                             robot=self.current_robot)
                req.payload = {}
            elif problem is not None:
                self.message("error", 1003, f"{req.name} refused, nothing changed: {problem}",
                             f"{req.name}被拒绝，未作修改：{problem}", robot=self.robot_of(req))
                return
            if handler is None:
                self.params.handle(req)
                return
            result = handler(self, req)
            if inspect.isawaitable(result):
                # async handlers run as their own tasks so a long one never blocks heartbeats
                self._spawn(self._guard(req, result), f"sim-{req.name}")
        except MotionError as exc:
            self.refuse(exc, self.robot_of(req))
        except Exception:
            log.exception("handler for %s failed", req.name)
            self.message("error", 9000, f"simulator error handling {req.name}", f"模拟器处理{req.name}出错")

    async def _guard(self, req: Request, coro) -> None:
        try:
            await coro
        except MotionError as exc:
            self.refuse(exc, self.robot_of(req))
        except asyncio.CancelledError:
            raise
        except Exception:
            log.exception("handler for %s failed", req.name)
            self.message("error", 9000, f"simulator error handling {req.name}", f"模拟器处理{req.name}出错")

    # faults ---------------------------------------------------------------------------------------------
    def fault(self, kind: str, arg: Any = None) -> str:
        """Inject a fault: drop | silence SECONDS | freeze SECONDS | garbage | delay SECONDS | servo-error | alarm TEXT."""
        kind = kind.strip().lower()
        if kind == "drop":
            if self.pendant is None:
                return "no pendant connected"
            peer = self.pendant.peer
            self.pendant.writer.transport.abort()
            self.pendant.close()
            return f"dropped connection to {peer}"
        if kind == "silence":
            seconds = _fault_seconds(kind, arg, 5.0)
            self.faults.silence_until = time.monotonic() + seconds
            return f"silent for {seconds:g}s"
        if kind == "garbage":
            if self.pendant is None:
                return "no pendant connected"
            junk = os.urandom(37) + b"\x4e\x66\x00\x05\x20\x03{}\n" + b"\x4e" + os.urandom(11)
            # and a well-formed frame with a wrong CRC
            bad = bytearray(encode_frame(CATALOG.code("SERVO_STATUS_RESPOND"), b'{"robot":1,"status":2}\n'))
            bad[-1] ^= 0xFF
            self.pendant.send_raw(junk + bytes(bad))
            return "sent garbage"
        if kind == "freeze":
            # a hung position cache: answers keep coming, with the values of now, while motion goes on
            seconds = _fault_seconds(kind, arg, 5.0)
            self.faults.freeze_until = time.monotonic() + seconds
            self.faults.frozen = {}
            return f"positions frozen for {seconds:g}s"
        if kind == "delay":
            self.faults.delay = _fault_seconds(kind, arg, 0.5)
            return f"replies delayed by {self.faults.delay:g}s"
        if kind in ("servo-error", "servo_error"):
            for i in self.robots:
                self.set_servo(i, SERVO_ERROR)
            self.message("error", 2001, "servo error: drive fault on axis 2 (simulated)", "伺服错误：轴2驱动器故障（模拟）", robot=self.current_robot)
            return "servo error"
        if kind == "alarm":
            text = str(arg or "simulated alarm")
            self.message("error", 3001, text, text, robot=self.current_robot)
            return f"alarm: {text}"
        if kind in ("wrong-edit", "wrong_edit"):
            # the next instruction edit (0x3121-0x3123) lands a line off: what a verification must catch
            self.faults.wrong_edit += 1
            log.warning("fault: the next job edit will be applied one line off")
            return "the next job edit will be applied one line off"
        if kind == "clear":
            self.faults = _Faults()
            return "faults cleared"
        raise ValueError(f"unknown fault {kind!r} (drop, silence, freeze, garbage, delay, servo-error, alarm, wrong-edit, clear)")


def _volts(value: Any) -> float:
    from protocol.models.io import ANALOG_MAX, ANALOG_MIN

    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"an analog value must be a number of volts, not {value!r}") from None
    # NaN/inf would go out as NaN/Infinity, which is not JSON: no controller sends that
    if not math.isfinite(v):
        raise ValueError(f"an analog value must be a finite number of volts, not {value!r}")
    if not ANALOG_MIN <= v <= ANALOG_MAX:
        raise ValueError(f"{v:g} V is outside the analog range {ANALOG_MIN:g}..{ANALOG_MAX:g} V")
    return v


def _fault_seconds(kind: str, arg: Any, default: float) -> float:
    # a negative or endless time was taken silently ("silent for -1s" did nothing): refuse it
    try:
        seconds = float(arg if arg is not None else default)
    except (TypeError, ValueError):
        raise ValueError(f"{kind} needs SECONDS, not {arg!r}") from None
    if not 0.0 <= seconds <= 3600.0:
        raise ValueError(f"{kind} SECONDS must be 0..3600, not {arg!r}")
    return seconds


class _Faults:
    def __init__(self) -> None:
        self.silence_until = 0.0
        self.delay = 0.0
        self.freeze_until = 0.0
        self.frozen: dict = {}  # (robot, coord) -> the position answer given when the freeze began
        self.wrong_edit = 0  # edits still to apply one line off

    def silent(self) -> bool:
        return self.silence_until > time.monotonic()

    def freezing(self) -> bool:
        return self.freeze_until > time.monotonic()


def _open_trace(path):
    from protocol.trace import TraceWriter

    return TraceWriter(path)


class EmbeddedSimulator:
    """The simulator in its own thread and event loop (for the app and for synchronous scripts).

    ``start()`` returns ``(host, port)`` once listening; ``stop()`` stops it and joins the thread.
    ``call(fn, *args)`` runs ``fn`` in the simulator's loop and returns its result (thread-safe);
    e.g. ``emb.call(emb.sim.set_din, 3, 1)``.
    """

    def __init__(self, config: SimConfig | None = None):
        self.config = config or SimConfig(port=0, file_port=0)
        self.sim: Simulator | None = None
        self.loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._done: asyncio.Event | None = None

    def start(self, timeout: float = 10.0) -> tuple[str, int]:
        self._thread = threading.Thread(target=self._main, name="pendant-sim", daemon=True)
        self._thread.start()
        if not self._ready.wait(timeout):
            raise TimeoutError("simulator did not start in time")
        if self._error is not None:
            raise self._error
        return self.sim.host, self.sim.port

    @property
    def port(self) -> int | None:
        return self.sim.port if self.sim else None

    @property
    def file_port(self) -> int | None:
        return self.sim.file_port if self.sim else None

    def _main(self) -> None:
        loop = asyncio.new_event_loop()
        self.loop = loop
        asyncio.set_event_loop(loop)

        async def run():
            self._done = asyncio.Event()
            try:
                self.sim = Simulator(self.config)
                await self.sim.start()
            except BaseException as exc:  # report start failures to the caller's thread
                self._error = exc
                self._ready.set()
                return
            self._ready.set()
            await self._done.wait()
            await self.sim.stop()

        try:
            loop.run_until_complete(run())
        finally:
            loop.close()

    def call(self, fn, *args, timeout: float = 5.0):
        async def run():
            result = fn(*args)
            if inspect.isawaitable(result):
                result = await result
            return result

        return asyncio.run_coroutine_threadsafe(run(), self.loop).result(timeout)

    def stop(self, timeout: float = 10.0) -> None:
        if self.loop is not None and self._done is not None and not self.loop.is_closed():
            self.loop.call_soon_threadsafe(self._done.set)
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None
