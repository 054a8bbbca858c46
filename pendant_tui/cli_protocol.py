"""Protocol tools of the ``pendant`` command line: send, watch, catalog, decode, jobs, get, put.

Errors are one line on stderr and a non-zero exit code, never a traceback:
1 failure (no reply in time, link lost, transfer busy or interrupted), 2 bad input (unknown
command, invalid JSON or hex, a file name the controller refuses), 3 cannot connect,
4 no such file on the controller, 5 the controller does not speak RTL-22.07 (nothing but the
version query was sent; ``--protocol 22.07`` skips that check on the command port).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import signal
import sys
import time
from datetime import datetime
from typing import Any, Iterable

from protocol import (
    CATALOG,
    ClientError,
    ConnectError,
    ConnectionState,
    ControllerClient,
    Frame,
    FrameDecoder,
    GenerationMismatch,
    NoAnswer,
    NotConnected,
    ProtocolError,
    RequestTimeout,
    parse_hex,
)
from protocol.filetransfer import DEFAULT_FILE_PORT, NoSuchFile, TransferError, TransferRefused, download, upload
from protocol.trace import TraceWriter, read_trace, record_data

DEFAULT_PORT = 6000
EXIT_FAIL, EXIT_INPUT, EXIT_CONNECT, EXIT_NOFILE, EXIT_GENERATION = 1, 2, 3, 4, 5
PROTOCOL_HINT = " (--protocol 22.07 skips this check: only for a controller known to speak RTL-22.07)"


def _add_protocol(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--protocol", choices=["auto", "22.07"], default="auto",
        help="auto (default): first ask which protocol generation the controller speaks (version queries "
        "0x3402, then 0x1010) and send nothing else unless it is RTL-22.07 (exit 5); 22.07: skip that check",
    )


def _client(args: argparse.Namespace, **kw) -> ControllerClient:
    """A client for one tool run: the generation probe waits at most --timeout for an answer."""
    return ControllerClient(protocol=args.protocol, probe_timeout=args.timeout, **kw)
#: Seconds ``send`` waits after a command without a reply, to catch a controller hanging up.
LINGER = 0.2


class CliError(Exception):
    def __init__(self, message: str, code: int = EXIT_FAIL):
        super().__init__(message)
        self.code = code


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "send",
        help="send one command and print the reply payload as JSON",
        description="Send one command to a controller. Prints the reply payload as one line of JSON "
        "(a multi-frame reply as one object with summary, parts and end); prints nothing for a "
        "command that gets no reply. The controller accepts one pendant at a time, so send fails "
        "while another pendant (or pendant watch) is connected. Each send is its own connection, and a "
        "controller drops the deadman when its pendant goes: for a bring-up and jogging, use --script, "
        "which runs many commands over one connection.",
        epilog="Script lines (--script FILE, '-' for stdin): 'CMD [JSON]' sends and prints the reply "
        "like a single send; 'sleep SECONDS' waits; 'repeat N SECONDS CMD [JSON]' sends N times, "
        "SECONDS apart (a held jog key: 0x2901 refreshed within the jog watchdog); '#' starts a comment. "
        "The whole script is checked before anything is sent; on the way out every axis the script "
        "jogged is stopped.",
    )
    p.add_argument("address", metavar="HOST[:PORT]", help=f"controller address (port {DEFAULT_PORT} by default)")
    p.add_argument(
        "cmd", metavar="CMD", nargs="?", help="command word as hex (0x2002) or catalog name (SERVO_STATUS_INQUIRE)"
    )
    p.add_argument("payload", metavar="JSON", nargs="?", default=None, help="payload, e.g. '{\"robot\": 1}'")
    p.add_argument("--script", metavar="FILE", help="run the commands of FILE ('-': stdin) over one connection")
    p.add_argument(
        "--watch", action="store_true",
        help="also print every frame received (pushes, messages) on stderr, as pendant watch does",
    )
    p.add_argument("--timeout", type=float, default=3.0, help="seconds to wait to connect and for the reply (default 3)")
    p.add_argument("--no-validate", action="store_true", help="send the payload even if it fails the payload model")
    p.add_argument("--trace", metavar="FILE", help="append every frame in and out to FILE (JSONL)")
    _add_protocol(p)
    p.set_defaults(handler=_guard(cmd_send))

    p = subparsers.add_parser(
        "watch",
        help="print every frame received, live",
        description="Connect and print every frame the controller sends (time, code, name, payload) "
        "until interrupted (Ctrl-C, SIGTERM). Reconnects when the link drops. The watch is the "
        "controller's one pendant: while it runs, other connections (pendant send, the app) are "
        "refused. To see the pushes of your own commands, use pendant send --watch (with --script for "
        "many commands over one connection).",
    )
    p.add_argument("address", metavar="HOST[:PORT]", help=f"controller address (port {DEFAULT_PORT} by default)")
    p.add_argument("--only", metavar="CMD", action="append", default=[], help="show only this command (repeatable)")
    p.add_argument("--hide-heartbeat", action="store_true", help="do not show heartbeat echoes")
    p.add_argument("--timeout", type=float, default=3.0, help="seconds to wait to connect (default 3)")
    p.add_argument("--trace", metavar="FILE", help="also append every frame in and out to FILE (JSONL)")
    _add_protocol(p)
    p.set_defaults(handler=_guard(cmd_watch))

    p = subparsers.add_parser(
        "catalog",
        help="list the protocol's commands",
        description="List all commands (code, name, reply word, description), or those matching a code, a "
        "name, or words (each must occur in the name or the description; 'jog stop').",
    )
    p.add_argument("query", metavar="QUERY", nargs="?", help="code (0x2001, 2001), name or word")
    p.add_argument("--zh", action="store_true", help="Chinese descriptions")
    p.set_defaults(handler=_guard(cmd_catalog))

    p = subparsers.add_parser(
        "decode",
        help="decode frames from hex or a trace file",
        description="Read hex bytes (spaces allowed), a JSONL trace (pendant sim/send/watch --trace) or a raw "
        "byte capture from FILE (stdin when no FILE) and print the decoded frames; bad CRCs and skipped "
        "bytes are counted on stderr. Exit 1 when no frame was found.",
    )
    p.add_argument("file", metavar="FILE", nargs="?", help="hex text, trace (JSONL) or raw capture; '-' or none: stdin")
    p.set_defaults(handler=_guard(cmd_decode))

    p = subparsers.add_parser(
        "jobs",
        help="list the controller's job files with their MD5",
        description="Ask the controller for its job file list (0x5532) and print robot, name and MD5 "
        "(the MD5 of the bytes pendant get returns) as a table, or as JSON with --json. Like send, "
        "this is a connection of its own: it fails while another pendant is connected.",
    )
    p.add_argument("address", metavar="HOST[:PORT]", help=f"controller address (port {DEFAULT_PORT} by default)")
    p.add_argument("--robot", type=int, metavar="N", help="only the files of robot N")
    p.add_argument("--json", action="store_true", help="print one JSON array of {robot, name, MD5}")
    p.add_argument("--timeout", type=float, default=3.0, help="seconds to wait to connect and for the list (default 3)")
    _add_protocol(p)
    p.set_defaults(handler=_guard(cmd_jobs))

    names = "controller file name: job/R1/NAME.JBR, log/logInfo.0, config/params.json, or any other (kept under files/)"
    p = subparsers.add_parser(
        "get",
        help="download a file from the controller's file port",
        description="Download NAME from the file port (port 5000 by default) to DEST: '-' writes the "
        "bytes to stdout; a directory or no DEST writes the file's own name there (the current "
        "directory). Exit 4 when the controller has no such file.",
    )
    p.add_argument("address", metavar="HOST[:FILEPORT]", help=f"controller address (file port {DEFAULT_FILE_PORT} by default)")
    p.add_argument("name", metavar="NAME", help=names)
    p.add_argument("dest", metavar="DEST", nargs="?", help="local file or directory; '-' for stdout")
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for each answer (default 5)")
    p.set_defaults(handler=_guard(cmd_get))

    p = subparsers.add_parser(
        "put",
        help="upload a file to the controller's file port",
        description="Upload SRC ('-': stdin) to the file port (port 5000 by default) as NAME and print "
        "the MD5 of the bytes sent (the job list shows the same MD5 for a job file).",
    )
    p.add_argument("address", metavar="HOST[:FILEPORT]", help=f"controller address (file port {DEFAULT_FILE_PORT} by default)")
    p.add_argument("src", metavar="SRC", help="local file; '-' for stdin")
    p.add_argument("name", metavar="NAME", help=names)
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for each answer (default 5)")
    p.set_defaults(handler=_guard(cmd_put))


def _guard(fn):
    """Turn every expected failure into one line on stderr and an exit code."""

    def run(args: argparse.Namespace) -> int:
        try:
            return fn(args) or 0
        except CliError as exc:
            return _fail(args, str(exc), exc.code)
        except GenerationMismatch as exc:  # command port (probe) or file port (0x1110 answer)
            hint = PROTOCOL_HINT if getattr(args, "protocol", None) == "auto" else ""
            return _fail(args, str(exc) + hint, EXIT_GENERATION)
        except NoAnswer as exc:  # connected, nothing answered: as a request that timed out
            return _fail(args, str(exc), EXIT_FAIL)
        except ConnectError as exc:
            return _fail(args, str(exc), EXIT_CONNECT)
        except RequestTimeout as exc:
            return _fail(args, str(exc), EXIT_FAIL)
        except NotConnected as exc:
            return _fail(args, str(exc), EXIT_FAIL)
        except NoSuchFile as exc:
            return _fail(args, str(exc), EXIT_NOFILE)
        except TransferRefused as exc:
            return _fail(args, str(exc), EXIT_INPUT)
        except TransferError as exc:
            # The bare class is a failed connect; the subclasses (busy, interrupted, timeout) are failures.
            return _fail(args, str(exc), EXIT_CONNECT if type(exc) is TransferError else EXIT_FAIL)
        except ProtocolError as exc:  # unknown command, bad payload, over-long data
            return _fail(args, str(exc), EXIT_INPUT)
        except BrokenPipeError:  # output piped into head
            return 0
        except OSError as exc:  # files
            return _fail(args, f"{exc.strerror or exc}: {exc.filename}" if exc.filename else str(exc), EXIT_FAIL)
        except Exception as exc:  # a bug of ours: still one line, never a traceback
            return _fail(args, f"internal error ({type(exc).__name__}: {exc}); please report it", EXIT_FAIL)

    return run


def _fail(args: argparse.Namespace, message: str, code: int) -> int:
    command = getattr(args, "command", None) or "pendant"
    print(f"pendant {command}: {message}", file=sys.stderr)
    return code


def parse_address(text: str, default_port: int = DEFAULT_PORT) -> tuple[str, int]:
    """``host``, ``host:port``, ``[v6]:port`` or a bare IPv6 address."""
    text = text.strip()
    if not text:
        raise CliError("empty controller address", EXIT_INPUT)
    if text.startswith("["):
        host, sep, rest = text[1:].partition("]")
        if not sep:
            raise CliError(f"bad address {text!r}: missing ']'", EXIT_INPUT)
        port_text = rest[1:] if rest.startswith(":") else ""
        if rest and not rest.startswith(":"):
            raise CliError(f"bad address {text!r}", EXIT_INPUT)
    elif text.count(":") == 1:
        host, port_text = text.split(":")
    else:
        host, port_text = text, ""
    if not port_text:
        return host, default_port
    try:
        port = int(port_text)
    except ValueError:
        raise CliError(f"bad port {port_text!r} in {text!r}", EXIT_INPUT) from None
    if not 0 < port < 65536:
        raise CliError(f"port {port} out of range in {text!r}", EXIT_INPUT)
    return host or "127.0.0.1", port


def _parse_payload(text: str | None) -> Any:
    if text is None:
        return None
    try:
        return json.loads(text)
    except ValueError as exc:
        raise CliError(f"invalid JSON payload {text!r}: {exc}", EXIT_INPUT) from None


def _one_line(payload: Any) -> str:
    if isinstance(payload, (bytes, bytearray)):
        return json.dumps({"hex": bytes(payload).hex()})
    return json.dumps(payload, ensure_ascii=False, separators=(",", ":"))


# ------------------------------------------------------------------ send


def cmd_send(args: argparse.Namespace) -> int:
    host, port = parse_address(args.address)
    if args.timeout <= 0:
        raise CliError("--timeout must be positive", EXIT_INPUT)
    if args.script is not None:
        if args.cmd is not None:
            raise CliError("give either CMD [JSON] or --script, not both", EXIT_INPUT)
        steps = parse_script(_read_script(args.script), validate=not args.no_validate)
        return asyncio.run(_send_script(host, port, steps, args))
    if args.cmd is None:
        raise CliError("missing CMD (or --script FILE)", EXIT_INPUT)
    code = _command(args.cmd)  # UnknownCommand -> exit 2
    payload = _parse_payload(args.payload)
    if not args.no_validate:
        _require_payload(code, payload)
        _check_payload(code, payload)  # before connecting: a refused payload sends nothing, not even the probe
    return asyncio.run(_send(host, port, code, payload, args))


def _command(text: str) -> int:
    """A command word by hex or name; bare digits get a hint (0x2002, not 2002: is 2002 hex or decimal?)."""
    try:
        return ControllerClient.command_code(text)
    except ProtocolError as exc:
        t = text.strip()
        hints = []
        if len(t) == 4 and all(c in "0123456789abcdefABCDEF" for c in t) and CATALOG.get(int(t, 16)):
            hints.append(f"write hex with 0x: 0x{t.upper()}")
        if t.isdigit() and CATALOG.get(int(t)):
            hints.append(f"decimal {t} is 0x{int(t):04X}")
        if hints:
            raise CliError(f"{exc} ({'; '.join(hints)})", EXIT_INPUT) from None
        raise


def _require_payload(code: int, payload: Any) -> None:
    """A SET or action sent without JSON when its model needs fields: say so instead of sending
    empty data the controller refuses in a message nobody sees (send prints no pushes)."""
    entry = CATALOG.get(code)
    if payload is not None or entry is None or entry.kind not in ("set", "action") or entry.model_cls is None:
        return
    from protocol.models import dump_outbound

    try:
        dump_outbound(code, {})
    except ProtocolError as exc:
        raise CliError(f"{exc} (give the JSON payload, e.g. {_example(entry)})", EXIT_INPUT) from None


def _check_payload(code: int, payload: Any) -> None:
    """The client's own payload check, run before connecting (raises PayloadError -> exit 2)."""
    if isinstance(payload, dict) and CATALOG.get(code) is not None:
        from protocol.models import dump_outbound

        dump_outbound(code, payload)


