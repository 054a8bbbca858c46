"""Job file rules shared by the Programs page (pendant_tui/domains/jobs.py) and the job command line
(pendant_tui/cli_jobs.py): names, local files, the words' name field and the 0x5532 job list.

Everything here is pure (no sockets, no Textual): each check returns the reason a person can
read, or raises :class:`JobFileProblem` with it, before anything is sent.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .models.jobs import JOB_SUFFIXES, MAX_JOB_BYTES, job_name_problem, job_name_refusal, split_job_name

_MD5_RE = re.compile(r"^[0-9a-fA-F]{32}$")
_PATH_CHARS = '/\\:*?"<>|\x00'


class JobFileProblem(ValueError):
    """A name, file or listing that may not be used; ``str()`` is the reason. A refused new name
    also carries ``refusal``: (code, args) of :func:`job_name_refusal`, for a translation."""

    refusal: tuple[str, dict] | None = None


def new_name(text: str) -> tuple[str, str]:
    """A name for a job to be made -> (stem, suffix); the vendor's rule, named when refused."""
    stem, suffix = split_job_name(str(text).strip())
    refusal = job_name_refusal(stem)
    if refusal is not None:
        exc = JobFileProblem(f"job name refused: {job_name_problem(stem)}")
        exc.refusal = refusal
        raise exc
    return stem, suffix


def existing_name(text: str) -> tuple[str, str]:
    """A name of a job that exists: only what could reach outside the job folder is refused
    (a job another tool created may break the vendor's rule; it can still be shown or removed)."""
    stem, suffix = split_job_name(str(text).strip())
    if not stem or any(c in stem for c in _PATH_CHARS) or ".." in stem:
        raise JobFileProblem(f"job name {text!r} is not allowed: no path characters (/ \\ : * ? \" < > | ..)")
    return stem, suffix


def default_job_name(local_name: str) -> str:
    """The job a local file becomes by default: ``Q1.JBP`` stays, ``Q1.txt`` -> ``Q1`` (a program)."""
    stem, suffix = split_job_name(local_name)
    if local_name.upper().endswith(suffix):
        return stem + suffix
    return local_name.rsplit(".", 1)[0] if "." in local_name else local_name


def file_name(stem: str, suffix: str) -> str:
    """``Q1``, ``.JBR`` -> ``Q1.JBR`` (the job list's and the file port's name)."""
    return stem + suffix


def word_name(stem: str, suffix: str) -> str:
    """The name the management words carry: the spec's bare name for a program; another suffix
    travels with the name (``Q1.JBP``)."""
    return stem if suffix == ".JBR" else stem + suffix


def job_path(robot: int, name: str) -> str:
    """The file port's path of job ``name`` (``Q1.JBR``) of ``robot``."""
    return f"job/R{robot}/{name}"


def safe_local_name(name: str) -> bool:
    """A controller-given name that may become a local file name (no path, no NUL)."""
    return bool(name) and "/" not in name and "\\" not in name and "\x00" not in name and name not in (".", "..")


def job_bytes_problem(label: str, data: bytes) -> str | None:
    """Why ``data`` cannot be a job file (over the size a job can have, not UTF-8 text), or None."""
    if len(data) > MAX_JOB_BYTES:
        return f"{label} is over {MAX_JOB_BYTES // (1024 * 1024)} MiB, more than a job can be"
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as exc:
        return f"{label} is not UTF-8 text (byte {exc.start}): not a job file"
    return None


def read_local_job(path: str | Path, name: str | None = None) -> tuple[str, bytes]:
    """A local file to import as job ``name`` (default: from the file's name) -> (job file name
    ``Q1.JBR``, bytes). Raises JobFileProblem for a directory, a missing or unreadable file, a name
    against the rule, a file over the size a job can have or not UTF-8 text."""
    p = Path(path).expanduser()
    if p.is_dir():
        raise JobFileProblem(f"{p} is a directory, not a job file")
    try:
        size = p.stat().st_size
    except FileNotFoundError:
        raise JobFileProblem(f"no such file: {p}") from None
    except OSError as exc:
        raise JobFileProblem(f"cannot read {p}: {exc.strerror or exc}") from None
    if size > MAX_JOB_BYTES:
        raise JobFileProblem(f"{p.name} is over {MAX_JOB_BYTES // (1024 * 1024)} MiB, more than a job can be")
    stem, suffix = new_name(name if name else default_job_name(p.name))
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise JobFileProblem(f"cannot read {p}: {exc.strerror or exc}") from None
    problem = job_bytes_problem(p.name, data)
    if problem:
        raise JobFileProblem(problem)
    return file_name(stem, suffix), data


