"""Job tools of the ``pendant`` command line: ``pendant job new|copy|rename|delete|main|show|apply``
and ``pendant pull`` / ``pendant push`` (a whole robot's jobs, MD5-verified).

What the Programs page and the program editor do, for a shell: every action is checked before
anything is sent (names, files, listings), sent over the command port, and then confirmed from the
controller itself (the job list, the main job reply, the re-read job), because the management and
edit words get no reply of their own: a refusal arrives as an error message, which is reported.

Exit codes as the other tools (cli_protocol.py): 0 ok, 1 failure (the controller refused, a
verification failed, a transfer broke), 2 bad input (a name against the rule, a listing that does
not parse, a local file that would be overwritten without --force), 3 cannot connect, 4 no such
job on the controller.
"""

from __future__ import annotations

import argparse
import asyncio
import hashlib
import os
import sys
from pathlib import Path
from typing import Any

from protocol import CATALOG, ControllerClient
from protocol import jobfiles
from protocol.filetransfer import download, upload
from protocol.instructions import ListingError
from protocol.jobedit import (
    apply_edits,
    check_instructions,
    diff_listing,
    job_file_listing,
    job_instructions,
    listing_lines,
    same_listing,
)
from protocol.models.jobs import JOB_SUFFIXES, MAX_JOB_BYTES, job_name_problem, propose_copy_name, split_job_name

from . import cli_protocol as cp
from .cli_protocol import DEFAULT_FILE_PORT, EXIT_FAIL, EXIT_INPUT, EXIT_NOFILE, CliError, job_rows, parse_address

#: Message words that carry a controller's refusal (0x2B03 error, 0x2B04 warning).
REFUSAL_WORDS = ("ERROR_CODE", "WARING_CODE")


# ------------------------------------------------------------------ argument parsing


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    job = subparsers.add_parser(
        "job",
        help="create, copy, rename, delete, show or edit a job on the controller",
        description="Manage the controller's jobs from a shell, as the Programs page does. Each action is "
        "checked first (names: start with a letter or a Chinese character, 2-30 characters, no path "
        "characters), then confirmed from the controller (the job list, the main job, the re-read job). "
        "Exit 0 ok, 1 refused or not verified, 2 bad input (nothing sent), 3 cannot connect, 4 no such job.",
    )
    actions = job.add_subparsers(dest="action", metavar="ACTION", required=True)

    p = actions.add_parser("new", help="create empty jobs (NOP, END)", description="Create each NAME as an empty job.")
    _common(p)
    p.add_argument("names", metavar="NAME", nargs="+", help="job name, optionally with its suffix (Q1, Q1.JBP)")
    p.set_defaults(handler=cp._guard(cmd_new))

    p = actions.add_parser("copy", help="copy a job", description="Copy OLD to NEW; without NEW, the first free "
                           "name with a numeric suffix (Q1 -> Q1_1) is used and printed.")
    _common(p)
    p.add_argument("old", metavar="OLD")
    p.add_argument("new", metavar="NEW", nargs="?")
    p.set_defaults(handler=cp._guard(cmd_copy))

    p = actions.add_parser("rename", help="rename a job", description="Rename OLD to NEW (refused while OLD runs).")
    _common(p)
    p.add_argument("old", metavar="OLD")
    p.add_argument("new", metavar="NEW")
    p.set_defaults(handler=cp._guard(cmd_rename))

    p = actions.add_parser(
        "delete", help="delete jobs (needs --yes)",
        description="Delete each NAME. This asks nothing: without --yes nothing is deleted (exit 2). Every "
        "NAME must exist before any is deleted.",
    )
    _common(p)
    p.add_argument("names", metavar="NAME", nargs="+")
    p.add_argument("--yes", action="store_true", help="really delete (required: the command asks nothing)")
    p.set_defaults(handler=cp._guard(cmd_delete))

    p = actions.add_parser("main", help="show or set the main job",
                           description="Without NAME print the robot's main job (0x3118); with NAME set it (0x3117) "
                           "and confirm it from the controller's answer.")
    _common(p)
    p.add_argument("name", metavar="NAME", nargs="?")
    p.set_defaults(handler=cp._guard(cmd_main))

    p = actions.add_parser("show", help="print a job's listing",
                           description="Download the job (file port) and print its listing, NOP to END, in the form "
                           "pendant job apply reads back.")
    _common(p, files=True)
    p.add_argument("name", metavar="NAME")
    p.set_defaults(handler=cp._guard(cmd_show))

    p = actions.add_parser(
        "apply", help="make a job equal to a listing file, by edit words",
        description="Apply FILE (a listing, NOP to END, as pendant job show prints it) to job NAME as the smallest "
        "sequence of insert/modify/delete words (0x3121-0x3123), then re-read the job and verify it equals FILE. "
        "A listing that does not parse is refused with its line and the reason, and nothing is sent (exit 2); a "
        "job that differs from FILE afterwards is exit 1.",
    )
    _common(p, files=True)
    p.add_argument("name", metavar="NAME")
    p.add_argument("file", metavar="FILE", help="listing file; '-' for stdin")
    p.add_argument("--dry-run", action="store_true", help="print the edits, send none")
    p.set_defaults(handler=cp._guard(cmd_apply))

    for name, help_, desc in (
        ("pull", "download all jobs of a robot to a folder",
         "Download every job of robot N into DIR (created when missing). Each file's MD5 must equal the job "
         "list's; on a mismatch the bytes are kept as NAME.partial and nothing is overwritten. A local file that "
         "differs from the controller's is never overwritten without --force (exit 2, nothing transferred)."),
        ("push", "upload a folder of jobs to a robot",
         "Upload every .JBR/.JBP/.JBPG file of DIR as robot N's jobs, then check each in the job list (MD5). "
         "A controller job that differs from the local file is never replaced without --force (exit 2, nothing "
         "transferred); names against the rule, files that are not UTF-8 text or over 8 MiB are refused first."),
    ):
        p = subparsers.add_parser(name, help=help_, description=desc)
        _common(p, files=True)
        p.add_argument("dir", metavar="DIR")
        p.add_argument("--force", action="store_true",
                       help="overwrite local files (pull) or controller jobs (push) that differ")
        p.set_defaults(handler=cp._guard(cmd_pull if name == "pull" else cmd_push))