def _example(entry) -> str:
    fields = [n for n, f in entry.model_cls.model_fields.items() if f.is_required()]
    return "'{" + ", ".join(f'"{n}": ...' for n in fields) + "}'"


def _read_script(name: str) -> str:
    try:
        if name == "-":
            return sys.stdin.read()
        with open(name, encoding="utf-8") as f:
            return f.read()
    except UnicodeDecodeError as exc:
        raise CliError(f"script {name} is not UTF-8 text: {exc}", EXIT_INPUT) from None


def parse_script(text: str, validate: bool = True) -> list[tuple]:
    """Script lines -> steps ``("send", line, code, payload, times, interval)`` or ``("sleep", line, s)``.

    Everything is checked here, before connecting, so a typo on line 9 sends nothing at all.
    """
    steps: list[tuple] = []
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        word, rest = _split(line)
        try:
            if word.lower() == "sleep":
                steps.append(("sleep", number, _seconds(rest)))
                continue
            times, interval = 1, 0.0
            if word.lower() == "repeat":
                count, rest = _split(rest)
                seconds, rest = _split(rest)
                try:
                    times = int(count)
                except ValueError:
                    raise CliError(f"repeat needs a count, not {count!r}", EXIT_INPUT) from None
                if times < 1:
                    raise CliError("repeat count must be at least 1", EXIT_INPUT)
                interval = _seconds(seconds)
                word, rest = _split(rest)
                if not word:
                    raise CliError("repeat N SECONDS needs a command", EXIT_INPUT)
            code = _command(word)
            payload = _parse_payload(rest.strip() or None)
            if validate:
                _require_payload(code, payload)
        except (CliError, ProtocolError) as exc:
            raise CliError(f"script line {number}: {exc}", EXIT_INPUT) from None
        steps.append(("send", number, code, payload, times, interval))
    if not steps:
        raise CliError("the script has no commands", EXIT_INPUT)
    return steps


