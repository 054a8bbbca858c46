"""Job listings as edit words: parse a listing strictly, diff two listings into the smallest
sequence of 0x3121 insert / 0x3122 modify / 0x3123 delete edits, apply and invert such sequences.

Pure: no I/O, no client. What the Programs page, the program editor and ``pendant job apply``
share::

    old = job_instructions(downloaded_bytes)          # what the controller holds
    new = parse_job_listing(text)                     # what the user wants (ListingError: line N: why)
    edits = diff_listing(old, new)                    # the smallest edit sequence
    for e in edits: await client.send(e.word, e.payload())
    undo = invert(edits)                              # the undo of the batch

* Line numbers are the controller's: ``NOP`` is line 1, the first instruction line 2, ``END`` the
  last. An edit's ``line`` is its ``pos``: an insert makes the new instruction line ``pos``; a
  modify or delete acts on line ``pos``. The edits of one sequence are applied in order, each on
  the result of the one before.
* "Smallest" is the edit (Levenshtein) distance with unit costs over whole instructions: no
  sequence of inserts, modifies and deletes is shorter. Two instructions are the same when their
  instruction JSON (``wire_dict()``) is. The common head and tail are skipped, then a diagonal band
  of the distance table is computed, widened until it provably holds the optimum (Ukkonen): the
  work is about ``lines x distance``. Past :data:`BAND_BUDGET` cells (a rewrite of thousands of
  lines) the matching-blocks script of :mod:`difflib` is used instead: still never longer than
  deleting everything and inserting everything, and usually the minimum.
* The inverse of a sequence undoes it: the edits inverted one by one, in reverse order.
"""

from __future__ import annotations

import difflib
import json
import re
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

from .models.base import PayloadError
from .models.instructions import Instruction, ListingError, Para

#: Largest band (cells of the distance table) computed for an exact minimum.
BAND_BUDGET = 4_000_000

OPS = ("insert", "modify", "delete")
WORDS = {"insert": "JOB_INSERT_INSTR", "modify": "JOB_MODIFY_INSTR", "delete": "JOB_ERASE_INSTR"}
FIRST_LINE = 2  # NOP is line 1

_VAR_RE = re.compile(r"^G?[A-Z]{1,2}\d{1,5}$")


# -- edits ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Edit:
    """One edit word. ``instruction``: what insert/modify puts on ``line``; ``previous``: what
    modify/delete takes away (kept so the edit can be inverted)."""

    op: str
    line: int
    instruction: Instruction | None = None
    previous: Instruction | None = None

    def __post_init__(self) -> None:
        if self.op not in OPS:
            raise ValueError(f"edit op must be one of {', '.join(OPS)}, not {self.op!r}")
        if self.line < FIRST_LINE:
            raise ValueError(f"line {self.line}: edits start at line {FIRST_LINE} (line 1 is NOP)")
        if self.op != "delete" and self.instruction is None:
            raise ValueError(f"{self.op} needs an instruction")

    @property
    def word(self) -> str:
        """The command word's catalog name (``JOB_INSERT_INSTR``...)."""
        return WORDS[self.op]

    def payload(self) -> dict[str, Any]:
        """The word's JSON: ``{pos, cmd}`` (insert, modify) or ``{pos}`` (delete)."""
        if self.op == "delete":
            return {"pos": self.line}
        return {"pos": self.line, "cmd": self.instruction.wire_dict()}

    def inverse(self) -> "Edit":
        if self.op == "insert":
            return Edit("delete", self.line, previous=self.instruction)
        if self.op == "delete":
            if self.previous is None:
                raise ValueError(f"delete of line {self.line} cannot be inverted: the deleted instruction is unknown")
            return Edit("insert", self.line, self.previous)
        if self.previous is None:
            raise ValueError(f"modify of line {self.line} cannot be inverted: the old instruction is unknown")
        return Edit("modify", self.line, self.previous, self.instruction)

    def describe(self) -> str:
        """``insert line 3: MOVJ P0001 ...`` (for logs and dry runs)."""
        if self.op == "delete":
            return f"delete line {self.line}" + (f": {self.previous.to_listing()}" if self.previous else "")
        return f"{self.op} line {self.line}: {self.instruction.to_listing()}"