def local_target(path: str | Path, name: str) -> Path:
    """Where an export of job ``name`` goes: ``path`` itself, or ``path/name`` when it is a folder.
    Raises JobFileProblem when the folder is missing or not writable (nothing is fetched then)."""
    p = Path(path).expanduser() if str(path).strip() else Path(".")
    target = p / name if p.is_dir() else p
    folder = target.parent
    if not folder.is_dir():
        raise JobFileProblem(f"no such folder: {folder}")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise JobFileProblem(f"{folder} is not writable")
    if target.is_dir():
        raise JobFileProblem(f"{target} is a directory")
    return target


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file: a reader never sees half a file."""
    tmp = path.with_name(f".{path.name}.pendant-tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


# ------------------------------------------------------------------ the job list (0x5532)


@dataclass(frozen=True)
class JobRow:
    """One job of the 0x5532 list. ``problem`` says what is wrong with the entry as the controller
    sent it (a name listed twice, an MD5 that is not 32 hex digits); such rows are shown, marked."""

    robot: int
    name: str
    md5: str = ""
    size: int | None = None
    time: str | None = None
    problem: str = ""

    @property
    def stem(self) -> str:
        return split_job_name(self.name)[0]

    @property
    def suffix(self) -> str:
        return split_job_name(self.name)[1]

    @property
    def md5_ok(self) -> bool:
        return bool(_MD5_RE.match(self.md5))


def _int(v: Any) -> int | None:
    try:
        if isinstance(v, bool):
            return None
        return int(float(v))
    except (TypeError, ValueError, OverflowError):
        return None


def parse_job_list(reply: Any) -> tuple[dict[int, list[JobRow]], list[str]]:
    """The multi-frame 0x5532 reply (``{summary, parts, end}``) -> (robot -> rows in the
    controller's order, problems). Never raises: entries that are not usable are counted in the
    problems; a name listed twice and an MD5 that is not 32 hex digits stay, marked."""
    by_robot: dict[int, list[JobRow]] = {}
    problems: list[str] = []
    seen: dict[tuple[int, str], int] = {}
    parts = reply.get("parts", []) if isinstance(reply, dict) else []
    skipped = 0
    for part in parts if isinstance(parts, list) else []:
        if not isinstance(part, dict):
            skipped += 1
            continue
        robot = _int(part.get("robot", 1)) or 1
        entries = part.get("jobfilelist") or []
        for entry in entries if isinstance(entries, list) else []:
            if isinstance(entry, str):
                entry = {"name": entry}
            if not isinstance(entry, dict) or not str(entry.get("name") or "").strip():
                skipped += 1
                continue
            name = str(entry["name"])
            md5 = str(entry.get("MD5", entry.get("md5", "")) or "")
            why = []
            if md5 and not _MD5_RE.match(md5):
                why.append(f"bad MD5 {md5[:40]!r}")
            key = (robot, name)
            if key in seen:
                why.append("listed twice")
                rows = by_robot[robot]
                first = rows[seen[key]]
                if "listed twice" not in first.problem:
                    rows[seen[key]] = JobRow(first.robot, first.name, first.md5, first.size, first.time,
                                             "; ".join(x for x in (first.problem, "listed twice") if x))
            size = _int(entry.get("size"))
            t = entry.get("time")
            row = JobRow(robot, name, md5, size, None if t is None else str(t), "; ".join(why))
            rows = by_robot.setdefault(robot, [])
            seen.setdefault(key, len(rows))
            rows.append(row)
            if why:
                problems.append(f"robot {robot}: {name}: {', '.join(why)}")
    if skipped:
        problems.append(f"{skipped} list entr{'y' if skipped == 1 else 'ies'} without a usable name skipped")
    summary = reply.get("summary") if isinstance(reply, dict) else None
    counts = summary.get("jobfilenum") if isinstance(summary, dict) else None
    if isinstance(counts, list):
        for i, c in enumerate(counts, 1):
            n = _int(c)
            got = len(by_robot.get(i, []))
            if n is not None and n != got:
                problems.append(f"robot {i}: the controller announced {n} job(s), listed {got}")
            by_robot.setdefault(i, [])
    return by_robot, problems


__all__ = [
    "JOB_SUFFIXES",
    "JobFileProblem",
    "JobRow",
    "default_job_name",
    "existing_name",
    "file_name",
    "job_bytes_problem",
    "job_path",
    "local_target",
    "new_name",
    "parse_job_list",
    "read_local_job",
    "safe_local_name",
    "word_name",
    "write_atomic",
]