def _split(text: str) -> tuple[str, str]:
    """First word and the rest, split at any whitespace (tabs too)."""
    parts = text.split(None, 1)
    return (parts[0], parts[1].strip()) if len(parts) == 2 else (parts[0] if parts else "", "")


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise CliError(f"expected seconds, not {text!r}", EXIT_INPUT) from None
    if not 0 <= value <= 3600:
        raise CliError(f"seconds out of range (0-3600): {text}", EXIT_INPUT)
    return value


async def _send_script(host: str, port: int, steps: list[tuple], args: argparse.Namespace) -> int:
    client = _client(args, heartbeat_interval=2.0, link_timeout=None, reconnect=False, trace=args.trace)
    _watch_on_stderr(client, args)
    validate = not args.no_validate
    try:
        await client.connect(host, port, timeout=args.timeout)
        for step in steps:
            if step[0] == "sleep":
                await asyncio.sleep(step[2])
                continue
            _, number, code, payload, times, interval = step
            for i in range(times):
                if i:
                    await asyncio.sleep(interval)
                try:
                    await _send_one(client, code, payload, args.timeout, validate)
                except CliError as exc:
                    raise CliError(f"script line {number}: {exc}", exc.code) from None
                except ClientError as exc:  # a lost link
                    raise CliError(f"script line {number}: {exc}", EXIT_FAIL) from None
                except ProtocolError as exc:  # a payload the model refuses
                    raise CliError(f"script line {number}: {exc}", EXIT_INPUT) from None
        # As after a single send: a controller that hangs up on us is reported, not hidden.
        end = time.monotonic() + LINGER
        while client.connected and time.monotonic() < end:
            await asyncio.sleep(0.01)
        if not client.connected:
            raise NotConnected(f"link to {client.address} lost: {client.detail}")
    finally:
        await client.close()  # stops every axis the script jogged
    return 0


