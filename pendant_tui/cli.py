"""``pendant`` command line: no sub-command runs the app; sub-commands are tools.

Each tool family registers its sub-commands through an ``add_commands(subparsers)`` function, so
this module stays a thin dispatcher.
"""

from __future__ import annotations

import argparse
import os
import sys

#: Textual's frame rate limit for the pendant (see tune_process); frames are drawn only when something changed.
FRAMES_PER_SECOND = 120
#: How long a thread may hold the GIL while another waits (Python's default: 5 ms; see tune_process).
SWITCH_INTERVAL = 0.001


def tune_process() -> None:
    """Interpreter settings for the process that runs the pendant app (before Textual is imported).

    Textual draws at most TEXTUAL_FPS frames a second (default 60), and a frame asked for soon
    after another waits one to two frame periods (its update timer skips to the tick after next):
    while the robot moved (20 frames a second), an alarm waited up to 33 ms for its frame. The
    environment may still set it. Textual writes each frame from its own output thread: with the
    default switch interval an alarm's frame waited up to 5 ms and more for the UI thread to let go
    while it laid out the next frame (bench/bench_alarm_paint.py)."""
    os.environ.setdefault("TEXTUAL_FPS", str(FRAMES_PER_SECOND))
    sys.setswitchinterval(SWITCH_INTERVAL)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pendant",
        formatter_class=argparse.RawDescriptionHelpFormatter,  # the epilog's lines as written
        description="Terminal teach pendant. With no command, starts the pendant UI\n"
        "(on the embedded simulator unless --host is given).",
        epilog="""\
The embedded simulator listens on loopback, on free ports chosen at start unless
--sim-port/--sim-file-port fix them; the Status page shows them. The pendant holds
the command port (one pendant at a time: send, watch and jobs cannot use it). From
a second shell, put/get reach the file port and sim-io/sim-fault the control port
(--sim-port + 1):
  pendant --sim-port 6000 --sim-file-port 5000
  pendant sim-fault 127.0.0.1:6001 alarm "Collision on axis 3"
  pendant put 127.0.0.1:5000 Q1.JBR job/R1/Q1.JBR""",
    )
    parser.add_argument("--host", help="controller address (default: start the embedded simulator)")
    parser.add_argument("--port", type=int, default=None, help="controller command port (default 6000)")
    # its own dest: the sub-commands' --file-port (default 5000) must not be overwritten by this None
    parser.add_argument("--file-port", type=int, default=None, metavar="PORT", dest="controller_file_port",
                        help="controller file port for jobs and logs (default 5000)")
    parser.add_argument("--config", help="config file (TOML)")
    parser.add_argument("--language", choices=["en", "zh"], default=None, help="UI language")
    parser.add_argument("--sim-port", type=int, default=None, metavar="PORT",
                        help="embedded simulator: command port (default: any free port); its control "
                        "port for sim-io/sim-fault is PORT + 1")
    parser.add_argument("--sim-file-port", type=int, default=None, metavar="PORT",
                        help="embedded simulator: file port for put/get (default: any free port)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    from . import cli_jobs, cli_protocol

    cli_protocol.add_commands(sub)
    cli_jobs.add_commands(sub)
    try:
        from .simulator import cli as sim_cli
    except ImportError:  # simulator not built yet
        sim_cli = None
    if sim_cli is not None:
        sim_cli.add_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = getattr(args, "handler", None)
    if handler is None:
        tune_process()
        from .app import run_app

        return run_app(args) or 0
    try:
        return handler(args) or 0
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
