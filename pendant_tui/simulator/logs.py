"""The simulated controller's own log: ``<state_dir>/log/logInfo.0``, rotated to ``logInfo.1`` ..

What a real controller keeps and 0x5542 lists (newest first), the file port serves: the
simulator's own log records (start, stop, pendants connecting and leaving, every message pushed,
transfers, faults) and the job events the runner writes. When ``logInfo.0`` would pass
:data:`MAX_BYTES` it becomes ``logInfo.1`` (``.1`` becomes ``.2``...; ``logInfo.{KEEP-1}`` is
dropped), so the folder never holds more than ``KEEP`` files.
"""

from __future__ import annotations

import asyncio
import logging
import os
import time
from pathlib import Path

NAME = "logInfo"
MAX_BYTES = 256 * 1024
KEEP = 5

_log = logging.getLogger("pendant.sim.logs")


def log_dir(state_dir: Path | str) -> Path:
    return Path(state_dir) / "log"


def rotate(d: Path, keep: int = KEEP) -> None:
    """logInfo.0 -> .1 -> ... ; the oldest beyond ``keep`` files is removed."""
    oldest = d / f"{NAME}.{keep - 1}"
    if oldest.exists():
        oldest.unlink()
    for n in range(keep - 2, -1, -1):
        src = d / f"{NAME}.{n}"
        if src.exists():
            os.replace(src, d / f"{NAME}.{n + 1}")


def append(state_dir: Path | str, text: str, *, max_bytes: int | None = None, keep: int | None = None) -> None:
    """One line (time-stamped) in ``log/logInfo.0``, rotating first when it would grow too big."""
    d = log_dir(state_dir)
    line = (time.strftime("%Y-%m-%d %H:%M:%S ") + " ".join(str(text).splitlines()) + "\n").encode("utf-8")
    limit = MAX_BYTES if max_bytes is None else max_bytes
    try:
        d.mkdir(exist_ok=True)  # not parents: a state dir removed on stop is not made again
        current = d / f"{NAME}.0"
        try:
            size = current.stat().st_size
        except FileNotFoundError:
            size = 0
        if size and size + len(line) > limit:
            rotate(d, KEEP if keep is None else keep)
        with open(current, "ab") as fh:
            fh.write(line)
    except OSError as exc:
        _log.debug("cannot write the controller log in %s: %s", d, exc)


class ControllerLogHandler(logging.Handler):
    """The ``pendant.sim`` log records of one simulator into its state dir's controller log.

    Several simulators may share a process (tests); a record belongs to the one whose event loop
    logged it, so each log holds its own controller's story only."""

    def __init__(self, state_dir: Path | str, loop: asyncio.AbstractEventLoop):
        super().__init__(logging.INFO)
        self.state_dir = Path(state_dir)
        self.loop = loop
        self.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))

    def emit(self, record: logging.LogRecord) -> None:
        if record.name == _log.name:
            return  # never about itself (a failing disk would log forever)
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            loop = None
        if loop is not self.loop:
            return
        try:
            append(self.state_dir, self.format(record))
        except Exception:  # noqa: BLE001 - logging must never break the simulator
            self.handleError(record)


def attach(state_dir: Path | str, loop: asyncio.AbstractEventLoop) -> ControllerLogHandler:
    handler = ControllerLogHandler(state_dir, loop)
    logger = logging.getLogger("pendant.sim")
    logger.addHandler(handler)
    if logger.getEffectiveLevel() > logging.INFO:
        logger.setLevel(logging.INFO)  # the controller log is written whatever the console shows
    return handler


def detach(handler: ControllerLogHandler | None) -> None:
    if handler is not None:
        logging.getLogger("pendant.sim").removeHandler(handler)
