"""The simulator's on-disk job format: pendant listing text a person can read and diff.

A job file (``job/R1/Q1.JBR``) is UTF-8 text with ``\\n`` line ends, in three sections::

    ; pendant job file - format: docs/job-format.md
    JOB Q1
    ROBOT 1
    CREATED 2026-12-13 18:32:12
    /INST
    NOP
    MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10
    MOVL P0002 V=200mm/s PL=0 ACC=20 DEC=20
    //DOUT OT#(5) ON
    TIMER T=0.5
    END
    /POS
    P0001 = {"ctype":0,"data":[0.0,0.0,0.0,0.0,-90.0,0.0,0.0]}
    /VAR
    I001 = 3
    D002 = 1.5 ; a note

- Line 1 of the listing is always ``NOP`` and the last is ``END``; instruction lines sit between
  them. Line numbers (0x3121 ``pos``, 0x3501 ``num``) count from ``NOP`` = 1.
- ``//`` before an instruction means commented out (the instruction JSON's ``logout`` flag).
- Each instruction is one line in the pendant's listing style, made and read by
  ``protocol.models.instructions.Instruction`` (``to_listing(lossless=True)`` / ``from_listing``),
  the one implementation the pendant uses too. Whatever the instruction JSON carries that the
  listing cannot say (``ParaV.secondvalue``, unknown keys, an unknown type) follows on the same
  line after `` ;; `` as compact JSON, so every field round-trips; a line written by hand without
  that tail is complete as it stands.
- ``/POS`` holds the points the job owns (``P0001``, ``E0001``) as compact JSON objects,
  ``/VAR`` its local numeric variables (``B``/``I``/``D`` prefix: bool/int/double; text after
  `` ; `` is the variable's note).

The instruction JSON (docs/protocol.md) identifies an instruction by ``type``. Both schemas are
accepted on input (nested ``ParaV``/``ParaACC``/``ParaDEC``/``ParaPL`` objects, or flat ``velocity``,
``vUnit``, ``acc``, ``dec``, ``pl``); :func:`normalize` turns either into the nested one, which is
what the simulator stores and runs.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

from pydantic import ValidationError

from protocol.models.base import PayloadError
from protocol.models.instructions import Instruction
from protocol.models.instructions import EXTRA_SEP
from protocol.models.instructions import TYPES
from protocol.models.instructions import fmt_num as _fmt_num

# Instruction types come from protocol.models.instructions (the listing and the instruction JSON
# are its Instruction model).
NAMES: dict[int, str] = {v: k for k, v in TYPES.items()}
MOTION = {"MOVJ", "MOVL", "MOVC", "MOVCA", "IMOV", "MOVS"}

HEADER = "; pendant job file - format: docs/job-format.md"


class JobFormatError(ValueError):
    """A job file or instruction that cannot be understood; the text says where and why."""


# --------------------------------------------------------------------------------------- helpers


def _num(value: Any, default: float = 0.0) -> float:
    if isinstance(value, bool):
        return float(value)
    if isinstance(value, (int, float)):
        return float(value)
    try:
        return float(str(value).strip().rstrip("%"))
    except (TypeError, ValueError):
        return default


def _model(instr: Any) -> Instruction:
    if not isinstance(instr, dict):
        raise JobFormatError("an instruction must be a JSON object")
    try:
        return Instruction.inbound(instr)
    except ValidationError as exc:
        raise JobFormatError(str(PayloadError.from_validation_error(exc, "instruction"))) from None
    except (PayloadError, ValueError) as exc:
        raise JobFormatError(str(exc)) from None


def normalize(instr: Any) -> dict:
    """Either instruction schema -> the nested one (a new dict; the input is not changed)."""
    return _model(instr).wire_dict()


def mnemonic(instr: dict) -> str:
    t = instr.get("type")
    return NAMES.get(t, f"CMD{t}") if isinstance(t, int) else _model(instr).name


def _flatten_breaks(v: Any) -> Any:
    if isinstance(v, str):
        return " ".join(v.splitlines())
    if isinstance(v, dict):
        return {k: _flatten_breaks(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_flatten_breaks(x) for x in v]
    return v


#: instruction JSON -> its listing line. Every edit word rewrites the whole file, and building a
#: line validates the instruction again (~60 us); a 1,000-line job took ~60 ms per word (a
#: 100-line paste held the simulator's loop for 6 s: no heartbeat answered, the link dropped).
_LISTINGS: dict[str, str] = {}
_LISTINGS_MAX = 100_000


def to_listing(instr: dict) -> str:
    """One listing line for an instruction (either schema); lossless (see the module doc)."""
    try:
        key = json.dumps(instr, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    except (TypeError, ValueError):
        return _to_listing(instr)
    line = _LISTINGS.get(key)
    if line is None:
        line = _to_listing(instr)
        if len(_LISTINGS) >= _LISTINGS_MAX:
            _LISTINGS.clear()
        _LISTINGS[key] = line
    return line


def _to_listing(instr: dict) -> str:
    m = _model(instr)
    line = m.to_listing(lossless=True)
    if "\n" not in line and "\r" not in line:
        return line
    # A note (or condition...) with a line break must not break the file: the line shows it
    # flattened and the tail after ' ;; ' carries the real value (JSON escapes the break).
    real = m.wire_dict()
    clean = _model(_flatten_breaks(real))
    body = clean.to_listing(lossless=False)
    full = clean.to_listing(lossless=True)
    tail = json.loads(full[len(body) + len(EXTRA_SEP):]) if len(full) > len(body) else {}
    tail.update({k: v for k, v in real.items() if clean.wire_dict().get(k) != v})
    text = json.dumps(tail, separators=(",", ":"), sort_keys=True, ensure_ascii=False)
    return body + EXTRA_SEP + text.replace(";", "\\u003b")


def from_listing(line: str) -> dict:
    """Parse one listing line back to the (nested) instruction JSON."""
    try:
        return Instruction.from_listing(line).wire_dict()
    except (PayloadError, ValueError) as exc:
        raise JobFormatError(str(exc)) from None


def fmt_num(value: Any) -> str:
    return _fmt_num(value)


# --------------------------------------------------------------------------------- the job file

VAR_TYPES = {"B": 1, "I": 2, "D": 3}


def var_type(name: str) -> int:
    """1 bool, 2 int, 3 double from the name's prefix (``I001``, ``GD002``); 3 if unknown."""
    n = name.upper().lstrip("G")
    return VAR_TYPES.get(n[:1], 3)