async def _send_one(client: ControllerClient, code: int, payload: Any, timeout: float, validate: bool) -> None:
    if not ControllerClient.reply_words(code):
        await client.send(code, payload, validate=validate)
        return
    try:
        result = await client.request(code, payload, timeout=timeout, validate=validate)
    except RequestTimeout as exc:
        raise CliError(f"no {CATALOG.name(exc.reply)} reply to {CATALOG.name(code)} within {timeout:g} s{exc.partial}") from None
    sys.stdout.write(_one_line(result) + "\n")
    sys.stdout.flush()


async def _send(host: str, port: int, code: int, payload: Any, args: argparse.Namespace) -> int:
    client = _client(args, heartbeat_interval=None, link_timeout=None, reconnect=False, trace=args.trace)
    _watch_on_stderr(client, args)
    validate = not args.no_validate
    deadline = time.monotonic() + args.timeout
    try:
        await client.connect(host, port, timeout=args.timeout)
        if ControllerClient.reply_words(code):
            remaining = max(0.05, deadline - time.monotonic())
            try:
                result = await client.request(code, payload, timeout=remaining, validate=validate)
            except RequestTimeout as exc:  # say it with the user's own timeout
                raise CliError(
                    f"no {CATALOG.name(exc.reply)} reply to {CATALOG.name(code)} within {args.timeout:g} s{exc.partial}"
                ) from None
            sys.stdout.write(_one_line(result) + "\n")
            sys.stdout.flush()
        else:
            await client.send(code, payload, validate=validate)
            # No reply to wait for; linger a moment so a controller that hangs up on us (busy with
            # another pendant) is reported instead of a silent success.
            linger = min(LINGER, max(0.0, deadline - time.monotonic()))
            end = time.monotonic() + linger
            while client.connected and time.monotonic() < end:
                await asyncio.sleep(0.01)
            if not client.connected:
                raise NotConnected(f"link to {client.address} lost after sending: {client.detail}")
    finally:
        await client.close()
    return 0