def _common(p: argparse.ArgumentParser, files: bool = False) -> None:
    p.add_argument("address", metavar="HOST[:PORT]", help=f"controller address (port {cp.DEFAULT_PORT} by default)")
    p.add_argument("--robot", type=int, default=1, metavar="N", help="robot 1-4 (default 1)")
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for each answer (default 5)")
    if files:
        p.add_argument("--file-port", type=int, default=DEFAULT_FILE_PORT, metavar="PORT",
                       help=f"the controller's file port (default {DEFAULT_FILE_PORT})")
    cp._add_protocol(p)  # --protocol: the generation probe, as every command-port tool


# ------------------------------------------------------------------ checks before sending


def _robot(args) -> int:
    if not 1 <= args.robot <= 4:
        raise CliError(f"--robot {args.robot}: robots are numbered 1 to 4", EXIT_INPUT)
    return args.robot


def new_name(text: str) -> tuple[str, str]:
    """A name for a job to be made: the vendor's rule (exit 2 naming the rule; protocol.jobfiles)."""
    try:
        return jobfiles.new_name(text)
    except jobfiles.JobFileProblem as exc:
        raise CliError(str(exc), EXIT_INPUT) from None


def existing_name(text: str) -> tuple[str, str]:
    """A name of a job that exists: only path characters are refused (protocol.jobfiles)."""
    try:
        return jobfiles.existing_name(text)
    except jobfiles.JobFileProblem as exc:
        raise CliError(str(exc), EXIT_INPUT) from None


_file_name = jobfiles.file_name


def _check_port(port: int) -> int:
    if not 0 < port < 65536:
        raise CliError(f"--file-port {port} out of range", EXIT_INPUT)
    return port


# ------------------------------------------------------------------ the session