def invert(edits: Sequence[Edit]) -> list[Edit]:
    """The sequence that undoes ``edits`` (applied after them)."""
    return [e.inverse() for e in reversed(edits)]


#: edit error code -> its English text, ``str.format``-ed with the error's params (a UI
#: translates by code; the CLI and logs use the English ``str(error)``).
EDIT_ERROR_TEXTS: dict[str, str] = {
    "insert_beyond": "insert at line {line}: the job has lines 2..{last} (END)",
    "modify_no_line": "modify of line {line}: the job has no instruction there",
    "delete_no_line": "delete of line {line}: the job has no instruction there",
    "modify_changed": "modify of line {line}: the line is now {now!r}, not {was!r} (the job changed)",
    "delete_changed": "delete of line {line}: the line is now {now!r}, not {was!r} (the job changed)",
}


class EditError(ValueError):
    """An edit that does not fit the listing it is applied to (a line that does not exist).
    ``code`` (a key of :data:`EDIT_ERROR_TEXTS`) and ``params`` say which, for a translation."""

    def __init__(self, code: str, **params: Any):
        super().__init__(EDIT_ERROR_TEXTS[code].format(**params))
        self.code = code
        self.params = params


def apply_edits(instructions: Sequence[Instruction], edits: Iterable[Edit], *, strict: bool = False) -> list[Instruction]:
    """What the controller holds after ``edits`` (a new list). Raises :class:`EditError` for a
    modify/delete of a line that does not exist or an insert beyond ``END``; with ``strict``,
    also for a modify/delete whose ``previous`` is not what the line holds (the job changed
    since the edit was made: an undo, or a form opened before a reload)."""
    out = list(instructions)
    for e in edits:
        i = e.line - FIRST_LINE
        if e.op == "insert":
            if not 0 <= i <= len(out):
                raise EditError("insert_beyond", line=e.line, last=len(out) + FIRST_LINE)
            out.insert(i, e.instruction)
        elif not 0 <= i < len(out):
            raise EditError(f"{e.op}_no_line", line=e.line)
        elif strict and e.previous is not None and instruction_key(out[i]) != instruction_key(e.previous):
            raise EditError(f"{e.op}_changed", line=e.line, now=out[i].to_listing(), was=e.previous.to_listing())
        elif e.op == "modify":
            out[i] = e.instruction
        else:
            del out[i]
    return out


# -- the diff ------------------------------------------------------------------------------------------