def coerce_var(name: str, value: Any, vtype: int | None = None) -> float | int | bool:
    t = vtype or var_type(name)
    v = _num(value)
    if t == 1:
        return 1 if v else 0
    if t == 2:
        return int(v)
    return v


def _lines(text: str) -> list[str]:
    # "\n" ends a line, nothing else: str.splitlines() would also split at \x85, \u2028... in a note
    return [ln[:-1] if ln.endswith("\r") else ln for ln in text.split("\n")]


def _one_line(text: Any) -> str:
    """Header values and notes stay on their line, whatever a client sent."""
    return " ".join(str(text).split())


@dataclass
class Job:
    name: str
    robot: int = 1
    suffix: str = "JBR"
    created: str = ""
    instructions: list[dict] = field(default_factory=list)  # without the NOP/END frame
    points: dict[str, dict] = field(default_factory=dict)
    variables: dict[str, dict] = field(default_factory=dict)  # name -> {"value": v, "note": s}

    @property
    def filename(self) -> str:
        return f"{self.name}.{self.suffix}"

    @property
    def line_count(self) -> int:
        return len(self.instructions) + 2

    def lines(self) -> list[str]:
        """The listing the pendant shows, NOP first and END last."""
        return ["NOP", *(to_listing(i) for i in self.instructions), "END"]

    def instruction_at(self, line: int) -> dict | None:
        """Line numbers count from NOP = 1; NOP and END are None."""
        idx = line - 2
        if 0 <= idx < len(self.instructions):
            return self.instructions[idx]
        return None

    def to_text(self) -> str:
        out = [HEADER, f"JOB {self.name}", f"ROBOT {self.robot}"]
        if self.created:
            out.append(f"CREATED {_one_line(self.created)}")
        out.append("/INST")
        out.extend(self.lines())
        out.append("/POS")
        for name in sorted(self.points):
            out.append(f"{name} = " + json.dumps(self.points[name], separators=(",", ":"), sort_keys=True, ensure_ascii=False))
        out.append("/VAR")
        for name in sorted(self.variables):
            var = self.variables[name]
            text = f"{name} = {fmt_num(var.get('value', 0))}"
            if var.get("note"):
                text += f" ; {_one_line(var['note'])}"
            out.append(text)
        return "\n".join(out) + "\n"

    def to_bytes(self) -> bytes:
        return self.to_text().encode("utf-8")

    @classmethod
    def from_text(cls, text: str, name: str = "", robot: int = 1, suffix: str = "JBR") -> "Job":
        job = cls(name=name, robot=robot, suffix=suffix)
        section = "head"
        saw_inst = False
        for n, raw in enumerate(_lines(text), 1):
            line = raw.strip()
            if not line or (section == "head" and line.startswith(";")):
                continue
            upper = line.upper()
            if upper in ("/INST", "/POS", "/VAR"):
                section = upper[1:].lower()
                saw_inst = saw_inst or section == "inst"
                continue
            try:
                if section == "head":
                    key, _, value = line.partition(" ")
                    key = key.upper()
                    if key == "JOB":
                        job.name = value.strip() or job.name
                    elif key == "ROBOT":
                        job.robot = int(float(value))
                    elif key == "CREATED":
                        job.created = value.strip()
                    else:
                        # not a header: a bare listing, one instruction per line
                        return cls._from_bare(text, job)
                elif section == "inst":
                    if upper in ("NOP", "END"):
                        continue
                    job.instructions.append(from_listing(line))
                elif section == "pos":
                    pname, _, js = line.partition("=")
                    job.points[pname.strip()] = json.loads(js)
                elif section == "var":
                    vname, _, rest = line.partition("=")
                    value, _, note = rest.partition(";")
                    vname = vname.strip()
                    job.variables[vname] = {"value": coerce_var(vname, value.strip()), "note": note.strip()}
            except JobFormatError as exc:
                raise JobFormatError(f"line {n}: {exc}") from None
            except (ValueError, json.JSONDecodeError) as exc:
                raise JobFormatError(f"line {n}: cannot read {line!r} ({exc})") from None
        if not saw_inst:
            # A bare listing (no sections) is accepted too: every line is an instruction.
            return cls._from_bare(text, job)
        return job

    @classmethod
    def _from_bare(cls, text: str, job: "Job") -> "Job":
        job.instructions = []
        for n, raw in enumerate(_lines(text), 1):
            line = raw.strip()
            if not line or line.startswith(";") or line.upper() in ("NOP", "END"):
                continue
            try:
                job.instructions.append(from_listing(line))
            except JobFormatError as exc:
                raise JobFormatError(f"line {n}: {exc}") from None
        return job

    @classmethod
    def from_bytes(cls, data: bytes, name: str = "", robot: int = 1, suffix: str = "JBR") -> "Job":
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            raise JobFormatError("job file is not UTF-8 text") from None
        return cls.from_text(text, name=name, robot=robot, suffix=suffix)