class Session:
    """One command-port connection that remembers the refusals (error/warning messages) it hears."""

    def __init__(self, args: argparse.Namespace):
        self.args = args
        self.host, self.port = parse_address(args.address)
        self.timeout = args.timeout
        if self.timeout <= 0:
            raise CliError("--timeout must be positive", EXIT_INPUT)
        self.robot = _robot(args)
        self.file_port = _check_port(getattr(args, "file_port", DEFAULT_FILE_PORT))
        # cli_protocol's client runs the generation probe (unless --protocol 22.07)
        self.client: ControllerClient = cp._client(args, heartbeat_interval=2.0, link_timeout=None, reconnect=False)
        self.refusals: list[str] = []
        self.client.subscribe(list(REFUSAL_WORDS), self._heard)

    def _heard(self, frame, payload: Any) -> None:
        if isinstance(payload, dict):
            robot = payload.get("robot")
            if robot in (None, self.robot) or str(robot) == str(self.robot):
                self.refusals.append(str(payload.get("data") or payload.get("code") or "refused"))

    async def __aenter__(self) -> "Session":
        await self.client.connect(self.host, self.port, timeout=self.timeout)
        return self

    async def __aexit__(self, *exc) -> None:
        await self.client.close()

    async def jobs(self) -> dict[str, dict]:
        """This robot's jobs by file name (``Q1.JBR``); the request doubles as a barrier: every
        word sent before it has been handled when its answer is complete."""
        reply = await self.client.request("JOBFILE_LIST_INQUIRE", None, timeout=self.timeout)
        summary = reply.get("summary") if isinstance(reply, dict) else None
        counts = summary.get("jobfilenum") if isinstance(summary, dict) else None
        if isinstance(counts, list) and counts and self.robot > len(counts):
            raise CliError(f"--robot {self.robot}: the controller lists jobs of {len(counts)} robot(s)", EXIT_INPUT)
        return {r["name"]: r for r in job_rows(reply) if r["robot"] == self.robot}

    async def act(self, word: str, payload: dict) -> dict[str, dict]:
        """Send a word without reply, then the list: raise with the controller's reason if it refused."""
        before = len(self.refusals)
        await self.client.send(word, payload)
        rows = await self.jobs()
        heard = self.refusals[before:]
        if heard:
            raise CliError(f"the controller refused {CATALOG.name(CATALOG.code(word))}: {'; '.join(heard)}", EXIT_FAIL)
        return rows

    def file_path(self, name: str) -> str:
        return jobfiles.job_path(self.robot, name)

    async def download(self, name: str) -> bytes:
        return await download(self.host, self.file_port, self.file_path(name), timeout=self.timeout)

    async def upload(self, name: str, data: bytes) -> str:
        return await upload(self.host, self.file_port, self.file_path(name), data, timeout=self.timeout)


def _require(rows: dict[str, dict], name: str, robot: int) -> dict:
    row = rows.get(name)
    if row is None:
        raise CliError(f"robot {robot} has no job {name}", EXIT_NOFILE)
    return row


def _say(text: str) -> None:
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


_named = jobfiles.word_name  # the spec's words carry the bare name; another suffix travels with it


# ------------------------------------------------------------------ management


def cmd_new(args) -> int:
    names = [new_name(n) for n in args.names]
    return asyncio.run(_new(args, names))


async def _new(args, names) -> int:
    async with Session(args) as s:
        rows = await s.jobs()
        for stem, suffix in names:
            if _file_name(stem, suffix) in rows:
                raise CliError(f"robot {s.robot} already has a job {_file_name(stem, suffix)}", EXIT_FAIL)
        for stem, suffix in names:
            rows = await s.act("JOBFILE_CREATE", {"robot": s.robot, "jobName": _named(stem, suffix)})
            if _file_name(stem, suffix) not in rows:
                _not_done(f"job {_file_name(stem, suffix)} is not in the job list after creating it")
            _say(f"created {_file_name(stem, suffix)} (robot {s.robot})")
    return 0


def _not_done(text: str):
    raise CliError(text, EXIT_FAIL)


def cmd_copy(args) -> int:
    old = existing_name(args.old)
    new = new_name(args.new) if args.new else None
    if new is not None and new[1] != old[1]:
        raise CliError(f"a copy keeps the suffix: {args.old} -> {new[0]}{old[1]}", EXIT_INPUT)
    return asyncio.run(_copy(args, old, new))


async def _copy(args, old, new) -> int:
    async with Session(args) as s:
        rows = await s.jobs()
        _require(rows, _file_name(*old), s.robot)
        if new is None:
            taken = {split_job_name(n)[0] for n in rows}
            new = (propose_copy_name(old[0], taken), old[1])
        if _file_name(*new) in rows:
            raise CliError(f"robot {s.robot} already has a job {_file_name(*new)}", EXIT_FAIL)
        rows = await s.act("JOBFILE_COPY", {"robot": s.robot, "oldjobName": _named(*old), "newjobName": _named(*new)})
        if _file_name(*new) not in rows:
            _not_done(f"job {_file_name(*new)} is not in the job list after the copy")
        _say(f"copied {_file_name(*old)} -> {_file_name(*new)} (robot {s.robot})")
    return 0


