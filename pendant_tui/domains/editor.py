"""The program editor's domain: the open job as the controller holds it, and every edit of it.

The controller is the truth. ``open(job)`` sends 0x3114 and reads the job file through the file
port (docs/job-format.md); ``apply(edits)`` sends the edit words (0x3121 insert, 0x3122 modify,
0x3123 delete, after 0x3124/0x3125 for points), waits for the job list as a barrier (the edit
words get no reply), re-reads the job and compares it with what the edits should have made. A
difference is kept as a unified diff (``ed_diff``) and the editor shows what the controller
holds (the job is reloaded); an edit that was verified goes on the undo stack, whose entries are
the inverse sequences of edit words (``protocol.jobedit.invert``).

A job changed on the controller by someone else (a second pendant, ``pendant job apply``) is
noticed by the MD5 the job list (0x5532) gives for it, compared with the MD5 of the bytes this
editor read (``ed_md5``, updated by every verified edit and reload): the cheapest honest signal,
one list frame per ten jobs, no download. It is asked while the editor page is shown (poll kind
``edjob``, every 5 s, at once when the page is shown) and before every edit is sent: an edit to
a job that changed underneath is not sent (``ed_elsewhere`` holds the MD5 listed now).

The clipboard (``ed_clip``: instructions, copied or cut) is the editor's, not the job's: it
survives opening another job. A pasted motion line keeps its point name (the same ``P0001``):
in the job it came from that is the same point; in another job the point of that name is used,
or, when the job has none, the syntax check reports it undefined.

Pages read ``store.editor.state`` (fields start with ``ed_``) and call the intents below; every
intent that talks to the controller is a coroutine (run it in a worker). Status texts are i18n
ids with their arguments (``ed_status = ("ed.st.verified", {...})``): the page translates them.
A reason from ``protocol/`` (an :class:`EditError`) is in ``why`` as English, with ``why_id``
(``ed.err.<code>``) and ``why_args`` for the page's translation.
"""

from __future__ import annotations

import asyncio
import difflib
import hashlib
import re
import time
from dataclasses import dataclass, field
from typing import Any, Sequence

from protocol.filetransfer import download
from protocol.instructions import Instruction, ListingError
from protocol.jobcheck import Problem, check_program
from protocol.jobfiles import parse_job_list
from protocol.jobedit import (
    Edit,
    EditError,
    apply_edits,
    check_instructions,
    format_listing,
    invert,
    job_file_listing,
    job_file_points,
    job_instructions,
    same_listing,
)
from protocol.models import dump_outbound
from protocol.models.base import PayloadError
from protocol.models.jobs import split_job_name

from .base import Domain, Poll, num

#: The file port of a real controller (the embedded simulator's is set by the page).
_LINE_RE = re.compile(r"(?:line\s+(\d+)|第\s*(\d+)\s*行)", re.I)
_POINT_NAME = re.compile(r"^P(\d{1,5})$", re.I)


@dataclass
class EditorState:
    ed_job: str = ""  # the open job's file name (Q1.JBR); "" none
    ed_robot: int = 1
    ed_lines: list[Instruction] = field(default_factory=list)  # between NOP and END
    ed_points: dict[str, dict] = field(default_factory=dict)  # the job's /POS
    ed_md5: str = ""  # of the bytes opened
    ed_readonly: str = ""  # why the job cannot be edited ("" editable): a file this pendant cannot read
    ed_loading: bool = False
    ed_busy: str = ""  # what is in flight (i18n id), "" nothing
    ed_status: tuple[str, dict] | None = None  # last outcome: (i18n id, args)
    ed_error: bool = False  # ed_status is a failure
    ed_diff: list[str] = field(default_factory=list)  # verification: expected vs controller
    ed_problems: list[Problem] = field(default_factory=list)  # the last syntax check
    ed_version: int = 0  # bumps at every (re)load and verified edit
    ed_undo: list[list[Edit]] = field(default_factory=list)
    ed_redo: list[list[Edit]] = field(default_factory=list)
    ed_runtime_error: tuple[int, str] | None = None  # (line, message) the controller pushed
    ed_kind: str = "MOVJ"  # the motion type the last teach used
    ed_clip: list[Instruction] = field(default_factory=list)  # the clipboard: kept across jobs
    ed_clip_from: str = ""  # the job the clipboard was copied from
    ed_elsewhere: str = ""  # changed on the controller by someone else: the MD5 listed now ("gone": not listed)
    ed_elsewhere_refused: int = 0  # bumps when an edit was not sent because of it (the page offers the reload)
    ed_reverse: bool | None = None  # run order (0x2406 ``switch``): True reverse, False forward, None unknown