def _watch_on_stderr(client: ControllerClient, args: argparse.Namespace) -> None:
    """--watch: the controller takes one pendant, so pendant watch cannot run beside a send."""
    if not getattr(args, "watch", False):
        return
    err = _console(stderr=True)
    hide = {client._hb_echo_code}

    def on_frame(frame: Frame, payload: Any) -> None:
        if frame.command in hide:
            return
        raw = isinstance(payload, (bytes, bytearray))
        err.print(_frame_text(time.time(), frame.command, None if raw else payload, frame.data if raw else None))

    client.subscribe(None, on_frame)


# ------------------------------------------------------------------ watch


def _console(stderr: bool = False):
    from rich.console import Console

    return Console(stderr=stderr, highlight=False, soft_wrap=True)


def _frame_text(t: float | None, command: int, payload: Any, data: bytes | None = None, direction: str | None = None):
    from rich.text import Text

    line = Text()
    if t is not None:
        line.append(datetime.fromtimestamp(t).strftime("%H:%M:%S.%f")[:-3] + " ", style="dim")
    if direction:
        line.append(f"{direction} ", style="magenta" if direction == "tx" else "cyan")
    line.append(f"0x{command:04X}", style="bold")
    line.append(f" {CATALOG.name(command)}", style="green" if CATALOG.get(command) else "yellow")
    if payload is not None:
        line.append(" " + _one_line(payload))
    elif data:
        line.append(f" hex {data.hex(' ')}", style="yellow")
    return line