def cmd_rename(args) -> int:
    old = existing_name(args.old)
    new = new_name(args.new)
    if new[1] != old[1]:
        raise CliError(f"a rename keeps the suffix: {args.old} -> {new[0]}{old[1]}", EXIT_INPUT)
    return asyncio.run(_rename(args, old, new))


async def _rename(args, old, new) -> int:
    async with Session(args) as s:
        rows = await s.jobs()
        _require(rows, _file_name(*old), s.robot)
        if _file_name(*new) in rows:
            raise CliError(f"robot {s.robot} already has a job {_file_name(*new)}", EXIT_FAIL)
        rows = await s.act("JOBFILE_RENAME", {"robot": s.robot, "lastname": _named(*old), "newname": _named(*new)})
        if _file_name(*new) not in rows or _file_name(*old) in rows:
            _not_done(f"the job list does not show {_file_name(*old)} renamed to {_file_name(*new)}")
        _say(f"renamed {_file_name(*old)} -> {_file_name(*new)} (robot {s.robot})")
    return 0


def cmd_delete(args) -> int:
    names = [existing_name(n) for n in args.names]
    if not args.yes:
        raise CliError("delete asks nothing: add --yes to delete " + ", ".join(_file_name(*n) for n in names), EXIT_INPUT)
    return asyncio.run(_delete(args, names))


async def _delete(args, names) -> int:
    async with Session(args) as s:
        rows = await s.jobs()
        for n in names:
            _require(rows, _file_name(*n), s.robot)
        for n in names:
            rows = await s.act("JOBFILE_DELETE", {"robot": s.robot, "jobfilename": _named(*n)})
            if _file_name(*n) in rows:
                _not_done(f"job {_file_name(*n)} is still in the job list after deleting it")
            _say(f"deleted {_file_name(*n)} (robot {s.robot})")
    return 0


def cmd_main(args) -> int:
    name = existing_name(args.name) if args.name else None
    return asyncio.run(_main(args, name))


async def _main(args, name) -> int:
    async with Session(args) as s:
        if name is not None:
            rows = await s.jobs()
            _require(rows, _file_name(*name), s.robot)
            await s.act("JOBFILE_MAINJOB_SET", {"robot": s.robot, "jobName": name[0]})
        reply = await s.client.request("JOBFILE_MAINJOB_", {"robot": s.robot}, timeout=s.timeout)
        current = str(reply.get("jobName", reply.get("jobname", "")) if isinstance(reply, dict) else "")
        if name is not None and split_job_name(current)[0] != name[0]:
            _not_done(f"the controller's main job is {current or 'none'}, not {name[0]}")
        _say(f"robot {s.robot} main job: {current or '(none)'}")
    return 0


# ------------------------------------------------------------------ show and apply


def cmd_show(args) -> int:
    name = existing_name(args.name)
    return asyncio.run(_show(args, name))


async def _show(args, name) -> int:
    s = Session(args)  # the file port only: no command-port connection needed
    data = await s.download(_file_name(*name))
    try:
        listing = job_file_listing(data)
        job_instructions(data)  # what show prints, apply must read back
    except ListingError as exc:
        raise CliError(f"job {_file_name(*name)} cannot be read as a listing: {exc} (pendant get fetches its bytes)", EXIT_FAIL)
    sys.stdout.write(listing)
    return 0


def read_listing_file(path: str) -> tuple[list, list[int]]:
    """FILE -> (instructions, their file line numbers); CliError exit 2 on any problem."""
    try:
        if path == "-":
            data = sys.stdin.buffer.read()
        else:
            p = Path(path)
            if p.is_dir():
                raise CliError(f"{path} is a directory, not a listing file", EXIT_INPUT)
            if p.stat().st_size > MAX_JOB_BYTES:
                raise CliError(f"{path} is over {MAX_JOB_BYTES // (1024 * 1024)} MiB: not a job listing", EXIT_INPUT)
            data = p.read_bytes()
    except FileNotFoundError:
        raise CliError(f"no such file: {path}", EXIT_INPUT) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CliError(f"{path} is not UTF-8 text (byte {exc.start})", EXIT_INPUT) from None
    try:
        numbered = listing_lines(text)
    except ListingError as exc:
        raise CliError(f"{path} {exc}", EXIT_INPUT) from None
    return [ins for _, ins in numbered], [n for n, _ in numbered]