class EditorDomain(Domain):
    NAME = "editor"
    STATE = EditorState
    # While the editor page is shown: has the open job changed on the controller (job list MD5)?
    POLLS = {"edjob": Poll(fast=5.0, background=None)}

    def __init__(self, core) -> None:
        super().__init__(core)
        self.timeout = 5.0
        self._heard: list[str] = []  # refusals (error/warning messages) of the current robot
        self._lock = asyncio.Lock()

    # ---------------------------------------------------------------- what the core calls
    def handlers(self):
        from protocol.catalog import CATALOG

        out = {}
        for name in ("ERROR_CODE", "WARING_CODE"):
            code = CATALOG.find(name)
            if code is not None:
                out[code.code] = self._refusal
        out[CATALOG.code("REVERSEORDER_RUN_RESPOND")] = self._reverse_reply
        return out

    async def sync(self) -> None:
        await self.ask("REVERSEORDER_RUN_INQUIRE", {"robot": self.run_robot}, timeout=1.0)

    def _reverse_reply(self, p: dict, _code: int, _raw: Any) -> None:
        if not isinstance(p, dict):
            return
        rb = num(p.get("robot"))
        if rb is not None and rb not in (0, self.run_robot):
            return
        v = p.get("switch")
        self.set("ed_reverse", v if isinstance(v, bool) else str(v).strip().lower() in ("1", "true"))

    def _refusal(self, p: dict, code: int, raw: Any) -> None:
        if self.for_other_robot(p):
            return
        text = _text(p, raw)
        self._heard.append(text)
        s = self.state
        if not s.ed_job or code != _error_code():
            return
        stem = split_job_name(s.ed_job)[0]
        m = _LINE_RE.search(text)
        if m and stem and stem.upper() in text.upper():
            line = int(m.group(1) or m.group(2))
            self.set("ed_runtime_error", (line, text))

    # ---------------------------------------------------------------- reading
    @property
    def stem(self) -> str:
        return split_job_name(self.state.ed_job)[0] if self.state.ed_job else ""

    def word_name(self) -> str:
        """The job's name as the words carry it (the bare name for .JBR, else with its suffix)."""
        stem, suffix = split_job_name(self.state.ed_job)
        return stem if suffix == ".JBR" else stem + suffix

    def running(self) -> bool:
        """Is the open job the one the controller runs now?"""
        s = self.core.state
        if not self.state.ed_job or s.run_status not in (1, 2):
            return False
        return bool(s.job) and split_job_name(str(s.job))[0].upper() == self.stem.upper()

    def edit_block(self) -> str | None:
        """Why an edit cannot be made now (an i18n id), or None."""
        s = self.state
        if not s.ed_job:
            return "ed.why.no_job"
        if s.ed_readonly:
            return "ed.why.readonly"
        if self.running():
            return "ed.why.running"
        if s.ed_busy:
            return "ed.why.busy"
        if not self.core.state.connected:
            return "ed.why.offline"
        return None

    def _status(self, key: str, error: bool = False, **args: Any) -> None:
        self.set("ed_status", (key, args))
        self.set("ed_error", error)

    async def _download(self, name: str) -> bytes:
        return await download(self.core.host, self.core.file_port, f"job/R{self.state.ed_robot}/{name}", timeout=self.timeout)

    async def open(self, job: str, robot: int | None = None) -> bool:
        """0x3114 and the job's text through the file port. A file that does not parse opens
        read-only with the reason (``ed_readonly``); False when nothing could be read."""
        stem, suffix = split_job_name(job.strip())
        if not stem:
            self._status("ed.st.no_name", error=True)
            self.flush()
            return False
        fname = stem + suffix
        self.set("ed_job", fname)
        if int(robot or self.robot) != self.state.ed_robot:
            self.set("ed_reverse", None)  # another robot's order: ask it
        self.set("ed_robot", int(robot or self.robot))
        self.queue("REVERSEORDER_RUN_INQUIRE", {"robot": self.state.ed_robot})
        self.set("ed_undo", [])
        self.set("ed_redo", [])
        self.set("ed_diff", [])
        self.set("ed_problems", [])
        self.set("ed_runtime_error", None)
        self.set("ed_md5", "")  # until it is read: no MD5 to compare (never the last job's)
        self.set("ed_elsewhere", "")
        self.queue("JOBFILE_OPEN", {"robot": self.state.ed_robot, "jobName": self.word_name()})
        ok = await self.reload()
        if ok:
            self._status("ed.st.opened", job=fname, n=len(self.state.ed_lines) + 2)
        self.flush()
        return ok

    async def reload(self, forget_undo: bool = False) -> bool:
        """Read the job again (the controller is the truth). ``forget_undo``: the job changed
        elsewhere, so the undo/redo batches (line numbers of the old job) no longer apply."""
        s = self.state
        if forget_undo:
            self.set("ed_undo", [])
            self.set("ed_redo", [])
        self.set("ed_loading", True)
        self.flush()
        try:
            data = await self._download(s.ed_job)
        except Exception as exc:  # a TransferError, a refused connection: say it, keep what is shown
            self.set("ed_loading", False)
            self._status("ed.st.read_failed", error=True, job=s.ed_job, why=str(exc) or type(exc).__name__)
            self.flush()
            return False
        self._take(data)
        self.set("ed_loading", False)
        if forget_undo:
            self._status("ed.st.reloaded_elsewhere", job=s.ed_job, n=len(s.ed_lines) + 2)
        self.flush()
        return True

    def _take(self, data: bytes) -> list[Instruction] | None:
        """What a download says the job is; None when it does not parse (then read-only)."""
        try:
            lines = job_instructions(data)
            readonly = ""
        except ListingError as exc:
            lines, readonly = None, str(exc)
        self.set("ed_md5", hashlib.md5(data).hexdigest())
        self.set("ed_elsewhere", "")  # what is shown is what the controller holds now
        self.set("ed_readonly", readonly)
        self.set("ed_points", job_file_points(data))
        if lines is None:
            try:
                text = job_file_listing(data)
            except ListingError:
                text = ""
            # shown as comments-only lines: the page draws them as text, nothing is editable
            self.raw_text = text
            self.set("ed_lines", [])
        else:
            self.raw_text = ""
            self.set("ed_lines", lines)
        self.set("ed_version", self.state.ed_version + 1)
        return lines

    raw_text = ""  # the unparsed listing of a read-only job

    # ---------------------------------------------------------------- changed elsewhere
    async def poll(self, kind: str) -> None:
        if kind == "edjob":
            await self.check_elsewhere()

    async def check_elsewhere(self) -> bool | None:
        """Has the open job changed on the controller since this editor read it? True/False,
        None when the job list did not answer. Skipped (False) while an edit is in flight: its
        own change is not someone else's."""
        s = self.state
        if not s.ed_job or not s.ed_md5 or s.ed_loading or self._lock.locked() or not self.core.state.connected:
            return False
        async with self._lock:
            changed = await self._elsewhere()
        self.flush()
        return changed

    async def _elsewhere(self) -> bool | None:
        s = self.state
        reply = await self.ask("JOBFILE_LIST_INQUIRE", None, timeout=self.timeout)
        if not isinstance(reply, dict):
            return None
        by_robot, _problems = parse_job_list(reply)
        row = next((r for r in by_robot.get(s.ed_robot, []) if r.name.upper() == s.ed_job.upper()), None)
        if row is None:
            listed = "gone"
        elif not row.md5:
            listed = s.ed_md5  # a controller that lists no MD5 gives no signal
        else:
            listed = row.md5.lower()
        changed = listed != s.ed_md5
        self.set("ed_elsewhere", listed if changed else "")
        self.checked_at = time.monotonic()
        return changed

    checked_at = 0.0  # monotonic time of the last job list compared (tests and benches wait on it)

    # ---------------------------------------------------------------- editing
    async def apply(
        self,
        edits: Sequence[Edit],
        *,
        points: Sequence[tuple[str, dict]] = (),
        undoable: bool = True,
        redo: bool = False,
        what: str = "ed.busy.edit",
    ) -> bool:
        """Send ``edits`` (after the point words ``points``: (word, robotpos)), then verify.

        Nothing is sent when the edits do not fit the job (a line that no longer exists) or an
        instruction is invalid; the reason is in ``ed_status``. Returns True when verified."""
        block = self.edit_block()
        if block is not None:
            self._status("ed.st.refused", error=True, why=block)
            self.flush()
            return False
        s = self.state
        try:
            expected = apply_edits(s.ed_lines, edits, strict=True)
            check_instructions([e.instruction for e in edits if e.instruction is not None],
                               [e.line for e in edits if e.instruction is not None])
        except (EditError, ListingError, PayloadError) as exc:
            self._status("ed.st.invalid", error=True, why=str(exc), **_why_of(exc))
            self.flush()
            return False
        async with self._lock:
            self.set("ed_busy", what)
            self.set("ed_diff", [])
            self.flush()
            try:
                # Not sent blindly to a job someone else changed since it was read
                changed = await self._elsewhere()
                if changed is None:
                    self._status("ed.st.no_list", error=True)
                    return False
                if changed:
                    self.set("ed_elsewhere_refused", s.ed_elsewhere_refused + 1)
                    self._status("ed.st.elsewhere_refused", error=True, job=s.ed_job)
                    return False
                return await self._send_and_verify(list(edits), expected, points, undoable, redo)
            finally:
                self.set("ed_busy", "")
                self.flush()

    async def _send_and_verify(self, edits, expected, points, undoable, redo) -> bool:
        s = self.state
        robot = s.ed_robot
        before = len(self._heard)
        started = time.monotonic()
        words = [("JOBFILE_OPEN", {"robot": robot, "jobName": self.word_name()})]
        words += [(word, {"robotpos": rp}) for word, rp in points]
        words += [(e.word, e.payload()) for e in edits]  # they go to the open job of the robot
        try:
            for word, payload in words:  # every word valid before the first is sent
                dump_outbound(word, payload)
        except PayloadError as exc:
            self._status("ed.st.invalid", error=True, why=str(exc))
            return False
        ok = True
        for word, payload in words:
            ok = ok and self.queue(word, payload)
        if not ok:
            self._status("ed.st.offline", error=True)
            return False
        await self._drained()
        # barrier: answered once every word before it is handled (a long paste takes the
        # controller a while: the simulator rewrites the file per word, ~6 ms on 1,000 lines)
        listed = await self.ask("JOBFILE_LIST_INQUIRE", None, timeout=self.timeout + 0.1 * len(words))
        if listed is None:
            self._status("ed.st.no_answer", error=True)
            await self.reload()
            return False
        heard = self._heard[before:]
        try:
            data = await self._download(s.ed_job)
        except Exception as exc:
            self._status("ed.st.read_failed", error=True, job=s.ed_job, why=str(exc) or type(exc).__name__)
            return False
        got = self._take(data)
        points_ok = all(_same_point(self.state.ed_points.get(rp.get("key", "")), rp) for _w, rp in points)
        if got is None or not same_listing(got, expected) or not points_ok:
            want_text = format_listing(expected).splitlines()
            got_text = format_listing(got or []).splitlines() if got is not None else [self.state.ed_readonly]
            diff = list(difflib.unified_diff(want_text, got_text, "expected", "controller", lineterm="", n=1))
            if not points_ok:
                diff.append("points: " + ", ".join(rp.get("key", "?") for _w, rp in points) + " not as sent")
            self.set("ed_diff", diff)
            self._status("ed.st.mismatch", error=True, n=len(edits), heard="; ".join(heard))
            return False
        if heard:
            self._status("ed.st.controller_said", error=True, heard="; ".join(heard))
            return False
        if undoable:
            self.set("ed_undo", [*s.ed_undo, list(edits)][-200:])
            if not redo:
                self.set("ed_redo", [])
        self.last_verify_s = time.monotonic() - started
        self._status("ed.st.verified", n=len(edits), ms=int(self.last_verify_s * 1000))
        return True

    last_verify_s = 0.0

    async def _drained(self) -> None:
        # The edit words wait in the core's one ordered sender; the barrier request must not
        # overtake them (it is written directly), so wait until the sender has written them.
        await self.core.sent()

    async def undo(self) -> bool:
        s = self.state
        if not s.ed_undo:
            self._status("ed.st.nothing_undo")
            self.flush()
            return False
        batch = s.ed_undo[-1]
        ok = await self.apply(invert(batch), undoable=False, what="ed.busy.undo")
        if ok:
            self.set("ed_undo", s.ed_undo[:-1])
            self.set("ed_redo", [*s.ed_redo, batch])
            self._status("ed.st.undone", n=len(batch))
            self.flush()
        return ok

    async def redo(self) -> bool:
        s = self.state
        if not s.ed_redo:
            self._status("ed.st.nothing_redo")
            self.flush()
            return False
        batch = s.ed_redo[-1]
        ok = await self.apply(batch, redo=True, what="ed.busy.redo")
        if ok:
            self.set("ed_redo", self.state.ed_redo[:-1])
            self.flush()
        return ok

    # -- edits by meaning (lines are the controller's: NOP = 1, first instruction 2)
    def instruction_at(self, line: int) -> Instruction | None:
        i = line - 2
        return self.state.ed_lines[i] if 0 <= i < len(self.state.ed_lines) else None

    async def insert(self, after: int, instruction: Instruction) -> bool:
        """Insert after line ``after`` (after NOP = 1 puts it first)."""
        line = min(max(after + 1, 2), len(self.state.ed_lines) + 2)
        return await self.apply([Edit("insert", line, instruction)])

    async def modify(self, line: int, instruction: Instruction, previous: Instruction | None = None) -> bool:
        """``previous``: the line as the form that edits it was opened on; when the line is no
        longer that (the job was reloaded meanwhile) nothing is sent."""
        old = self.instruction_at(line)
        if old is None:
            self._status("ed.st.no_line", error=True, line=line)
            self.flush()
            return False
        return await self.apply([Edit("modify", line, instruction, previous or old)])

    async def delete(self, lines: Sequence[int]) -> bool:
        edits = []
        for line in sorted(set(lines), reverse=True):  # from the end: the others keep their numbers
            old = self.instruction_at(line)
            if old is None:
                self._status("ed.st.no_line", error=True, line=line)
                self.flush()
                return False
            edits.append(Edit("delete", line, previous=old))
        return await self.apply(edits)

    async def toggle_comment(self, lines: Sequence[int]) -> bool:
        """Comment the lines out (``logout``), or back in when they all are."""
        olds = [(ln, self.instruction_at(ln)) for ln in sorted(set(lines))]
        if not olds or any(o is None for _, o in olds):
            self._status("ed.st.no_line", error=True, line=lines[0] if lines else 0)
            self.flush()
            return False
        on = not all(o.logout for _, o in olds)
        edits = [Edit("modify", ln, o.model_copy(update={"logout": on}), o) for ln, o in olds]
        return await self.apply(edits)

    async def move_lines(self, lines: Sequence[int], delta: int) -> bool:
        """Move a run of lines one up (-1) or down (+1): a delete and an insert."""
        lines = sorted(set(lines))
        lo, hi = lines[0], lines[-1]
        n = len(self.state.ed_lines)
        if delta < 0 and lo <= 2 or delta > 0 and hi >= n + 1:
            return False
        if delta < 0:
            moved = self.instruction_at(lo - 1)
            edits = [Edit("delete", lo - 1, previous=moved), Edit("insert", hi, moved)]
        else:
            moved = self.instruction_at(hi + 1)
            edits = [Edit("delete", hi + 1, previous=moved), Edit("insert", lo, moved)]
        return await self.apply(edits)

    # -- the clipboard
    def copy(self, lines: Sequence[int]) -> int:
        """Put the instruction lines ``lines`` on the clipboard (NOP and END are not instructions).
        Returns how many; 0 leaves the clipboard as it was."""
        got = [ins for ln in sorted(set(lines)) if (ins := self.instruction_at(ln)) is not None]
        if got:
            self.set("ed_clip", got)
            self.set("ed_clip_from", self.state.ed_job)
            self._status("ed.st.copied", n=len(got), lines=_span(min(lines), max(lines)))
        else:
            self._status("ed.st.no_line", error=True, line=min(lines) if lines else 0)
        self.flush()
        return len(got)

    async def cut(self, lines: Sequence[int]) -> bool:
        """Copy, then delete (one undoable batch); the clipboard keeps them even if the delete fails."""
        if not self.copy(lines):
            return False
        ok = await self.delete(lines)
        if ok:
            self._status("ed.st.cut", n=len(self.state.ed_clip), lines=_span(min(lines), max(lines)))
            self.flush()
        return ok

    def clip_points(self) -> tuple[list[str], list[str]]:
        """The job point names the clipboard's motion lines refer to: (all, those this job lacks)."""
        names: list[str] = []
        for ins in self.state.ed_clip:
            pid = ins.positionId or ""
            if ins.is_motion and pid and not pid.upper().startswith("G") and pid not in names:
                names.append(pid)
        return names, [nm for nm in names if nm not in self.state.ed_points]

    async def paste(self, after: int) -> bool:
        """Insert the clipboard after line ``after`` (NOP = 1 puts it first): one batch of 0x3121
        words, one undo. Motion lines keep their point names (see the module docstring)."""
        clip = list(self.state.ed_clip)
        if not clip:
            self._status("ed.st.clip_empty", error=True)
            self.flush()
            return False
        n = len(self.state.ed_lines)
        if not 1 <= after <= n + 1:
            self._status("ed.st.paste_where", error=True, line=after + 1)
            self.flush()
            return False
        first = after + 1
        ok = await self.apply([Edit("insert", first + k, ins) for k, ins in enumerate(clip)])
        if ok:
            names, missing = self.clip_points()
            key = "ed.st.pasted_missing" if missing else ("ed.st.pasted_points" if names else "ed.st.pasted")
            self._status(key, error=bool(missing), n=len(clip), lines=_span(first, first + len(clip) - 1),
                         points=", ".join(names), missing=", ".join(missing))
            self.flush()
        return ok

    def next_point(self) -> str:
        """The next free P name (after every P point and every P the listing names)."""
        used = 0
        names = list(self.state.ed_points) + [i.positionId or "" for i in self.state.ed_lines]
        for nm in names:
            m = _POINT_NAME.match(nm or "")
            if m:
                used = max(used, int(m.group(1)))
        return f"P{used + 1:04d}"

    def current_pose(self) -> tuple[int, list[float]] | None:
        """(ctype, values) of where the robot is now: joints, as the controller reports them."""
        pos = self.core.state.positions.get(0)
        if not pos or self.core.state.stale:
            return None
        return 0, [float(v) for v in pos]

    async def teach(self, after: int, kind: str, speed: float, pl: float = 0, acc: float = 10, dec: float = 10) -> bool:
        """``l``: a new point from the current position and a motion line to it after ``after``."""
        pose = self.current_pose()
        if pose is None:
            self._status("ed.st.no_position", error=True)
            self.flush()
            return False
        name = self.next_point()
        try:
            ins = Instruction.move(kind, name, speed, acc=acc, dec=dec, pl=pl)
        except PayloadError as exc:
            self._status("ed.st.invalid", error=True, why=str(exc))
            self.flush()
            return False
        self.set("ed_kind", kind.upper())
        rp = {"key": name, "ctype": pose[0], "data": pose[1]}
        line = min(max(after + 1, 2), len(self.state.ed_lines) + 2)
        ok = await self.apply([Edit("insert", line, ins)], points=[("JOB_INSERT_POS", rp)], what="ed.busy.teach")
        if ok:
            self._status("ed.st.taught", point=name, line=line)
            self.flush()
        return ok

    async def retouch(self, line: int) -> bool:
        """Re-teach the point of the motion line at ``line`` to the current position."""
        ins = self.instruction_at(line)
        pose = self.current_pose()
        if ins is None or not ins.is_motion or not ins.positionId or ins.positionId.upper().startswith("G"):
            self._status("ed.st.not_job_point", error=True, line=line)
            self.flush()
            return False
        if pose is None:
            self._status("ed.st.no_position", error=True)
            self.flush()
            return False
        rp = {"key": ins.positionId, "ctype": pose[0], "data": pose[1]}
        ok = await self.apply([], points=[("JOB_MODIFY_POS", rp)], undoable=False, what="ed.busy.teach")
        if ok:
            self._status("ed.st.retouched", point=ins.positionId)
            self.flush()
        return ok

    async def replace_all(self, new: Sequence[Instruction]) -> bool:
        """Text mode: make the job equal to ``new`` by the smallest edit sequence."""
        from protocol.jobedit import diff_listing

        edits = diff_listing(self.state.ed_lines, new)
        if not edits:
            self._status("ed.st.unchanged")
            self.flush()
            return True
        return await self.apply(edits, what="ed.busy.text")

    # ---------------------------------------------------------------- syntax check
    def check(self) -> list[Problem]:
        problems = check_program(self.state.ed_lines, self.state.ed_points)
        self.set("ed_problems", problems)
        self._status("ed.st.checked" if problems else "ed.st.check_ok", error=bool(problems), n=len(problems))
        self.flush()
        return problems

    # ---------------------------------------------------------------- running
    @property
    def run_robot(self) -> int:
        """The robot the run words go to: the open job's, else the current one."""
        return self.state.ed_robot if self.state.ed_job else self.robot

    def set_reverse(self, on: bool) -> bool:
        """0x2403: run order reverse (True) or forward; the controller answers 0x2406.
        Refused (False, the reason in ``ed_status``) while a job runs (any job: the order is the
        controller's): a moving program never turns round; stopped or paused it may."""
        if self.core.state.run_status == 2 and not self.core.state.direct_move:
            self._status("ed.st.refused", error=True, why="ed.why.order_running")
            self.flush()
            return False
        ok = self.queue("REVERSEORDER_RUN", {"robot": self.run_robot, "switch": bool(on)})
        if not ok:
            self._status("ed.st.offline", error=True)
            self.flush()
        return ok

    def run_from(self, line: int) -> bool:
        """0x2501 from ``line``; refused (with the problem list) when the check finds problems."""
        s = self.state
        if not s.ed_job:
            return False
        if s.ed_readonly:
            self._status("ed.st.refused", error=True, why="ed.why.readonly")
            self.flush()
            return False
        if self.check():
            self._status("ed.st.run_refused", error=True, n=len(s.ed_problems))
            self.flush()
            return False
        self.set("ed_runtime_error", None)
        ok = self.queue("START_JOB_RUN", {"robot": s.ed_robot, "jobname": self.word_name(), "line": max(1, int(line)), "continueRun": 0})
        self._status("ed.st.started" if ok else "ed.st.offline", error=not ok, line=line)
        self.flush()
        return ok

    def stop_run(self) -> bool:
        return self.queue("STOP_JOB_RUN", {"robot": self.state.ed_robot})

    def step_mode(self, on: bool) -> bool:
        """0x2401: 0 step (one line per start), 2 continuous."""
        return self.queue("JOBEXE_MODE_SET", {"robot": self.state.ed_robot, "type": 0 if on else 2})

    def set_cycles(self, n: int) -> bool:
        return self.queue("CYCLE_INDEX_SET", {"robot": self.state.ed_robot, "index": max(0, int(n))})

    def stop(self) -> list[tuple[str, Any]]:
        return []  # a job run is stopped by the core's STOP (0x2503 while the run status is on)


def _why_of(exc: Exception) -> dict[str, Any]:
    """The translatable form of a refusal from ``protocol/`` (empty when it has no code)."""
    if isinstance(exc, EditError):
        return {"why_id": f"ed.err.{exc.code}", "why_args": dict(exc.params)}
    return {}


def _span(lo: int, hi: int) -> str:
    """Line numbers as the status says them: ``3`` or ``3..5``."""
    return str(lo) if lo == hi else f"{lo}..{hi}"


def _error_code() -> int:
    from protocol.catalog import CATALOG

    return CATALOG.code("ERROR_CODE")


def _text(p: dict, raw: Any) -> str:
    for key in ("data", "text", "msg", "message", "content"):
        v = p.get(key)
        if isinstance(v, str) and v.strip():
            return v.strip()
    return str(raw) if raw else ""


def _same_point(got: dict | None, sent: dict) -> bool:
    if not isinstance(got, dict):
        return False
    a, b = got.get("data") or [], sent.get("data") or []
    if num(got.get("ctype"), int, 0) != num(sent.get("ctype"), int, 0) or len(a) != len(b):
        return False
    return all(abs(float(x) - float(y)) < 1e-4 for x, y in zip(a, b))


__all__ = ["EditorDomain", "EditorState"]