def cmd_watch(args: argparse.Namespace) -> int:
    host, port = parse_address(args.address)
    only = {_command(c) for c in args.only} or None
    return asyncio.run(_watch(host, port, only, args))


async def _watch(host: str, port: int, only: set[int] | None, args: argparse.Namespace) -> int:
    out = _console()
    err = _console(stderr=True)
    client = _client(args, reconnect=True, trace=args.trace)
    hide = {client._hb_echo_code} if args.hide_heartbeat else set()

    def on_state(state, detail) -> None:
        err.print(f"[{state.value}] {detail}", style="dim", markup=False)
        if state is ConnectionState.CLOSED and client.verdict is not None and not client.verdict.ok:
            stopped.set()  # a reconnect found a controller of another generation: it stopped there

    def on_frame(frame: Frame, payload: Any) -> None:
        if frame.command in hide:
            return
        if isinstance(payload, (bytes, bytearray)):
            out.print(_frame_text(time.time(), frame.command, None, frame.data))
        else:
            out.print(_frame_text(time.time(), frame.command, payload))

    client.on_state_change(on_state)
    client.subscribe(sorted(only) if only else None, on_frame)
    # SIGTERM and SIGHUP (the SSH session went away) end the watch cleanly, like Ctrl-C.
    stopped = asyncio.Event()
    got: list[int] = []
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGTERM, signal.SIGHUP):
        try:
            loop.add_signal_handler(sig, lambda sig=sig: (got.append(sig), stopped.set()))
        except (NotImplementedError, RuntimeError, ValueError):  # not on this platform / thread
            pass
    try:
        await client.connect(host, port, timeout=args.timeout)
        await stopped.wait()
        if not got:
            raise GenerationMismatch(client.verdict)
        return 128 + got[0]
    finally:
        await client.close()


