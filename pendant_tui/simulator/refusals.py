"""Refusals of the job, runner, variable and craft handlers, and their message codes.

One exception base (:class:`Refusal`, with the operator texts in English and Chinese and a message
code), one helper for the robot a request addresses, and one handler guard that turns a refusal
into a controller message instead of a traceback. ``jobs.JobError`` and ``runner.RunError`` are
its subclasses; each module's guard catches only its own class.

Message codes (the ``code`` of 0x2B03/0x2B04/0x2B05). Like core.py's (1101 servo, 1401 speed, 3102
axis...), a code names one kind of problem; the thousands say the area: 61xx job files, 62xx
running jobs, 63xx variables and calibration, 64xx crafts (pallet, weld), 65xx IO.
"""

from __future__ import annotations

from typing import Any, Callable

# --- job files (jobs.py)
JOB_REFUSED = 6101  #: a job file operation refused (bad request field, generic)
JOB_NO_ROBOT = 6102  #: the request names a robot this controller does not have
JOB_NOT_FOUND = 6103  #: no such job file
JOB_EXISTS = 6104  #: a job file of that name exists already
JOB_BAD_NAME = 6105  #: not a job file name or suffix
JOB_UNREADABLE = 6106  #: a job file that cannot be parsed
JOB_RUNNING = 6107  #: the job is running: stop it before changing it
JOB_NOT_OPEN = 6108  #: an edit with no job open
JOB_BAD_EDIT = 6109  #: an instruction, point or local variable edit that cannot be applied
JOBS_DELETED = 6150  #: info: all job files of a robot deleted
# --- running jobs (runner.py)
RUN_REFUSED = 6201  #: a run/step/queue request refused (generic)
RUN_NO_ROBOT = 6202  #: the request names a robot this controller does not have
RUN_FAILED = 6203  #: a running job stopped on an error (the text says which line and why)
RUN_NOT_SIMULATED = 6204  #: warning: an instruction the simulator skips
RUN_NOT_READY = 6205  #: mode or servo do not allow running now
RUN_BUSY = 6206  #: a job is already running on that robot
# --- variables, global points, calibration (vars.py)
VAR_REFUSED = 6301  #: a global point/variable/table write with invalid data
TOOL_CALIBRATION_FAILED = 6302  #: the 7-point tool calibration could not compute a tool
USER_CALIBRATION_FAILED = 6303  #: the 3-point user frame calibration could not compute a frame
CALIBRATED = 6350  #: info: a tool calibrated (the text gives its TCP error)
# --- crafts (crafts.py)
CRAFT_REFUSED = 6401  #: a pallet request with an invalid payload
WELD_REFUSED = 6402  #: a weld operation of an unknown type
# --- IO (iofunc.py)
IO_REFUSED = 6501  #: an IO write, port name or IO function setting refused (no such port, bad value...)
IO_SAFETY = 6502  #: safety monitoring (0x2F31) stopped a robot: safety screen or IO quick stop
IO_MESSAGE = 6550  #: info: a message triggered by an input or output (0x2F41/0x2F44)

#: every code above with its meaning (for docs, and to keep them distinct: see tests)
CODES: dict[int, str] = {
    v: k for k, v in dict(globals()).items() if k.isupper() and isinstance(v, int) and 6000 <= v < 7000
}


class Refusal(Exception):
    """A refused operation; ``en``/``zh`` are the operator texts, ``code`` the message code."""

    code = 0  # subclasses set their area's generic code

    def __init__(self, en: str, zh: str = "", code: int | None = None):
        super().__init__(en)
        self.en = en
        self.zh = zh or en
        if code is not None:
            self.code = code


def request_robot(sim, req, error: type[Refusal] = Refusal, code: int | None = None) -> int:
    """The request's robot; without a ``robot`` field (0x3121 has none) the current robot.
    A robot the controller does not have raises ``error``."""
    from .jobs import robot_count

    if not (isinstance(req.payload, dict) and "robot" in req.payload):
        return int(getattr(sim, "current_robot", 1) or 1)
    r = req.robot
    n = robot_count(sim)
    if not 1 <= r <= n:
        raise error(f"robot {r} does not exist (this controller has {n})", f"机器人{r}不存在", code)
    return r


def guard(error: type[Refusal], report: Callable[[Any, int, Refusal], None]):
    """Decorator for ``handler(sim, req)``: an ``error`` raised inside goes to ``report(sim, robot,
    exc)`` (an error message the operator reads), never up as a traceback."""

    def decorate(fn):
        def wrapper(sim, req):
            try:
                return fn(sim, req)
            except error as exc:
                report(sim, req.robot, exc)

        wrapper.__name__ = fn.__name__
        wrapper.__doc__ = fn.__doc__
        return wrapper

    return decorate