def cmd_apply(args) -> int:
    name = existing_name(args.name)
    new, lines = read_listing_file(args.file)
    return asyncio.run(_apply(args, name, new, lines))


async def _apply(args, name, new, lines) -> int:
    fname = _file_name(*name)
    async with Session(args) as s:
        rows = await s.jobs()
        row = _require(rows, fname, s.robot)
        data = await s.download(fname)
        if row.get("MD5") and hashlib.md5(data).hexdigest() != row["MD5"]:
            _not_done(f"job {fname} changed while it was read (MD5 differs from the job list): try again")
        try:
            old = job_instructions(data)
        except ListingError as exc:
            _not_done(f"job {fname} on the controller cannot be read as a listing: {exc}; nothing sent")
        edits = diff_listing(old, new)
        line_of = {id(ins): ln for ins, ln in zip(new, lines)}
        sent = [e.instruction for e in edits if e.instruction is not None]
        try:
            check_instructions(sent, [line_of.get(id(i), 0) for i in sent])
        except ListingError as exc:
            raise CliError(f"{args.file} {exc}; nothing sent", EXIT_INPUT) from None
        if args.dry_run:
            for e in edits:
                _say(e.describe())
            _say(f"{fname}: {len(edits)} edit(s), none sent (--dry-run)")
            return 0
        if not edits:
            _say(f"{fname}: already equal to {args.file} (0 edits)")
            return 0
        assert same_listing(apply_edits(old, edits), new)  # the diff's own promise
        before = len(s.refusals)
        await s.client.send("JOBFILE_OPEN", {"robot": s.robot, "jobName": _named(*name)})
        for e in edits:
            await s.client.send(e.word, e.payload())
        rows = await s.jobs()  # barrier: every edit has been handled
        heard = s.refusals[before:]
        after = await s.download(fname)
        try:
            got = job_instructions(after)
        except ListingError as exc:
            _not_done(f"job {fname} cannot be read after the edits: {exc}")
        counts = {op: sum(e.op == op for e in edits) for op in ("insert", "modify", "delete")}
        summary = ", ".join(f"{n} {op}" for op, n in counts.items() if n)
        if not same_listing(got, new):
            where = _first_difference(got, new)
            refused = f"; the controller said: {'; '.join(heard)}" if heard else ""
            _not_done(f"verification failed: after {len(edits)} edit(s) ({summary}) job {fname} differs from "
                      f"{args.file}: {where}{refused}")
        if heard:
            _not_done(f"the controller refused an edit: {'; '.join(heard)}")
        md5 = rows.get(fname, {}).get("MD5")
        if md5 and md5 != hashlib.md5(after).hexdigest():
            _not_done(f"job {fname}: the list's MD5 is not the MD5 of the job read back")
        _say(f"{fname}: {len(edits)} edit(s) ({summary}), verified")
    return 0


def _first_difference(got, want) -> str:
    for k in range(max(len(got), len(want))):
        g = got[k].to_listing() if k < len(got) else "END"
        w = want[k].to_listing() if k < len(want) else "END"
        if g != w or (k < len(got) and k < len(want) and not same_listing([got[k]], [want[k]])):
            return f"line {k + 2} is {g!r}, expected {w!r}"
    return "the listings differ"


# ------------------------------------------------------------------ pull and push


def _md5(data: bytes) -> str:
    return hashlib.md5(data).hexdigest()


def _local_dir(path: str, create: bool) -> Path:
    d = Path(path)
    if d.exists() and not d.is_dir():
        raise CliError(f"{path} is not a directory", EXIT_INPUT)
    if not d.exists():
        if not create:
            raise CliError(f"no such directory: {path}", EXIT_INPUT)
        try:
            d.mkdir(parents=True)
        except OSError as exc:
            raise CliError(f"cannot create {path}: {exc.strerror or exc}", EXIT_INPUT) from None
    if create and not os.access(d, os.W_OK | os.X_OK):
        raise CliError(f"{path} is not writable", EXIT_INPUT)
    return d


def cmd_pull(args) -> int:
    _robot(args)
    return asyncio.run(_pull(args, _local_dir(args.dir, create=True)))


