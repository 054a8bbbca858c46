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
- Each instruction is one line in the pendant's listing style. Whatever the instruction JSON
  carries that the listing cannot say (``ParaV.secondvalue``, unknown keys, an unknown type) follows
  on the same line after `` ;; `` as compact JSON, so every field round-trips; a line written by
  hand without that tail is complete as it stands.
- ``/POS`` holds the points the job owns (``P0001``, ``E0001``) as compact JSON objects,
  ``/VAR`` its local numeric variables (``B``/``I``/``D`` prefix: bool/int/double; text after
  `` ; `` is the variable's note).

The instruction JSON (protocol-notes.md) identifies an instruction by ``type``. Both schemas are
accepted on input (nested ``ParaV``/``ParaACC``/``ParaDEC``/``ParaPL`` objects, or flat ``velocity``,
``vUnit``, ``acc``, ``dec``, ``pl``); :func:`normalize` turns either into the nested one, which is
what the simulator stores and runs.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from typing import Any

# Instruction types of the instruction JSON (protocol-notes.md), plus the few the notes do not
# number (NOP, END, ENDIF, WAIT, SET, ARCON, ARCOF) which we number ourselves; documented in docs/job-format.md.
TYPES: dict[str, int] = {
    "NOP": 0,
    "MOVJ": 1,
    "MOVL": 2,
    "MOVC": 3,
    "MOVCA": 4,
    "IMOV": 5,
    "MOVS": 6,
    "TIMER": 7,
    "IF": 9,
    "ELSE": 10,
    "ELSEIF": 11,
    "ENDIF": 12,
    "WHILE": 13,
    "ENDWHILE": 14,
    "DOUT": 16,
    "DIN": 17,
    "WAIT": 18,
    "AOUT": 20,
    "AIN": 21,
    "PULSEOUT": 22,
    "SPEED": 30,
    "SET": 41,
    "ADD": 42,
    "SUB": 43,
    "MUL": 44,
    "DIV": 45,
    "MOD": 46,
    "LABEL": 50,
    "ARCON": 60,
    "ARCOF": 61,
    "JUMP": 51,
    "UNTIL": 85,
    "ENDUNTIL": 86,
    "CRAFTLINE": 87,
    "CMDNOTE": 125,
    "END": 255,
}
NAMES: dict[int, str] = {v: k for k, v in TYPES.items()}
MOTION = {"MOVJ", "MOVL", "MOVC", "MOVCA", "IMOV", "MOVS"}
PARAS = ("ParaV", "ParaACC", "ParaDEC", "ParaPL")
#: m_vUnit codes: 0 cm/s, 1 mm/s, 2 %
V_UNITS = {0: "cm/s", 1: "mm/s", 2: "%"}
V_UNIT_CODES = {v: k for k, v in V_UNITS.items()}

HEADER = "; pendant job file - format: docs/job-format.md"
EXTRA_SEP = " ;; "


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


def fmt_num(value: Any) -> str:
    """Numbers as a person writes them: ``10``, ``0.5``, ``-90``."""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, (int, float)):
        f = float(value)
        if f.is_integer() and abs(f) < 1e15:
            return str(int(f))
        return repr(round(f, 9))
    return str(value)


def _parse_scalar(text: str) -> Any:
    t = text.strip()
    try:
        f = float(t)
    except ValueError:
        return t
    return int(f) if f.is_integer() and "." not in t and "e" not in t.lower() else f


def type_of(instr: dict) -> int:
    """The integer instruction type; accepts a mnemonic in ``type``/``name``/``t``."""
    t = instr.get("type")
    if isinstance(t, bool):
        t = None
    if isinstance(t, (int, float)):
        return int(t)
    if isinstance(t, str):
        s = t.strip().upper()
        if s in TYPES:
            return TYPES[s]
        try:
            return int(float(s))
        except ValueError:
            pass
    for key in ("name", "t", "cmd"):
        v = instr.get(key)
        if isinstance(v, str) and v.strip().upper() in TYPES:
            return TYPES[v.strip().upper()]
    short = {"moj": "MOVJ", "mol": "MOVL", "moc": "MOVC"}
    v = instr.get("t")
    if isinstance(v, str) and v.lower() in short:
        return TYPES[short[v.lower()]]
    raise JobFormatError("instruction has no known 'type'")