# ---------------------------------------------------------------- catalog


def cmd_catalog(args: argparse.Namespace) -> int:
    commands = list(CATALOG) if not args.query else CATALOG.search(args.query)
    if not commands:
        raise CliError(f"no command matches {args.query!r}", EXIT_FAIL)
    rows = []
    for c in commands:
        reply = " ".join(f"0x{w:04X}" for w in ControllerClient.reply_words(c.code))
        rows.append((c.hex, c.name, reply, c.describe("zh" if args.zh else "en")))
    if not sys.stdout.isatty():
        # Piped (grep, less): one line per command, never wrapped.
        width = max(len(r[1]) for r in rows)
        rwidth = max(len(r[2]) for r in rows)
        for code, name, reply, text in rows:
            sys.stdout.write(f"{code}  {name:<{width}}  {reply:<{rwidth}}  {text}".rstrip() + "\n")
        return 0
    from rich.table import Table

    table = Table(show_header=True, header_style="bold", box=None, pad_edge=False)
    table.add_column("code", no_wrap=True)
    table.add_column("name", no_wrap=True, style="green")
    table.add_column("reply", no_wrap=True)
    table.add_column("description")
    for row in rows:
        table.add_row(*row)
    _console().print(table)
    return 0


# ----------------------------------------------------------------- decode


def cmd_decode(args: argparse.Namespace) -> int:
    if args.file and args.file != "-":
        with open(args.file, "rb") as f:
            raw = f.read()
    else:
        raw = sys.stdin.buffer.read()
    out = _console()
    stripped = raw.lstrip()
    if stripped.startswith(b"{"):
        records = _decode_trace(raw)
        for record in records:
            out.print(
                _frame_text(
                    float(record["t"]) if isinstance(record.get("t"), (int, float)) else None,
                    record["cmd"],
                    record.get("payload"),
                    record_data(record),
                    record.get("dir"),
                )
            )
        return 0
    if stripped[:2] == b"\x4e\x66" or not _looks_textual(stripped):
        data = raw  # a raw capture
    else:
        try:
            data = parse_hex(raw.decode("ascii"))
        except (UnicodeDecodeError, ProtocolError) as exc:
            raise CliError(f"input is neither hex, a trace nor a raw capture: {exc}", EXIT_INPUT) from None
    decoder = FrameDecoder()
    frames = decoder.feed(data)
    for frame in frames:
        try:
            payload = frame.json()
        except ProtocolError:
            payload = None
        out.print(_frame_text(None, frame.command, payload, frame.data).append(f"  ({len(frame.data)} bytes)", style="dim"))
    stats = decoder.stats
    leftover = decoder.buffered
    notes = []
    if stats.bad_crc:
        notes.append(f"{stats.bad_crc} frame(s) with a bad CRC dropped")
    if stats.skipped_bytes:
        notes.append(f"{stats.skipped_bytes} byte(s) outside frames skipped")
    if leftover:
        notes.append(f"{leftover} trailing byte(s) of an incomplete frame")
    if notes or not frames:
        _console(stderr=True).print(f"{len(frames)} frame(s); " + "; ".join(notes or ["no frame found"]), style="dim", markup=False)
    return 0 if frames else EXIT_FAIL


def _looks_textual(data: bytes) -> bool:
    return all(32 <= b < 127 or b in (9, 10, 13) for b in data[:4096])


def _decode_trace(raw: bytes) -> Iterable[dict[str, Any]]:
    import io

    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CliError(f"trace is not UTF-8 text: {exc}", EXIT_INPUT) from None
    try:
        records = list(read_trace(io.StringIO(text)))
        for r in records:
            record_data(r)  # validates "hex"
    except (ProtocolError, ValueError) as exc:  # bad lines, bad hex
        raise CliError(str(exc), EXIT_INPUT) from None
    return records


# ------------------------------------------------------------- job files


