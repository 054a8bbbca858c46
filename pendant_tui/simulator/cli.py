"""``pendant sim``, ``pendant sim-io`` and ``pendant sim-fault``.

``sim-io`` and ``sim-fault`` talk to the simulator's loopback *control* port (JSON lines, see
control.py), which ``pendant sim`` prints at start-up (default: the command port + 1, i.e. 6001).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import logging
import signal
import sys

DEFAULT_CONTROL_PORT = 6001


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("sim", help="run the controller simulator until interrupted",
                              description="Run a simulated controller on loopback (SIGINT/SIGTERM stop it). One pendant at a "
                              "time on the command port; a pendant that disconnects releases the deadman and stops "
                              "all motion, as on a real controller.")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=6000, help="command port (default 6000; 0: any free port)")
    p.add_argument("--file-port", type=int, default=5000, help="file transfer port (default 5000)")
    p.add_argument("--control-port", type=int, default=None,
                   help="loopback control port for sim-io/sim-fault (default: command port + 1; 0: any)")
    p.add_argument("--state-dir", metavar="DIR", default=None, help="where jobs, points, variables and parameters "
                   "persist (default: $XDG_DATA_HOME/pendant/sim, i.e. ~/.local/share/pendant/sim)")
    p.add_argument("--trace", metavar="FILE", default=None,
                   help="append every frame in and out to this JSONL file (read it with pendant decode)")
    p.add_argument("--robots", type=int, default=1, choices=[1, 2, 3, 4], help="number of robots (1-4)")
    p.add_argument("--robot-type", default="R_GENERAL_6S", choices=["R_GENERAL_6S", "R_SCARA"],
                   help="6-axis arm (default) or 4-axis SCARA")
    p.add_argument("--external-axes", type=int, default=0, choices=range(0, 6), metavar="N",
                   help="external axes per robot, jogged as axes 8.. (default 0)")
    p.add_argument("--preset", default="idle", choices=["idle", "ready"],
                   help="idle: teach mode, servo stop, deadman off; ready: servo running, deadman on")
    p.add_argument("--jog-timeout", metavar="SECONDS", type=float, default=0.4,
                   help="jog watchdog: an axis stops this long after its last 0x2901 (default 0.4)")
    p.add_argument("--language", default="en", choices=["en", "zh"], help="language of pushed messages")
    p.add_argument("--generation", default="22.07", choices=["22.07", "24.03"],
                   help="protocol generation: 22.07 (default, the full simulator) or 24.03, a controller of the "
                   "renumbered protocol that answers only its version word 0x1010 and heartbeat 0x1200, and every "
                   "other word with the 0x1110 'no such command' push (to try the pendant's refusal)")
    p.add_argument("--io", metavar="BOARDS", default="16/16/4/4",
                   help="IO boards: DIN/DOUT/AIN/AOUT port counts per board, comma-separated, up to 4 boards (0-32 "
                   "ports of a kind each), then optionally virtual:DIN/DOUT for virtual IO (default 16/16/4/4)")
    p.add_argument("--wire", metavar="DOUT:DIN[:DELAY]", action="append", default=[],
                   help="DOUT drives DIN DELAY seconds after it changes (e.g. 5:7:0.3, gripper valve -> closed sensor; "
                   "!7 inverts); repeatable")
    p.add_argument("-v", "--verbose", action="store_true", help="debug logging (also words the simulator ignores or cannot answer)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="log only warnings, and no warning that a --host other than loopback opens the ports to the network")
    p.set_defaults(handler=cmd_sim)

    p = subparsers.add_parser("sim-io", help="set or read a simulator input or output from outside",
                              description="Set DIN/AIN (or DOUT/AOUT) on a running simulator through its control port; "
                              "without VALUE print the port's value (what the pendant or a job wrote), without PORT "
                              "every port of the kind.")
    p.add_argument("address", metavar="HOST:PORT", help=f"simulator control address (default port {DEFAULT_CONTROL_PORT})")
    p.add_argument("kind", choices=["din", "dout", "ain", "aout"])
    p.add_argument("port", type=int, nargs="?", help="IO port number, from 1")
    p.add_argument("value", nargs="?", help="0/1 (or on/off) for digital, volts for analog")
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for the answer (default 5)")
    p.set_defaults(handler=cmd_sim_io)

    p = subparsers.add_parser("sim-fault", help="inject a fault into a running simulator",
                              description="drop: abort the pendant's connection; silence SECONDS (default 5): read and ignore "
                              "everything; freeze SECONDS (default 5): position answers keep the values of when it began while "
                              "motion goes on; garbage: send random bytes and a bad-CRC frame; delay SECONDS (default 0.5; "
                              "0 ends it): every reply late; servo-error: every servo to error (2) with an error "
                              "message, until a fault reset; alarm TEXT: an error message; wrong-edit: the next job edit "
                              "(0x3121-0x3123) lands one line off, for testing a verification; clear: end silence, delay "
                              "and a pending wrong-edit.")
    p.add_argument("address", metavar="HOST:PORT", help=f"simulator control address (default port {DEFAULT_CONTROL_PORT})")
    p.add_argument("kind", choices=["drop", "silence", "freeze", "garbage", "delay", "servo-error", "alarm", "wrong-edit", "clear"])
    p.add_argument("arg", nargs="*", help="SECONDS (0-3600) for silence/freeze/delay, TEXT for alarm")
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for the answer (default 5)")
    p.set_defaults(handler=cmd_sim_fault)


def _address(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep:
        return text or "127.0.0.1", DEFAULT_CONTROL_PORT
    try:
        n = int(port)
    except ValueError:
        raise SystemExit(f"pendant: bad port {port!r} in {text!r}") from None
    return host or "127.0.0.1", n


def _control(args, payload: dict) -> int:
    from .control import request

    host, port = _address(args.address)
    try:
        answer = asyncio.run(request(host, port, payload, timeout=args.timeout))
    except asyncio.TimeoutError:  # str() of a TimeoutError is empty: say what happened
        print(f"pendant {args.command}: no answer from {host}:{port} within {args.timeout:g} s; is it the simulator's control port"
              " (not its command port)? pendant sim prints its control port at start-up", file=sys.stderr)
        return 3
    except OSError as exc:
        print(f"pendant {args.command}: cannot reach the simulator control port {host}:{port}: {exc}"
              " (pendant sim prints its control port at start-up)", file=sys.stderr)
        return 3
    except ValueError as exc:
        print(f"pendant {args.command}: bad answer from {host}:{port} (not a simulator control port?): {exc}",
              file=sys.stderr)
        return 1
    if not answer.get("ok"):
        print(f"pendant {args.command}: {answer.get('error')}", file=sys.stderr)
        return 2
    result = answer.get("result")
    print(result if isinstance(result, str) else json.dumps(result, ensure_ascii=False))
    return 0


def cmd_sim_io(args) -> int:
    if args.value is None:
        return _control(args, {"op": args.kind, "port": args.port})
    value: object = args.value  # digital: 0/1/on/off, read by the simulator
    if args.kind in ("ain", "aout"):
        try:
            value = float(args.value)
        except ValueError:
            print(f"pendant sim-io: value {args.value!r} is not a number", file=sys.stderr)
            return 2
    return _control(args, {"op": args.kind, "port": args.port, "value": value})


def cmd_sim_fault(args) -> int:
    arg = " ".join(args.arg) if args.arg else None
    if args.kind in ("silence", "freeze", "delay"):
        try:
            arg = float(arg) if arg is not None else None
        except ValueError:
            print(f"pendant sim-fault: {args.kind} needs SECONDS, not {arg!r}", file=sys.stderr)
            return 2
    return _control(args, {"op": "fault", "kind": args.kind, "arg": arg})


def is_loopback(host: str) -> bool:
    """True when ``host`` binds to this machine only (127.x, ::1, localhost); "", 0.0.0.0 and :: are
    every interface, and a name that resolves to any other address counts as the network."""
    import ipaddress
    import socket

    if not host:
        return False
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        pass
    try:
        infos = socket.getaddrinfo(host, None)
    except OSError:
        return False
    addrs = {info[4][0] for info in infos}
    return bool(addrs) and all(ipaddress.ip_address(a.split("%")[0]).is_loopback for a in addrs)


def exposure_warning(host: str, port, file_port) -> str | None:
    """The stderr warning for a simulator reachable from the network, or None on loopback."""
    if is_loopback(host):
        return None
    where = "every interface" if host in ("", "0.0.0.0", "::") else host
    return (f"pendant sim: WARNING: the command port {port} and the file port {file_port} listen on {where}: "
            "anyone who can reach this machine over the network can connect as the pendant, move the "
            "simulated robot and read or replace its files (there is no password, as on a real controller). "
            "The control port stays on 127.0.0.1. Use --host 127.0.0.1 to keep it on this machine; "
            "--quiet hides this warning.")


def cmd_sim(args) -> int:
    from . import SimConfig, Simulator, default_state_dir

    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING if args.quiet else logging.INFO,
                        format="%(asctime)s %(name)s: %(message)s", stream=sys.stderr)
    logging.getLogger("asyncio").setLevel(logging.WARNING)  # -v is about the simulator, not the selector in use
    control = args.control_port if args.control_port is not None else (args.port + 1 if args.port else 0)
    if args.control_port is None and args.port <= 65535 < control:
        print(f"pendant sim: no room for the control port after {args.port}: give --control-port", file=sys.stderr)
        return 2
    config = SimConfig(
        host=args.host, port=args.port, file_port=args.file_port, control_port=control,
        state_dir=args.state_dir or default_state_dir(), trace=args.trace, robots=args.robots,
        robot_type=args.robot_type, external_axes=args.external_axes, preset=args.preset,
        jog_timeout=args.jog_timeout, language=args.language, generation=args.generation, io=args.io, wires=tuple(args.wire),
    )
    try:
        return asyncio.run(_run(config, quiet=args.quiet))
    except ValueError as exc:
        print(f"pendant sim: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"pendant sim: cannot start: {exc}", file=sys.stderr)
        return 3


def _io_text(sim) -> str:
    io = sim.io_functions
    text = ",".join("/".join(str(n) for n in b) for b in io.layout.boards) + (" + virtual IO" if io.simu_num else "")
    return text + "".join(f", wire {w.text()}" for w in io.wires)


async def _run(config, quiet: bool = False) -> int:
    from . import Simulator

    sim = Simulator(config)
    await sim.start()
    # Handlers before the "listening" line: a script that reads it and signals at once must get a clean stop.
    loop = asyncio.get_running_loop()
    done = asyncio.Event()
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):  # SIGHUP: the terminal went away
        try:
            loop.add_signal_handler(sig, done.set)
        except (NotImplementedError, RuntimeError):  # pragma: no cover - non-Unix
            pass
    print(f"pendant sim: listening on {config.host}:{sim.port} (files {sim.file_port}, control 127.0.0.1:{sim.control_port}); "
          f"{config.robots} x {config.robot_type}, preset {config.preset}; IO {_io_text(sim)}; state in {sim.state_dir}"
          + (f"; RTL-{config.generation} mode (version and heartbeat only)" if config.generation != "22.07" else ""), flush=True)
    warning = None if quiet else exposure_warning(config.host, sim.port, sim.file_port)
    if warning:
        print(warning, file=sys.stderr, flush=True)
    await done.wait()
    print("pendant sim: stopping", flush=True)
    await sim.stop()
    return 0