_write_atomic = jobfiles.write_atomic


async def _pull(args, d: Path) -> int:
    async with Session(args) as s:
        rows = await s.jobs()
    # Nothing is transferred while a local file would be overwritten without --force.
    todo, same, conflicts = [], [], []
    for name, row in sorted(rows.items()):
        if not _safe_local(name):
            raise CliError(f"the controller lists a job named {name!r}: not a file name this tool writes", EXIT_FAIL)
        target = d / name
        if target.exists():
            if target.is_file() and _md5(target.read_bytes()) == row.get("MD5"):
                same.append(name)
                continue
            if not args.force or not target.is_file():
                conflicts.append(name)
                continue
        todo.append(name)
    if conflicts:
        raise CliError(f"would overwrite {len(conflicts)} local file(s) in {d} that differ from the controller's "
                       f"({', '.join(conflicts[:5])}{'...' if len(conflicts) > 5 else ''}): nothing pulled; "
                       "--force overwrites them", EXIT_INPUT)
    bad = 0
    for name in todo:
        data = await s.download(name)
        want = rows[name].get("MD5", "")
        if want and _md5(data) != want:
            _write_atomic(d / (name + ".partial"), data)
            bad += 1
            print(f"pendant pull: {name}: MD5 {_md5(data)} is not the list's {want}; kept as {name}.partial",
                  file=sys.stderr)
            continue
        _write_atomic(d / name, data)
        _say(f"pulled {name} ({len(data)} bytes, MD5 {_md5(data)})")
    _say(f"robot {s.robot}: {len(todo) - bad} pulled, {len(same)} already up to date, {bad} failed verification")
    return EXIT_FAIL if bad else 0


_safe_local = jobfiles.safe_local_name


def cmd_push(args) -> int:
    _robot(args)
    d = _local_dir(args.dir, create=False)
    files: list[tuple[str, bytes]] = []
    for p in sorted(d.iterdir()):
        stem, dot, ext = p.name.rpartition(".")
        if not dot or "." + ext.upper() not in JOB_SUFFIXES or not p.is_file():
            continue
        problem = job_name_problem(stem)
        if problem:
            raise CliError(f"{p.name}: job name refused: {problem}; nothing pushed", EXIT_INPUT)
        if p.stat().st_size > MAX_JOB_BYTES:
            raise CliError(f"{p.name} is over {MAX_JOB_BYTES // (1024 * 1024)} MiB, more than a job can be; nothing pushed", EXIT_INPUT)
        data = p.read_bytes()
        problem = jobfiles.job_bytes_problem(p.name, data)
        if problem:
            raise CliError(f"{problem}; nothing pushed", EXIT_INPUT)
        files.append((stem + "." + ext.upper(), data))
    if not files:
        raise CliError(f"no job files (.JBR, .JBP, .JBPG) in {d}", EXIT_INPUT)
    return asyncio.run(_push(args, files))


async def _push(args, files: list[tuple[str, bytes]]) -> int:
    async with Session(args) as s:
        rows = await s.jobs()
        todo, same, conflicts = [], [], []
        for name, data in files:
            row = rows.get(name)
            if row is not None and row.get("MD5") == _md5(data):
                same.append(name)
            elif row is not None and not args.force:
                conflicts.append(name)
            else:
                todo.append((name, data))
        if conflicts:
            raise CliError(f"would replace {len(conflicts)} job(s) of robot {s.robot} that differ from the local files "
                           f"({', '.join(conflicts[:5])}{'...' if len(conflicts) > 5 else ''}): nothing pushed; "
                           "--force replaces them", EXIT_INPUT)
        for name, data in todo:
            await s.upload(name, data)
        rows = await s.jobs()
    bad = 0
    for name, data in todo:
        got = rows.get(name, {}).get("MD5")
        if got != _md5(data):
            bad += 1
            print(f"pendant push: {name}: the job list shows MD5 {got or 'nothing'}, the file is {_md5(data)}",
                  file=sys.stderr)
        else:
            _say(f"pushed {name} ({len(data)} bytes, MD5 {_md5(data)})")
    _say(f"robot {s.robot}: {len(todo) - bad} pushed, {len(same)} already up to date, {bad} failed verification")
    return EXIT_FAIL if bad else 0


__all__ = ["add_commands", "existing_name", "new_name", "read_listing_file"]