def mnemonic(instr: dict) -> str:
    t = type_of(instr)
    return NAMES.get(t, f"CMD{t}")


def _para(value: Any = 0, varname: str = "", **extra: Any) -> dict:
    d = {"data": value, "value": 0, "secondvalue": 0, "varname": varname}
    d.update(extra)
    return d


def normalize(instr: Any) -> dict:
    """Either instruction schema -> the nested one (a new dict; the input is not changed)."""
    if not isinstance(instr, dict):
        raise JobFormatError("an instruction must be a JSON object")
    out = json.loads(json.dumps(instr))  # deep copy, JSON types only
    t = type_of(out)
    out["type"] = t
    for key in ("name", "t"):
        if isinstance(out.get(key), str) and out[key].strip().upper() in TYPES | {"MOJ": 1, "MOL": 2, "MOC": 3}:
            out.pop(key)
    lo = out.get("logout", False)
    out["logout"] = lo.strip().lower() in ("1", "true", "yes") if isinstance(lo, str) else bool(lo)
    for key in ("port", "line"):
        if key in out and not isinstance(out[key], bool):
            out[key] = int(_num(out[key]))
    for key in ("time", "speed"):
        if key in out and not isinstance(out[key], str):
            out[key] = _num(out[key])
    if "value" in out and (NAMES.get(t) in ("DOUT", "WAIT", "AOUT") or not isinstance(out["value"], str)):
        out["value"] = _num(out["value"])
    if NAMES.get(t) in MOTION:
        flat = {"velocity": "ParaV", "acc": "ParaACC", "dec": "ParaDEC", "pl": "ParaPL"}
        for fkey, pkey in flat.items():
            if fkey in out and pkey not in out:
                v = out.pop(fkey)
                if isinstance(v, dict):
                    out[pkey] = v
                elif isinstance(v, str) and v and not _looks_number(v):
                    out[pkey] = _para(0, v)
                else:
                    out[pkey] = _para(_num(v))
        if "vUnit" in out:
            unit = out.pop("vUnit")
            out.setdefault("ParaV", _para(0))
            out["ParaV"]["m_vUnit"] = int(_num(unit, 2))
        for pkey in PARAS:
            p = out.get(pkey)
            if p is None:
                continue
            if not isinstance(p, dict):
                out[pkey] = _para(_num(p))
                continue
            for k, v in (("data", 0), ("value", 0), ("secondvalue", 0), ("varname", "")):
                p.setdefault(k, v)
        # A motion line always has all four parameters; fill what the sender left out.
        defaults = {"ParaV": 10 if t == TYPES["MOVJ"] else 100, "ParaACC": 10, "ParaDEC": 10, "ParaPL": 0}
        for pkey, dv in defaults.items():
            if not isinstance(out.get(pkey), dict):
                out[pkey] = _para(dv)
        if "m_vUnit" not in out["ParaV"]:
            out["ParaV"]["m_vUnit"] = 2 if t == TYPES["MOVJ"] else 1
        for alias in ("position", "pos", "point", "posName"):
            if alias in out and "positionId" not in out and "RobotPos" not in out:
                v = out.pop(alias)
                if isinstance(v, str):
                    out["positionId"] = v
                elif isinstance(v, dict):
                    out["RobotPos"] = v
                elif isinstance(v, list):
                    out["RobotPos"] = {"ctype": 0, "data": v}
    return out


def _looks_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


# ----------------------------------------------------------------------------- listing: render


def _para_text(p: dict | None, default_unit: str = "") -> str:
    if not p:
        return "0"
    if p.get("varname"):
        return str(p["varname"])
    return fmt_num(p.get("data", 0)) + default_unit


