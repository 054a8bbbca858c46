"""The syntax check of a job (the vendor pendant's 语法检测), pure: no I/O.

``check_program(instructions, points)`` lists what would stop a run or make it do the wrong
thing, each with its controller line number (NOP = 1):

* an IF / WHILE / UNTIL without its ENDIF / ENDWHILE / ENDUNTIL, an ELSE or ELSEIF outside an IF,
  a closing word without its opening one, blocks closed in the wrong order;
* a JUMP to a LABEL the job does not have, a LABEL defined twice;
* a motion line whose job point (P0001, E0001) is not in the job's points;
* a variable of the wrong type: DIN into a double, AIN into a bool, a fraction or a non-0/1 value
  assigned to an int or bool, a speed or PL parameter taken from a bool variable.

Commented-out lines (``logout``) do not run, so they are not checked.
Global points (GP0001) live outside the job: they are not checked here.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Iterable, Sequence

from .models.instructions import ARITH, Instruction

FIRST_LINE = 2  # NOP is line 1

OPENERS = {"IF": "ENDIF", "WHILE": "ENDWHILE", "UNTIL": "ENDUNTIL"}
CLOSERS = {v: k for k, v in OPENERS.items()}
_VAR = re.compile(r"^(G?)([BIDS])(\d{1,5})$", re.I)


@dataclass(frozen=True)
class Problem:
    line: int
    text: str

    def __str__(self) -> str:
        return f"line {self.line}: {self.text}"


def var_kind(name: str | None) -> str | None:
    """``B`` bool, ``I`` int, ``D`` double, ``S`` string, or None for anything else."""
    m = _VAR.match((name or "").strip())
    return m.group(2).upper() if m else None


def _same_point(name: str, points: Iterable[str]) -> bool:
    want = name.upper()
    if want in points:
        return True
    digits = want[1:].lstrip("0")
    return any(p[:1].upper() == want[:1] and p[1:].lstrip("0") == digits for p in points)


def check_program(instructions: Sequence[Instruction], points: Iterable[str] = ()) -> list[Problem]:
    """Every problem, in line order (see the module docstring)."""
    point_names = {p.upper() for p in points}
    out: list[Problem] = []
    stack: list[tuple[str, int]] = []
    labels: dict[str, int] = {}
    jumps: list[tuple[str, int]] = []
    for k, ins in enumerate(instructions):
        line = k + FIRST_LINE
        if ins.logout:
            continue
        name = ins.name
        if name in OPENERS:
            stack.append((name, line))
        elif name in ("ELSE", "ELSEIF"):
            if not stack or stack[-1][0] != "IF":
                out.append(Problem(line, f"{name} outside an IF block"))
        elif name in CLOSERS:
            opener = CLOSERS[name]
            if not stack:
                out.append(Problem(line, f"{name} without its {opener}"))
            elif stack[-1][0] != opener:
                top, at = stack[-1]
                out.append(Problem(line, f"{name} closes the {top} of line {at}, which needs {OPENERS[top]}"))
                if any(o == opener for o, _ in stack):
                    while stack and stack[-1][0] != opener:
                        stack.pop()
                    stack.pop()
            else:
                stack.pop()
        elif name == "LABEL" and ins.label:
            if ins.label in labels:
                out.append(Problem(line, f"LABEL *{ins.label} is also on line {labels[ins.label]}"))
            else:
                labels[ins.label] = line
        elif name == "JUMP" and ins.label:
            jumps.append((ins.label, line))
        if ins.is_motion and ins.positionId and not ins.positionId.upper().startswith("G"):
            if not _same_point(ins.positionId, point_names):
                out.append(Problem(line, f"{name} to {ins.positionId}: the job has no such point"))
        out.extend(Problem(line, p) for p in _type_problems(ins))
    for opener, at in stack:
        out.append(Problem(at, f"{opener} without its {OPENERS[opener]}"))
    for label, at in jumps:
        if label not in labels:
            out.append(Problem(at, f"JUMP *{label}: the job has no LABEL *{label}"))
    out.sort(key=lambda p: p.line)
    return out


def _type_problems(ins: Instruction) -> list[str]:
    name = ins.name
    out: list[str] = []
    kind = var_kind(ins.varname)
    if name == "DIN" and kind not in (None, "B", "I"):
        out.append(f"DIN reads an input (0/1) into {ins.varname}: use a bool (B) or int (I) variable")
    if name == "AIN" and kind not in (None, "D", "I"):
        out.append(f"AIN reads a voltage into {ins.varname}: use a double (D) variable")
    if name in ARITH and kind is not None:
        v = ins.value
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            if kind == "I" and not float(v).is_integer():
                out.append(f"{name} {ins.varname} {v}: {ins.varname} is an int, {v} is not a whole number")
            if kind == "B" and float(v) not in (0.0, 1.0):
                out.append(f"{name} {ins.varname} {v}: {ins.varname} is a bool (0 or 1)")
            if kind == "S":
                out.append(f"{name} {ins.varname}: {ins.varname} is a string, not a number")
        elif isinstance(v, str) and var_kind(v) == "S" and kind != "S":
            out.append(f"{name} {ins.varname} {v}: {v} is a string variable")
        if kind == "B" and name in ("MUL", "DIV", "MOD", "ADD", "SUB"):
            out.append(f"{name} on {ins.varname}: arithmetic on a bool variable")
    if ins.is_motion:
        for key, label in (("ParaV", "speed"), ("ParaPL", "PL"), ("ParaACC", "ACC"), ("ParaDEC", "DEC")):
            p = getattr(ins, key)
            if p is not None and p.varname and var_kind(p.varname) in ("B", "S"):
                out.append(f"{name} {label}={p.varname}: a {'bool' if var_kind(p.varname) == 'B' else 'string'} variable is not a number")
    return out


__all__ = ["Problem", "check_program", "var_kind"]
