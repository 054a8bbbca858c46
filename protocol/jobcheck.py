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

Each problem has a stable ``code`` and its ``args`` (``Problem(7, "no_point", {"op": "MOVJ",
"point": "P0007"})``); ``.text`` is its English text (:data:`PROBLEM_TEXTS`), for the CLI and logs.
A user interface translates by code: nothing here knows of languages.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence

from .models.instructions import ARITH, Instruction

FIRST_LINE = 2  # NOP is line 1

OPENERS = {"IF": "ENDIF", "WHILE": "ENDWHILE", "UNTIL": "ENDUNTIL"}
CLOSERS = {v: k for k, v in OPENERS.items()}
_VAR = re.compile(r"^(G?)([BIDS])(\d{1,5})$", re.I)


#: problem code -> its English text, ``str.format``-ed with the problem's args. Every code the
#: checker can produce is here (``Problem.text`` raises KeyError for one that is not).
PROBLEM_TEXTS: dict[str, str] = {
    "else_outside": "{op} outside an IF block",
    "close_without_open": "{op} without its {opener}",
    "close_mismatch": "{op} closes the {top} of line {at}, which needs {needs}",
    "open_without_close": "{op} without its {closer}",
    "label_twice": "LABEL *{label} is also on line {other}",
    "no_label": "JUMP *{label}: the job has no LABEL *{label}",
    "no_point": "{op} to {point}: the job has no such point",
    "din_type": "DIN reads an input (0/1) into {var}: use a bool (B) or int (I) variable",
    "ain_type": "AIN reads a voltage into {var}: use a double (D) variable",
    "int_fraction": "{op} {var} {value}: {var} is an int, {value} is not a whole number",
    "bool_value": "{op} {var} {value}: {var} is a bool (0 or 1)",
    "string_number": "{op} {var}: {var} is a string, not a number",
    "string_var": "{op} {var} {value}: {value} is a string variable",
    "bool_arith": "{op} on {var}: arithmetic on a bool variable",
    "param_bool": "{op} {param}={var}: a bool variable is not a number",
    "param_string": "{op} {param}={var}: a string variable is not a number",
}


@dataclass(frozen=True)
class Problem:
    line: int
    code: str
    args: Mapping[str, Any] = field(default_factory=dict, hash=False)

    @property
    def text(self) -> str:
        """The English text (the UI shows its own translation of ``code``)."""
        return PROBLEM_TEXTS[self.code].format(**self.args)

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
                out.append(Problem(line, "else_outside", {"op": name}))
        elif name in CLOSERS:
            opener = CLOSERS[name]
            if not stack:
                out.append(Problem(line, "close_without_open", {"op": name, "opener": opener}))
            elif stack[-1][0] != opener:
                top, at = stack[-1]
                out.append(Problem(line, "close_mismatch", {"op": name, "top": top, "at": at, "needs": OPENERS[top]}))
                if any(o == opener for o, _ in stack):
                    while stack and stack[-1][0] != opener:
                        stack.pop()
                    stack.pop()
            else:
                stack.pop()
        elif name == "LABEL" and ins.label:
            if ins.label in labels:
                out.append(Problem(line, "label_twice", {"label": ins.label, "other": labels[ins.label]}))
            else:
                labels[ins.label] = line
        elif name == "JUMP" and ins.label:
            jumps.append((ins.label, line))
        if ins.is_motion and ins.positionId and not ins.positionId.upper().startswith("G"):
            if not _same_point(ins.positionId, point_names):
                out.append(Problem(line, "no_point", {"op": name, "point": ins.positionId}))
        out.extend(Problem(line, code, args) for code, args in _type_problems(ins))
    for opener, at in stack:
        out.append(Problem(at, "open_without_close", {"op": opener, "closer": OPENERS[opener]}))
    for label, at in jumps:
        if label not in labels:
            out.append(Problem(at, "no_label", {"label": label}))
    out.sort(key=lambda p: p.line)
    return out


def _type_problems(ins: Instruction) -> list[tuple[str, dict[str, Any]]]:
    """(code, args) of each type problem of one instruction."""
    name = ins.name
    out: list[tuple[str, dict[str, Any]]] = []
    var = ins.varname
    kind = var_kind(var)
    if name == "DIN" and kind not in (None, "B", "I"):
        out.append(("din_type", {"var": var}))
    if name == "AIN" and kind not in (None, "D", "I"):
        out.append(("ain_type", {"var": var}))
    if name in ARITH and kind is not None:
        v = ins.value
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            if kind == "I" and not float(v).is_integer():
                out.append(("int_fraction", {"op": name, "var": var, "value": v}))
            if kind == "B" and float(v) not in (0.0, 1.0):
                out.append(("bool_value", {"op": name, "var": var, "value": v}))
            if kind == "S":
                out.append(("string_number", {"op": name, "var": var}))
        elif isinstance(v, str) and var_kind(v) == "S" and kind != "S":
            out.append(("string_var", {"op": name, "var": var, "value": v}))
        if kind == "B" and name in ("MUL", "DIV", "MOD", "ADD", "SUB"):
            out.append(("bool_arith", {"op": name, "var": var}))
    if ins.is_motion:
        # the parameter as the listing writes it (VJ= for MOVJ, V= for the others)
        for key, param in (("ParaV", "VJ" if name == "MOVJ" else "V"), ("ParaPL", "PL"), ("ParaACC", "ACC"), ("ParaDEC", "DEC")):
            p = getattr(ins, key)
            pkind = var_kind(p.varname) if p is not None and p.varname else None
            if pkind in ("B", "S"):
                out.append(("param_bool" if pkind == "B" else "param_string", {"op": name, "param": param, "var": p.varname}))
    return out


__all__ = ["PROBLEM_TEXTS", "Problem", "check_program", "var_kind"]