def _v_text(instr: dict) -> str:
    p = instr.get("ParaV") or {}
    unit = V_UNITS.get(int(_num(p.get("m_vUnit", 2), 2)), "%")
    key = "VJ" if instr["type"] == TYPES["MOVJ"] else "V"
    if p.get("varname"):
        return f"{key}={p['varname']}{unit}"
    return f"{key}={fmt_num(p.get('data', 0))}{unit}"


def _target_text(instr: dict) -> str:
    if instr.get("positionId"):
        return str(instr["positionId"])
    rp = instr.get("RobotPos")
    if isinstance(rp, dict):
        return "#" + json.dumps(rp, separators=(",", ":"), sort_keys=True, ensure_ascii=False)
    return "P?"


def _io(prefix: str, port: Any) -> str:
    return f"{prefix}#({fmt_num(port)})"


def _value_text(v: Any) -> str:
    return v if isinstance(v, str) else fmt_num(v)


def _render(instr: dict) -> str:
    name = mnemonic(instr)
    t = instr["type"]
    g = instr.get
    if name in MOTION:
        parts = [name, _target_text(instr), _v_text(instr)]
        parts.append("PL=" + _para_text(g("ParaPL")))
        parts.append("ACC=" + _para_text(g("ParaACC")))
        parts.append("DEC=" + _para_text(g("ParaDEC")))
        return " ".join(parts)
    if name in ("NOP", "END", "ELSE", "ENDIF", "ENDWHILE", "ENDUNTIL", "ARCON", "ARCOF"):
        return name
    if name == "TIMER":
        return f"TIMER T={fmt_num(g('time', 0))}"
    if name in ("IF", "ELSEIF", "WHILE", "UNTIL"):
        return f"{name} {g('condition', '')}".rstrip()
    if name == "DOUT":
        return f"DOUT {_io('OT', g('port', 0))} {'ON' if _num(g('value', 0)) else 'OFF'}"
    if name == "PULSEOUT":
        return f"PULSEOUT {_io('OT', g('port', 0))} T={fmt_num(g('time', 0))}"
    if name == "DIN":
        return f"DIN {g('varname', '')} {_io('IN', g('port', 0))}"
    if name == "WAIT":
        return f"WAIT {_io('IN', g('port', 0))}={'ON' if _num(g('value', 1)) else 'OFF'} T={fmt_num(g('time', 0))}"
    if name == "AOUT":
        return f"AOUT {_io('AO', g('port', 0))} {fmt_num(g('value', 0))}"
    if name == "AIN":
        return f"AIN {g('varname', '')} {_io('AI', g('port', 0))}"
    if name == "SPEED":
        return f"SPEED SP={fmt_num(g('speed', 100))}"
    if name in ("SET", "ADD", "SUB", "MUL", "DIV", "MOD"):
        return f"{name} {g('varname', '')} {_value_text(g('value', 0))}"
    if name == "LABEL":
        return f"LABEL *{g('label', '')}"
    if name == "JUMP":
        text = f"JUMP *{g('label', '')}"
        return text + (f" IF {g('condition')}" if g("condition") else "")
    if name == "CRAFTLINE":
        return f"CRAFTLINE {fmt_num(g('line', 0))}"
    if name == "CMDNOTE":
        return f"CMDNOTE {g('note', '')}".rstrip()
    return f"CMD{t}"


# ------------------------------------------------------------------------------ listing: parse

_IO_RE = re.compile(r"^(OT|IN|AO|AI)#\((\-?[\d.]+)\)$", re.I)


def _parse_io(tok: str, line: str) -> int:
    m = _IO_RE.match(tok)
    if not m:
        raise JobFormatError(f"expected a port like OT#(5) in {line!r}")
    return int(float(m.group(2)))


def _parse_para(text: str) -> dict:
    t = text.strip()
    if _looks_number(t):
        return _para(_parse_scalar(t))
    return _para(0, t)