def cmd_jobs(args: argparse.Namespace) -> int:
    if args.robot is not None and not 1 <= args.robot <= 4:
        raise CliError(f"--robot {args.robot}: robots are numbered 1 to 4", EXIT_INPUT)
    host, port = parse_address(args.address)
    reply = asyncio.run(_jobs(host, port, args))
    rows = job_rows(reply)
    if args.robot is not None:
        rows = [r for r in rows if r["robot"] == args.robot]
    if args.json:
        sys.stdout.write(json.dumps(rows, ensure_ascii=False) + "\n")
        return 0
    if not rows:
        _console(stderr=True).print("no job files" + (f" for robot {args.robot}" if args.robot else ""), markup=False)
        return 0
    from rich.table import Table

    table = Table(show_header=True, header_style="bold", box=None, pad_edge=False)
    table.add_column("robot", no_wrap=True, justify="right")
    table.add_column("name", no_wrap=True, style="green")
    sized = any("size" in r for r in rows)
    if sized:
        table.add_column("size", no_wrap=True, justify="right")
    table.add_column("MD5", no_wrap=True)
    for r in rows:
        cells = [str(r["robot"]), r["name"]] + ([str(r.get("size", ""))] if sized else []) + [r["MD5"]]
        table.add_row(*cells)
    _console().print(table)
    return 0


async def _jobs(host: str, port: int, args: argparse.Namespace) -> Any:
    client = _client(args, heartbeat_interval=None, link_timeout=None, reconnect=False)
    try:
        await client.connect(host, port, timeout=args.timeout)
        return await client.request("JOBFILE_LIST_INQUIRE", None, timeout=args.timeout)
    finally:
        await client.close()


def job_rows(reply: Any) -> list[dict[str, Any]]:
    """The multi-frame 0x5532 reply as rows ``{robot, name, MD5[, size, time]}``, parsed by
    ``protocol.jobfiles.parse_job_list`` (the Programs page's parser); odd entries are skipped."""
    from protocol.jobfiles import parse_job_list

    rows: list[dict[str, Any]] = []
    for robot, entries in parse_job_list(reply)[0].items():
        for r in entries:
            row: dict[str, Any] = {"robot": robot, "name": r.name, "MD5": r.md5}
            if r.size is not None:  # where the controller says (the simulator does)
                row["size"] = r.size
            if r.time is not None:
                row["time"] = r.time
            rows.append(row)
    return rows


def check_file_name(name: str) -> str:
    """Refuse, before connecting, names that could reach outside the controller's file area."""
    text = name.strip()
    parts = text.replace("\\", "/").split("/")
    if not text or "\x00" in text or ".." in parts or (text.startswith("/") and not text.startswith(("/job/", "/log/"))):
        raise CliError(f"file name {name!r} is not allowed (no '..', no absolute paths)", EXIT_INPUT)
    return text


def cmd_get(args: argparse.Namespace) -> int:
    host, port = parse_address(args.address, DEFAULT_FILE_PORT)
    name = check_file_name(args.name)
    target = None
    if args.dest != "-":
        import os

        base = name.rstrip("/").rsplit("/", 1)[-1]
        target = args.dest or base
        if os.path.isdir(target):
            target = os.path.join(target, base)
    data = asyncio.run(download(host, port, name, timeout=args.timeout))
    if target is None:
        sys.stdout.buffer.write(data)
        sys.stdout.flush()
        return 0
    with open(target, "wb") as f:
        f.write(data)
    _console(stderr=True).print(f"{name}: {len(data)} bytes -> {target}", markup=False)
    return 0


def cmd_put(args: argparse.Namespace) -> int:
    host, port = parse_address(args.address, DEFAULT_FILE_PORT)
    name = check_file_name(args.name)
    if args.src == "-":
        data = sys.stdin.buffer.read()
    else:
        with open(args.src, "rb") as f:
            data = f.read()
    md5 = asyncio.run(upload(host, port, name, data, timeout=args.timeout))
    sys.stdout.write(f"{md5}  {name}\n")
    return 0


__all__ = ["add_commands", "parse_address", "parse_script", "job_rows", "check_file_name", "TraceWriter"]