def instruction_key(ins: Instruction) -> str:
    """Two instructions are the same edit-wise when this is equal (their instruction JSON)."""
    return json.dumps(ins.wire_dict(), sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def same_listing(a: Sequence[Instruction], b: Sequence[Instruction]) -> bool:
    return len(a) == len(b) and all(instruction_key(x) == instruction_key(y) for x, y in zip(a, b))


def diff_listing(old: Sequence[Instruction], new: Sequence[Instruction]) -> list[Edit]:
    """The smallest edit sequence turning ``old`` into ``new`` (see the module docstring)."""
    ids: dict[str, int] = {}
    a = [ids.setdefault(instruction_key(x), len(ids)) for x in old]
    b = [ids.setdefault(instruction_key(x), len(ids)) for x in new]
    script = align(a, b, [x.type for x in old], [x.type for x in new])
    # The script runs forward over old/new; applying it from the end keeps every line number
    # before the edit as it was, so each edit's line is its line in ``old``.
    edits: list[Edit] = []
    for op, i, j in reversed(script):
        line = i + FIRST_LINE
        if op == "modify":
            edits.append(Edit("modify", line, new[j], old[i]))
        elif op == "delete":
            edits.append(Edit("delete", line, previous=old[i]))
        elif op == "insert":
            edits.append(Edit("insert", line, new[j]))
    return edits


def align(
    a: Sequence[Any], b: Sequence[Any], kind_a: Sequence[Any] | None = None, kind_b: Sequence[Any] | None = None
) -> list[tuple[str, int, int]]:
    """Edit script between two sequences of hashable items, forward order, without matches:
    ``("modify", i, j)`` a[i] -> b[j], ``("delete", i, -1)``, ``("insert", i, j)`` b[j] before a[i].
    Among the shortest scripts: the most items kept, then (with ``kind_a``/``kind_b``, e.g. the
    instruction types) the fewest modifies that change an item's kind."""
    n, m = len(a), len(b)
    lo = 0
    while lo < n and lo < m and a[lo] == b[lo]:
        lo += 1
    hi_a, hi_b = n, m
    while hi_a > lo and hi_b > lo and a[hi_a - 1] == b[hi_b - 1]:
        hi_a -= 1
        hi_b -= 1
    mid_a, mid_b = a[lo:hi_a], b[lo:hi_b]
    ka = list(kind_a[lo:hi_a]) if kind_a is not None else [0] * len(mid_a)
    kb = list(kind_b[lo:hi_b]) if kind_b is not None else [0] * len(mid_b)
    script = _middle(mid_a, mid_b, ka, kb)
    return [(op, i + lo, (j + lo) if j >= 0 else -1) for op, i, j in script]


def _middle(a: Sequence[Any], b: Sequence[Any], ka: Sequence[Any], kb: Sequence[Any]) -> list[tuple[str, int, int]]:
    n, m = len(a), len(b)
    if n == 0:
        return [("insert", 0, j) for j in range(m)]
    if m == 0:
        return [("delete", i, -1) for i in range(n)]
    upper = max(n, m)  # modify the overlap, insert or delete the rest: always possible
    k = min(max(abs(n - m), 8), upper)
    while True:
        if (n + 1) * (2 * k + 1) > BAND_BUDGET:
            return _difflib_script(a, b)
        result = _band(a, b, ka, kb, k)
        if result is not None:
            return result
        k = min(2 * k, upper)  # at k = upper the band is the whole table: it always succeeds


def _band(a: Sequence[Any], b: Sequence[Any], ka: Sequence[Any], kb: Sequence[Any], k: int) -> list[tuple[str, int, int]] | None:
    """Edit distance inside the band |i - j| <= k; the script if its cost is <= k (then it is
    the minimum: a cheaper one would stay inside the band), else None.

    A cell holds ``cost * scale + 1 per modify that changes the kind - 2 per kept item``: among the
    scripts of least cost, the one that keeps the most lines as they are, then the one whose
    modifies keep the instruction type (a MOVJ edited into a MOVJ, not a TIMER into a MOVJ)."""
    n, m = len(a), len(b)
    low = n + m + 1
    scale = 4 * low  # secondary terms stay within [-2 low, low]: the cost is (cell + 2 low) // scale
    inf = scale * (n + m + 2)
    w = 2 * k + 1
    # rows[i][d] = D[i][j] with j = i + d - k
    rows: list[list[int]] = []
    prev: list[int] = []
    for i in range(n + 1):
        row = [inf] * w
        jlo = max(0, i - k)
        jhi = min(m, i + k)
        ai = a[i - 1] if i else None
        ki = ka[i - 1] if i else None
        for j in range(jlo, jhi + 1):
            d = j - i + k
            if i == 0:
                row[d] = j * scale
                continue
            if j == 0:
                row[d] = i * scale
                continue
            # diagonal: (i-1, j-1) is d in prev row
            best = prev[d] + (-2 if ai == b[j - 1] else scale + (ki != kb[j - 1]))
            if d + 1 < w:
                up = prev[d + 1] + scale  # (i-1, j): delete a[i-1]
                if up < best:
                    best = up
            if d > 0:
                left = row[d - 1] + scale  # (i, j-1): insert b[j-1]
                if left < best:
                    best = left
            row[d] = best
        rows.append(row)
        prev = row
    dn = m - n + k
    if not 0 <= dn < w or (rows[n][dn] + 2 * low) // scale > k:
        return None
    # backtrace
    script: list[tuple[str, int, int]] = []
    i, j = n, m
    while i > 0 or j > 0:
        d = j - i + k
        cur = rows[i][d]
        if i > 0 and j > 0:
            same = a[i - 1] == b[j - 1]
            if rows[i - 1][d] + (-2 if same else scale + (ka[i - 1] != kb[j - 1])) == cur:
                if not same:
                    script.append(("modify", i - 1, j - 1))
                i, j = i - 1, j - 1
                continue
        if i > 0 and d + 1 < w and rows[i - 1][d + 1] + scale == cur:
            script.append(("delete", i - 1, -1))
            i -= 1
            continue
        script.append(("insert", i, j - 1))
        j -= 1
    script.reverse()
    return script


def _difflib_script(a: Sequence[Any], b: Sequence[Any]) -> list[tuple[str, int, int]]:
    """A valid script from difflib's matching blocks: an upper bound of the distance."""
    out: list[tuple[str, int, int]] = []
    for tag, i1, i2, j1, j2 in difflib.SequenceMatcher(None, a, b, autojunk=False).get_opcodes():
        if tag == "equal":
            continue
        common = min(i2 - i1, j2 - j1)
        out.extend(("modify", i1 + t, j1 + t) for t in range(common))
        out.extend(("delete", i, -1) for i in range(i1 + common, i2))
        out.extend(("insert", i2, j) for j in range(j1 + common, j2))
    return out


# -- listings ------------------------------------------------------------------------------------------


def parse_job_listing(text: str, *, framed: bool = True) -> list[Instruction]:
    """A whole listing as a person edits it: ``NOP`` first, ``END`` last, one instruction a line
    (blank lines and lines starting with ``;`` ignored). Raises :class:`ListingError` naming the
    line (of ``text``) and the reason: an unknown instruction, a bad number, a missing END...
    ``framed=False``: a bare listing, NOP and END optional."""
    body: list[tuple[int, str]] = []
    for n, raw in enumerate(text.split("\n"), 1):
        line = raw.strip()
        if line and not line.startswith(";"):
            body.append((n, line))
    if framed:
        if not body:
            raise ListingError("line 1: the listing is empty (it needs NOP, the instructions and END)", ["listing"])
        if body[0][1].upper() != "NOP":
            raise ListingError(f"line {body[0][0]}: a listing starts with NOP, not {body[0][1]!r}", ["listing"])
        if len(body) < 2 or body[-1][1].upper() != "END":
            raise ListingError(f"line {body[-1][0]}: missing END (the last line of a listing is END)", ["listing"])
        body = body[1:-1]
    else:
        if body and body[0][1].upper() == "NOP":
            body = body[1:]
        if body and body[-1][1].upper() == "END":
            body = body[:-1]
    return [ins for _, ins in _parse_lines(body)]


def listing_lines(text: str) -> list[tuple[int, Instruction]]:
    """As :func:`parse_job_listing` (framed), with each instruction's line number in ``text``."""
    body: list[tuple[int, str]] = []
    for n, raw in enumerate(text.split("\n"), 1):
        line = raw.strip()
        if line and not line.startswith(";"):
            body.append((n, line))
    parse_job_listing(text)  # the frame checks and their errors, said once
    return _parse_lines(body[1:-1])


def _parse_lines(body: Sequence[tuple[int, str]]) -> list[tuple[int, Instruction]]:
    out: list[tuple[int, Instruction]] = []
    for n, line in body:
        if line.upper() in ("NOP", "END"):
            raise ListingError(f"line {n}: {line.upper()} may only be the first (NOP) or last (END) line", ["listing"])
        try:
            ins = Instruction.from_listing(line)
        except ListingError as exc:
            raise ListingError(f"line {n}: {_reason(exc)}", exc.fields) from None
        problem = number_problem(ins)
        if problem:
            raise ListingError(f"line {n}: {problem}", ["listing"])
        out.append((n, ins))
    return out


def _reason(exc: Exception) -> str:
    return str(exc)


def number_problem(ins: Instruction) -> str | None:
    """What :func:`parse_job_listing` refuses in a line that parses: a parameter that is neither a number nor a variable name (``VJ=1O%``): a typo, not a variable."""
    for key, label in (("ParaV", "VJ" if ins.name == "MOVJ" else "V"), ("ParaPL", "PL"), ("ParaACC", "ACC"), ("ParaDEC", "DEC")):
        p: Para | None = getattr(ins, key)
        if p is not None and p.varname and not _VAR_RE.match(p.varname):
            return f"{ins.name} {label}={p.varname}: not a number and not a variable name (I001, D001, GI001...)"
    for key in ("time", "speed"):
        v = getattr(ins, key)
        if isinstance(v, str):
            return f"{ins.name}: {key} {v!r} is not a number"
    return None


def check_instructions(instructions: Sequence[Instruction], lines: Sequence[int] | None = None) -> None:
    """Strict (outbound) validation of instructions about to be sent; ListingError names the line.
    Also the listing's number rule (:func:`number_problem`): a ``VJ=1O%`` the controller would store
    makes the job unreadable here (read-only) once it is read back."""
    for k, ins in enumerate(instructions):
        where = lines[k] if lines is not None else k + FIRST_LINE
        try:
            Instruction.strict(ins.wire_dict())
        except PayloadError as exc:
            raise ListingError(f"line {where}: {exc}", exc.fields) from None
        problem = number_problem(ins)
        if problem:
            raise ListingError(f"line {where}: {problem}", ["listing"])


def format_listing(instructions: Sequence[Instruction]) -> str:
    """The listing text (``NOP`` ... ``END``) that :func:`parse_job_listing` reads back exactly."""
    return "\n".join(["NOP", *(i.to_listing(lossless=True) for i in instructions), "END"]) + "\n"


def job_file_listing(data: bytes | str) -> str:
    """The ``/INST`` section of a job file (docs/job-format.md), ``NOP`` to ``END``; a file without
    sections is a bare listing. Raises :class:`ListingError` for a file that is not UTF-8 text."""
    if isinstance(data, bytes):
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            raise ListingError("the job file is not UTF-8 text (another controller's format?)", ["listing"]) from None
    else:
        text = data
    lines = [ln[:-1] if ln.endswith("\r") else ln for ln in text.split("\n")]
    upper = [ln.strip().upper() for ln in lines]
    if "/INST" not in upper:
        return "\n".join(lines)
    start = upper.index("/INST") + 1
    end = next((k for k in range(start, len(lines)) if upper[k] in ("/POS", "/VAR")), len(lines))
    return "\n".join(lines[start:end]).strip("\n") + "\n"


def job_instructions(data: bytes | str) -> list[Instruction]:
    """The instructions of a job file (without NOP/END). ListingError when it cannot be read."""
    return parse_job_listing(job_file_listing(data), framed=False)


__all__ = [
    "BAND_BUDGET",
    "EDIT_ERROR_TEXTS",
    "Edit",
    "EditError",
    "align",
    "apply_edits",
    "check_instructions",
    "diff_listing",
    "format_listing",
    "instruction_key",
    "invert",
    "job_file_listing",
    "job_instructions",
    "listing_lines",
    "number_problem",
    "parse_job_listing",
    "same_listing",
]


def job_file_points(data: bytes | str) -> dict[str, dict[str, Any]]:
    """The ``/POS`` section of a job file (docs/job-format.md): point name -> its JSON
    (``ctype``, ``data``...). Lines that are not ``NAME = {json}`` are skipped; a file without
    sections has no points."""
    if isinstance(data, bytes):
        data = data.decode("utf-8", errors="replace")
    points: dict[str, dict[str, Any]] = {}
    inside = False
    for raw in data.split("\n"):
        line = raw.strip()
        if line.startswith("/"):
            inside = line.upper() == "/POS"
            continue
        if not inside or "=" not in line:
            continue
        name, _, rest = line.partition("=")
        try:
            value = json.loads(rest)
        except ValueError:
            continue
        if isinstance(value, dict) and name.strip():
            points[name.strip()] = value
    return points


__all__.append("job_file_points")