def _kv(tokens: list[str]) -> dict[str, str]:
    out = {}
    for tok in tokens:
        if "=" in tok:
            k, v = tok.split("=", 1)
            out[k.upper()] = v
    return out


def _parse_head(text: str) -> dict:
    line = text.strip()
    if not line:
        raise JobFormatError("empty instruction line")
    head, _, rest = line.partition(" ")
    name = head.upper()
    rest = rest.strip()
    if name.startswith("CMD") and name[3:].isdigit():
        return {"type": int(name[3:])}
    if name not in TYPES:
        raise JobFormatError(f"unknown instruction {head!r}")
    t = TYPES[name]
    d: dict[str, Any] = {"type": t}
    toks = rest.split()
    if name in MOTION:
        if not toks:
            raise JobFormatError(f"{name} needs a target point: {line!r}")
        target = toks[0]
        if target.startswith("#"):
            # inline position: the JSON may contain spaces only if hand-written; rejoin up to '}'
            depth, buf, i = 0, [], 0
            joined = rest
            for i, ch in enumerate(joined):
                buf.append(ch)
                if ch == "{":
                    depth += 1
                elif ch == "}":
                    depth -= 1
                    if depth == 0:
                        break
            try:
                d["RobotPos"] = json.loads("".join(buf)[1:])
            except json.JSONDecodeError as exc:
                raise JobFormatError(f"bad inline position in {line!r}: {exc.msg}") from None
            toks = joined[i + 1 :].split()
        else:
            d["positionId"] = target
            toks = toks[1:]
        kv = _kv(toks)
        v = kv.get("VJ", kv.get("V", "0"))
        unit = 2
        for u, code in (("mm/s", 1), ("cm/s", 0), ("%", 2)):
            if v.endswith(u):
                v, unit = v[: -len(u)], code
                break
        pv = _parse_para(v)
        pv["m_vUnit"] = unit
        d["ParaV"] = pv
        d["ParaPL"] = _parse_para(kv.get("PL", "0"))
        d["ParaACC"] = _parse_para(kv.get("ACC", "0"))
        d["ParaDEC"] = _parse_para(kv.get("DEC", "0"))
        return d
    kv = _kv(toks)
    if name == "TIMER":
        d["time"] = _parse_scalar(kv.get("T", "0"))
    elif name in ("IF", "ELSEIF", "WHILE", "UNTIL"):
        d["condition"] = rest
    elif name == "DOUT":
        if len(toks) < 2:
            raise JobFormatError(f"DOUT needs a port and ON/OFF: {line!r}")
        d["port"] = _parse_io(toks[0], line)
        d["value"] = 1 if toks[1].upper() in ("ON", "1", "HIGH") else 0
    elif name == "PULSEOUT":
        d["port"] = _parse_io(toks[0], line) if toks else 0
        d["time"] = _parse_scalar(kv.get("T", "0"))
    elif name in ("DIN", "AIN"):
        if len(toks) < 2:
            raise JobFormatError(f"{name} needs a variable and a port: {line!r}")
        d["varname"] = toks[0]
        d["port"] = _parse_io(toks[1], line)
    elif name == "WAIT":
        if not toks:
            raise JobFormatError(f"WAIT needs a port: {line!r}")
        port, _, val = toks[0].partition("=")
        d["port"] = _parse_io(port, line)
        d["value"] = 0 if val.upper() in ("OFF", "0", "LOW") else 1
        d["time"] = _parse_scalar(kv.get("T", "0"))
    elif name == "AOUT":
        if len(toks) < 2:
            raise JobFormatError(f"AOUT needs a port and a value: {line!r}")
        d["port"] = _parse_io(toks[0], line)
        d["value"] = _parse_scalar(toks[1])
    elif name == "SPEED":
        d["speed"] = _parse_scalar(kv.get("SP", toks[0] if toks else "100"))
    elif name in ("SET", "ADD", "SUB", "MUL", "DIV", "MOD"):
        if len(toks) < 2:
            raise JobFormatError(f"{name} needs a variable and a value: {line!r}")
        d["varname"] = toks[0]
        d["value"] = _parse_scalar(toks[1])
    elif name == "LABEL":
        d["label"] = rest.lstrip("*")
    elif name == "JUMP":
        label, _, cond = rest.partition(" IF ")
        d["label"] = label.strip().lstrip("*")
        if cond.strip():
            d["condition"] = cond.strip()
    elif name == "CRAFTLINE":
        d["line"] = _parse_scalar(toks[0]) if toks else 0
    elif name == "CMDNOTE":
        d["note"] = rest
    return d


# ------------------------------------------------------------------------ round-trip machinery

_DEL = {"$del": True}


def _diff(orig: Any, parsed: Any) -> Any:
    """What must be layered on ``parsed`` to get ``orig`` (None: nothing)."""
    if isinstance(orig, dict) and isinstance(parsed, dict):
        out = {}
        for k, v in orig.items():
            if k not in parsed:
                out[k] = v
            else:
                d = _diff(v, parsed[k])
                if d is not None:
                    out[k] = d
        for k in parsed:
            if k not in orig:
                out[k] = _DEL
        return out or None
    if type(orig) is not type(parsed) and not (
        isinstance(orig, (int, float)) and isinstance(parsed, (int, float)) and not isinstance(orig, bool) and not isinstance(parsed, bool)
    ):
        return {"$set": orig} if isinstance(orig, dict) else orig
    if orig != parsed:
        return {"$set": orig} if isinstance(orig, dict) else orig
    return None


def _apply(base: dict, patch: dict) -> dict:
    for k, v in patch.items():
        if v == _DEL:
            base.pop(k, None)
        elif isinstance(v, dict) and set(v) == {"$set"}:
            base[k] = v["$set"]
        elif isinstance(v, dict) and isinstance(base.get(k), dict):
            _apply(base[k], v)
        else:
            base[k] = v
    return base


def to_listing(instr: dict) -> str:
    """One listing line for an instruction (either schema); lossless (see the module doc)."""
    d = normalize(instr)
    logout = bool(d.get("logout", False))
    body = _render(d)
    parsed = _parse_head(body)
    parsed["logout"] = logout
    extra = _diff(d, parsed)
    text = ("//" if logout else "") + body
    if extra or EXTRA_SEP in body:  # a tail always follows a body that contains the separator
        text += EXTRA_SEP + json.dumps(extra or {}, separators=(",", ":"), sort_keys=True, ensure_ascii=False)
    return text


def from_listing(line: str) -> dict:
    """Parse one listing line back to the (nested) instruction JSON."""
    text = line.rstrip("\n")
    extra = None
    if EXTRA_SEP in text:
        head, _, tail = text.rpartition(EXTRA_SEP)
        try:
            extra = json.loads(tail)
        except json.JSONDecodeError:
            extra = None  # not ours: the ' ;; ' is part of the text (a note)
        if isinstance(extra, dict):
            text = head
        else:
            extra = None
    text = text.strip()
    logout = text.startswith("//")
    if logout:
        text = text[2:].strip()
    d = _parse_head(text)
    d["logout"] = logout
    if extra:
        _apply(d, extra)
    return d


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
            out.append(f"CREATED {self.created}")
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
                text += f" ; {var['note']}"
            out.append(text)
        return "\n".join(out) + "\n"

    def to_bytes(self) -> bytes:
        return self.to_text().encode("utf-8")

    @classmethod
    def from_text(cls, text: str, name: str = "", robot: int = 1, suffix: str = "JBR") -> "Job":
        job = cls(name=name, robot=robot, suffix=suffix)
        section = "head"
        saw_inst = False
        for n, raw in enumerate(text.splitlines(), 1):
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
                        raise JobFormatError(f"unknown header line {line!r}")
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
        for n, raw in enumerate(text.splitlines(), 1):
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
