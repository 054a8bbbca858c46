"""Job program instructions: the instruction JSON (``cmd->toJson()`` in the spec) and its listing line.

``Instruction`` is a payload model (lenient ``Instruction.inbound(d)``, strict ``Instruction(...)``)
for the JSON that 0x3121/0x3122 (insert/modify), 0x3001 and 0x3003/0x3004 carry.

* The instruction is identified by an integer ``type`` (docs/protocol.md: MOVJ 1, MOVL 2, ...).
  Types without a known number (NOP, ENDIF, WAIT, SET, END) use the numbers the simulator's job
  file format uses, so both sides agree.
* Both schemas are read: nested ``ParaV``/``ParaACC``/``ParaDEC``/``ParaPL`` objects
  (``{data, value, secondvalue, varname}``, ``ParaV.m_vUnit`` 0 cm/s, 1 mm/s, 2 %) with the target as
  ``positionId`` (``P0001``, ``GP0015``, ``E0001``) or an inline ``RobotPos {ctype, key, data}``; and
  the flat one (``velocity``, ``vUnit``, ``acc``, ``dec``, ``pl``, target in ``pos``/``posName``).
  ``wire_dict()`` always emits the nested one.
* ``to_listing()`` is the pendant's text line (``MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10``,
  ``MOVL P0002 V=200mm/s PL=0 ACC=20 DEC=20``, ``TIMER T=1``, ``DOUT OT#(3) ON``, ``//`` prefix when
  commented out) and ``Instruction.from_listing(text)`` parses it back: every field the line shows
  round-trips. ``to_listing(lossless=True)`` appends `` ;; {json}`` with whatever the line cannot
  show (``secondvalue``, unknown keys...), which ``from_listing`` merges back, so nothing is lost.
  The syntax is the one of the simulator's job file format (pendant_tui/simulator/jobfile.py).
"""

from __future__ import annotations

import json
import math
import re
from typing import Annotated, Any

from pydantic import Field, ValidationError, ValidationInfo, field_validator, model_validator

from .base import (
    Bool,
    Check,
    Float,
    FloatList,
    Int,
    Payload,
    PayloadError,
    Range,
    Str,
    field_error,
    is_inbound,
)

# -- instruction types -----------------------------------------------------------------------------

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
    "JUMP": 51,
    "UNTIL": 85,
    "ENDUNTIL": 86,
    "ARCON": 60,  # arc on (welding); numbered by the simulator, not by controllers we know
    "ARCOF": 61,  # arc off
    "CRAFTLINE": 87,
    "CMDNOTE": 125,
    "END": 255,
}
NAMES: dict[int, str] = {v: k for k, v in TYPES.items()}
MOTION = frozenset({"MOVJ", "MOVL", "MOVC", "MOVCA", "IMOV", "MOVS"})
#: Instructions whose line is just the mnemonic.
BARE = frozenset({"NOP", "END", "ELSE", "ENDIF", "ENDWHILE", "ENDUNTIL"})
ARITH = frozenset({"SET", "ADD", "SUB", "MUL", "DIV", "MOD"})
CONDITIONAL = frozenset({"IF", "ELSEIF", "WHILE", "UNTIL"})

V_UNITS = {0: "cm/s", 1: "mm/s", 2: "%"}
#: Short mnemonics some clients put in a "t" key (the spec's 0x3121 example: {"t":"moj"}).
SHORT = {"moj": "MOVJ", "mol": "MOVL", "moc": "MOVC"}

EXTRA_SEP = " ;; "

_POINT_RE = re.compile(r"^G?[PE]\d{1,5}$")
_VAR_RE = re.compile(r"^G?[A-Z]{1,2}\d{1,5}$")
_LABEL_RE = re.compile(r"^[A-Za-z0-9_]{1,32}$")


class ListingError(PayloadError):
    """A listing line that cannot be parsed; the text says what is wrong."""


def fmt_num(value: Any) -> str:
    """Numbers as a person writes them: ``10``, ``0.5``, ``-90``."""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, (int, float)):
        f = float(value)
        if math.isfinite(f) and f.is_integer() and abs(f) < 1e15:
            return str(int(f))
        return repr(round(f, 9))
    return str(value)


def _scalar(text: str) -> Any:
    t = text.strip()
    try:
        f = float(t)
    except ValueError:
        return t
    if f.is_integer() and "." not in t and "e" not in t.lower():
        return int(f)
    return f


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _type_code(value: Any, data: dict) -> int | None:
    if isinstance(value, bool):
        value = None
    if isinstance(value, (int, float)):
        return int(value)
    if isinstance(value, str):
        s = value.strip()
        if s.upper() in TYPES:
            return TYPES[s.upper()]
        if _is_number(s):
            return int(float(s))
    for key in ("name", "t"):
        v = data.get(key)
        if isinstance(v, str):
            u = SHORT.get(v.strip().lower(), v.strip().upper())
            if u in TYPES:
                return TYPES[u]
    return None


# -- parameter and position objects -------------------------------------------------------------------


class Para(Payload):
    """A motion parameter (``ParaV``/``ParaACC``/``ParaDEC``/``ParaPL``).

    ``data`` is the value; a non-empty ``varname`` means "take the value from this variable".
    ``m_vUnit`` (ParaV only): 0 cm/s, 1 mm/s, 2 %.
    """

    data: Float = 0
    value: Float = 0
    secondvalue: Float = 0
    varname: Str = ""
    m_vUnit: Annotated[Int, Range(0, 2)] | None = None

    @model_validator(mode="before")
    @classmethod
    def _bare_value(cls, v: Any) -> Any:
        # Some clients send a bare number (or a variable name) where the object belongs.
        return _flat_para(v) if isinstance(v, (int, float, str)) and not isinstance(v, bool) else v

    @property
    def uses_variable(self) -> bool:
        return bool(self.varname)

    def text(self) -> str:
        return self.varname or fmt_num(self.data)


class RobotPos(Payload):
    """An inline position: ``ctype`` coordinate type (0 joint, 1 Cartesian, 2 tool, 3 user),
    optional ``key`` (the point's name) and ``data`` (robot values plus external axes)."""

    ctype: Annotated[Int, Range(0, 3)] = 0
    key: Str | None = None
    data: Annotated[FloatList, Check(lambda v: all(math.isfinite(x) for x in v), "values must be finite numbers")] = Field(
        default_factory=list
    )

    @model_validator(mode="before")
    @classmethod
    def _list_is_data(cls, v: Any) -> Any:
        return {"data": v} if isinstance(v, list) else v


# The wire field is called RobotPos, like its type; this alias keeps the annotation unambiguous.
_RobotPos = RobotPos


def _flat_para(v: Any) -> Any:
    """A flat-schema parameter value -> a Para dict (number, numeric string, variable name, or dict)."""
    if isinstance(v, dict):
        return v
    if isinstance(v, str):
        s = v.strip().rstrip("%")
        if s and not _is_number(s):
            return {"data": 0, "varname": s}
        return {"data": float(s) if s else 0}
    return {"data": v}


# -- the instruction -------------------------------------------------------------------------------------


class Instruction(Payload):
    """One job program instruction (see the module docstring)."""

    type: Int
    logout: Bool = False
    # Motion
    positionId: Str | None = None
    RobotPos: _RobotPos | None = None
    ParaV: Para | None = None
    ParaACC: Para | None = None
    ParaDEC: Para | None = None
    ParaPL: Para | None = None
    # Everything else (the fields the simulator's job format uses)
    time: Float | None = None
    condition: Str | None = None
    port: Int | None = None
    # A number, or a variable name / expression (SET I001 I002).
    value: Float | str | None = None
    varname: Str | None = None
    speed: Float | None = None
    label: Str | None = None
    line: Int | None = None
    note: Str | None = None

    # -- reading either schema --------------------------------------------------------------------

    @model_validator(mode="before")
    @classmethod
    def _normalise(cls, data: Any, info: ValidationInfo) -> Any:
        if not isinstance(data, dict):
            return data
        d = dict(data)
        code = _type_code(d.get("type"), d)
        if code is not None:
            d["type"] = code
            for key in ("name", "t"):
                if isinstance(d.get(key), str) and SHORT.get(d[key].strip().lower(), d[key].strip().upper()) in TYPES:
                    d.pop(key)
        name = NAMES.get(code) if code is not None else None
        if name in MOTION:
            for flat, nested in (("velocity", "ParaV"), ("acc", "ParaACC"), ("dec", "ParaDEC"), ("pl", "ParaPL")):
                if flat in d and nested not in d:
                    d[nested] = _flat_para(d.pop(flat))
            if "vUnit" in d:
                unit = d.pop("vUnit")
                pv = dict(d.get("ParaV") or {})
                pv.setdefault("m_vUnit", unit)
                d["ParaV"] = pv
            for alias in ("posName", "position", "point", "pos"):
                if alias in d and "positionId" not in d and "RobotPos" not in d:
                    v = d.pop(alias)
                    if isinstance(v, str):
                        d["positionId"] = v
                    elif isinstance(v, (dict, list)):
                        d["RobotPos"] = v
        return d

    @field_validator("type")
    @classmethod
    def _known_type(cls, v: int, info: ValidationInfo) -> int:
        if not is_inbound(info) and v not in NAMES:
            raise ValueError(f"unknown instruction type {v}")
        return v

    @model_validator(mode="after")
    def _check_outbound(self, info: ValidationInfo):
        if is_inbound(info):
            return self
        name = self.name
        if name in MOTION:
            if not self.positionId and self.RobotPos is None:
                raise field_error("positionId", f"{name} needs a target: positionId (e.g. P0001) or RobotPos")
            if self.positionId and not _POINT_RE.match(self.positionId):
                raise field_error("positionId", f"{self.positionId!r} is not a point name like P0001, GP0001 or E0001")
            v = self.ParaV
            if v is not None and not v.varname:
                unit = v.m_vUnit if v.m_vUnit is not None else (2 if name == "MOVJ" else 1)
                if unit == 2 and not 1 <= v.data <= 100:
                    raise field_error("ParaV.data", "joint speed must be 1..100 %")
                if unit != 2 and not v.data > 0:
                    raise field_error("ParaV.data", "speed must be more than 0")
            for pname, lo, hi in (("ParaACC", 1, 100), ("ParaDEC", 1, 100), ("ParaPL", 0, 5)):
                p = getattr(self, pname)
                if p is not None and not p.varname and not lo <= p.data <= hi:
                    raise field_error(f"{pname}.data", f"must be {lo}..{hi}")
        if name in ("DOUT", "DIN", "AOUT", "AIN", "PULSEOUT", "WAIT") and (self.port is None or self.port < 1):
            raise field_error("port", f"{name} needs a port number of 1 or more")
        if name in ("DOUT", "WAIT") and (self.value not in (0, 1) or isinstance(self.value, str)):
            if not (name == "WAIT" and self.value is None):  # WAIT defaults to "until ON"
                raise field_error("value", f"{name} value must be 0 (OFF) or 1 (ON)")
        if name == "AOUT" and not isinstance(self.value, (int, float)):
            raise field_error("value", "AOUT needs a value (volts)")
        if name in ARITH and self.value is None:
            raise field_error("value", f"{name} needs a value (a number or a variable)")
        if name in ("TIMER", "PULSEOUT") and (self.time is None or not (0 <= self.time < 1e6)):
            raise field_error("time", f"{name} needs a time T of 0 or more seconds")
        if name in ARITH | {"DIN", "AIN"} and not (self.varname and _VAR_RE.match(self.varname)):
            raise field_error("varname", f"{name} needs a variable name like I001, D001, B001 or GI001")
        if name in ("LABEL", "JUMP") and not (self.label and _LABEL_RE.match(self.label)):
            raise field_error("label", f"{name} needs a label (letters, digits, _)")
        if name in CONDITIONAL and not self.condition:
            raise field_error("condition", f"{name} needs a condition")
        if name == "SPEED" and (self.speed is None or not 1 <= self.speed <= 100):
            raise field_error("speed", "SPEED SP must be 1..100 %")
        for key in ("condition", "note", "varname", "label", "positionId"):
            text = getattr(self, key)
            if text and ("\n" in text or "\r" in text):
                raise field_error(key, "cannot contain line breaks (a listing line is one line)")
        return self

    # -- output ----------------------------------------------------------------------------------

    @property
    def name(self) -> str:
        """The mnemonic (``MOVJ``), or ``CMD<type>`` for a type this module does not know."""
        return NAMES.get(self.type, f"CMD{self.type}")

    @property
    def is_motion(self) -> bool:
        return self.name in MOTION

    def wire_dict(self) -> dict[str, Any]:
        """Nested-schema JSON; a motion instruction always carries all four parameter objects."""
        d = super().wire_dict()
        if self.is_motion:
            defaults = {"ParaV": 10 if self.name == "MOVJ" else 100, "ParaACC": 10, "ParaDEC": 10, "ParaPL": 0}
            for key, dv in defaults.items():
                p = dict(d.get(key) or Para(data=dv).wire_dict())
                for k, v in (("data", 0), ("value", 0), ("secondvalue", 0), ("varname", "")):
                    p.setdefault(k, v)
                d[key] = p
            d["ParaV"].setdefault("m_vUnit", 2 if self.name == "MOVJ" else 1)
        return d

    def to_listing(self, lossless: bool = False) -> str:
        """The pendant's text line. ``lossless`` appends `` ;; {json}`` with what the line cannot show."""
        body = _render(self)
        text = ("//" if self.logout else "") + body
        if lossless:
            # What a reader of the bare line gets (parse the body itself: it may contain " ;; ").
            shown = Instruction.model_validate({**_parse(body), "logout": self.logout}, context={"inbound": True}).wire_dict()
            mine = self.wire_dict()
            extra = {k: v for k, v in mine.items() if shown.get(k, _MISSING) != v}
            gone = [k for k in shown if k not in mine]
            if gone:
                extra["$del"] = gone
            if extra or EXTRA_SEP in body:
                # ";" only occurs inside JSON strings; escaping it keeps " ;; " out of the tail.
                tail = json.dumps(extra, separators=(",", ":"), sort_keys=True, ensure_ascii=False)
                text += EXTRA_SEP + tail.replace(";", "\\u003b")
        return text

    @classmethod
    def from_listing(cls, text: str) -> "Instruction":
        """Parse a listing line (as made by :meth:`to_listing`). Raises :class:`ListingError`."""
        line = text.rstrip("\r\n")
        extra: dict | None = None
        if EXTRA_SEP in line:
            head, _, tail = line.rpartition(EXTRA_SEP)
            try:
                parsed_tail = json.loads(tail)
            except ValueError:
                parsed_tail = None  # not ours: " ;; " is part of a note or condition
            if isinstance(parsed_tail, dict):
                line, extra = head, parsed_tail
        line = line.strip()
        logout = line.startswith("//")
        if logout:
            line = line[2:].strip()
        d = _parse(line)
        d["logout"] = logout
        if extra:
            for key in extra.pop("$del", []) or []:
                d.pop(key, None)
            d.update(extra)
        try:
            return cls.model_validate(d, context={"inbound": True})
        except ValidationError as exc:  # a bad number, a tail that does not fit the model
            problem = PayloadError.from_validation_error(exc, "")
            raise ListingError(f"cannot read {line!r}: {str(problem).lstrip(': ')}", ["listing"]) from None
        except Exception as exc:
            raise ListingError(f"cannot read {text!r}: {exc}", ["listing"]) from None

    # -- convenience constructors ---------------------------------------------------------------

    @classmethod
    def move(
        cls,
        kind: str,
        target: str | list[float] | dict,
        speed: float,
        *,
        unit: int | None = None,
        acc: float = 10,
        dec: float = 10,
        pl: float = 0,
        **extra: Any,
    ) -> "Instruction":
        """A motion instruction, strictly validated: ``Instruction.move("MOVL", "P0002", 200)``."""
        kind = kind.upper()
        if kind not in MOTION:
            raise PayloadError(f"Instruction: type: {kind!r} is not a motion instruction ({', '.join(sorted(MOTION))})", ["type"])
        if unit is None:
            unit = 2 if kind == "MOVJ" else 1
        fields: dict[str, Any] = {
            "type": TYPES.get(kind, -1),
            "ParaV": {"data": speed, "m_vUnit": unit},
            "ParaACC": {"data": acc},
            "ParaDEC": {"data": dec},
            "ParaPL": {"data": pl},
            **extra,
        }
        if isinstance(target, str):
            fields["positionId"] = target
        else:
            fields["RobotPos"] = target
        return cls.strict(fields)

    @classmethod
    def make(cls, kind: str, **fields: Any) -> "Instruction":
        """Any instruction by mnemonic, strictly validated: ``Instruction.make("DOUT", port=3, value=1)``."""
        if kind.upper() not in TYPES:
            raise PayloadError(f"Instruction: type: unknown instruction {kind!r}", ["type"])
        return cls.strict({"type": TYPES[kind.upper()], **fields})


_MISSING = object()


# -- rendering -----------------------------------------------------------------------------------------


def _v_text(ins: Instruction) -> str:
    p = ins.ParaV or Para(data=10 if ins.name == "MOVJ" else 100)
    unit = p.m_vUnit if p.m_vUnit is not None else (2 if ins.name == "MOVJ" else 1)
    key = "VJ" if ins.name == "MOVJ" else "V"
    return f"{key}={p.text()}{V_UNITS.get(unit, '%')}"


def _target_text(ins: Instruction) -> str:
    if ins.positionId:
        return ins.positionId
    if ins.RobotPos is not None:
        return "#" + json.dumps(ins.RobotPos.wire_dict(), separators=(",", ":"), sort_keys=True, ensure_ascii=False)
    return "P?"


def _port(prefix: str, port: Any) -> str:
    return f"{prefix}#({fmt_num(port if port is not None else 0)})"


def _value_text(v: Any) -> str:
    return v if isinstance(v, str) else fmt_num(v if v is not None else 0)


def _on(v: Any, default: int = 0) -> str:
    if v is None:
        v = default
    return "ON" if v not in (0, "0") else "OFF"


def _seconds(t: float | None) -> str:
    """Times as the pendant shows them: always with a decimal (``T=1.0``, ``T=0.25``)."""
    text = fmt_num(t or 0)
    return text if ("." in text or "e" in text) else text + ".0"


def _para_text(p: Para | None, default: float) -> str:
    return p.text() if p is not None else fmt_num(default)


def _render(ins: Instruction) -> str:
    name = ins.name
    if name in MOTION:
        return " ".join(
            (
                name,
                _target_text(ins),
                _v_text(ins),
                "PL=" + _para_text(ins.ParaPL, 0),
                "ACC=" + _para_text(ins.ParaACC, 10),
                "DEC=" + _para_text(ins.ParaDEC, 10),
            )
        )
    if name in BARE:
        return name
    if name == "TIMER":
        return f"TIMER T={_seconds(ins.time)}"
    if name in CONDITIONAL:
        return f"{name} {ins.condition or ''}".rstrip()
    if name == "DOUT":
        return f"DOUT {_port('OT', ins.port)} {_on(ins.value)}"
    if name == "PULSEOUT":
        return f"PULSEOUT {_port('OT', ins.port)} T={_seconds(ins.time)}"
    if name == "DIN":
        return f"DIN {ins.varname or ''} {_port('IN', ins.port)}"
    if name == "WAIT":
        return f"WAIT {_port('IN', ins.port)}={_on(ins.value, 1)} T={_seconds(ins.time)}"
    if name == "AOUT":
        return f"AOUT {_port('AO', ins.port)} {_value_text(ins.value)}"
    if name == "AIN":
        return f"AIN {ins.varname or ''} {_port('AI', ins.port)}"
    if name == "SPEED":
        return f"SPEED SP={fmt_num(ins.speed if ins.speed is not None else 100)}"
    if name in ARITH:
        return f"{name} {ins.varname or ''} {_value_text(ins.value)}"
    if name == "LABEL":
        return f"LABEL *{ins.label or ''}"
    if name == "JUMP":
        return f"JUMP *{ins.label or ''}" + (f" IF {ins.condition}" if ins.condition else "")
    if name == "CRAFTLINE":
        return f"CRAFTLINE {fmt_num(ins.line or 0)}"
    if name == "CMDNOTE":
        return f"CMDNOTE {ins.note or ''}".rstrip()
    return name  # CMD<type>


# -- parsing -------------------------------------------------------------------------------------------

_IO_RE = re.compile(r"^(OT|IN|AO|AI)#\((-?[\d.]+)\)$", re.I)


def _io(tok: str, line: str) -> int:
    m = _IO_RE.match(tok)
    if not m:
        raise ListingError(f"expected a port like OT#(5) in {line!r}", ["listing"])
    return int(float(m.group(2)))


def _kv(tokens: list[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for tok in tokens:
        if "=" in tok:
            k, v = tok.split("=", 1)
            out[k.upper()] = v
    return out


def _para(text: str) -> dict:
    t = text.strip()
    if _is_number(t):
        return {"data": _scalar(t)}
    return {"data": 0, "varname": t}


def _need(toks: list[str], n: int, what: str, line: str) -> None:
    if len(toks) < n:
        raise ListingError(f"{what}: {line!r}", ["listing"])


def _parse(line: str) -> dict[str, Any]:
    if not line:
        raise ListingError("empty instruction line", ["listing"])
    head, _, rest = line.partition(" ")
    name = head.upper()
    rest = rest.strip()
    if name.startswith("CMD") and name[3:].isdigit() and name != "CMDNOTE":
        return {"type": int(name[3:])}
    if name not in TYPES:
        raise ListingError(f"unknown instruction {head!r}", ["listing"])
    d: dict[str, Any] = {"type": TYPES[name]}
    toks = rest.split()
    if name in MOTION:
        _need(toks, 1, f"{name} needs a target point", line)
        if toks[0].startswith("#"):
            depth, end = 0, -1
            for i, ch in enumerate(rest):
                if ch == "{":
                    depth += 1
                elif ch == "}":
                    depth -= 1
                    if depth == 0:
                        end = i
                        break
            try:
                d["RobotPos"] = json.loads(rest[1 : end + 1])
            except ValueError as exc:
                raise ListingError(f"bad inline position in {line!r}: {exc}", ["listing"]) from None
            toks = rest[end + 1 :].split()
        else:
            d["positionId"] = toks[0]
            toks = toks[1:]
        kv = _kv(toks)
        v = kv.get("VJ", kv.get("V", "0"))
        unit = 2
        for suffix, code in (("mm/s", 1), ("cm/s", 0), ("%", 2)):
            if v.endswith(suffix):
                v, unit = v[: -len(suffix)], code
                break
        d["ParaV"] = {**_para(v), "m_vUnit": unit}
        d["ParaPL"] = _para(kv.get("PL", "0"))
        d["ParaACC"] = _para(kv.get("ACC", "10"))
        d["ParaDEC"] = _para(kv.get("DEC", "10"))
        return d
    kv = _kv(toks)
    if name == "TIMER":
        d["time"] = _scalar(kv.get("T", "0"))
    elif name in CONDITIONAL:
        d["condition"] = rest
    elif name == "DOUT":
        _need(toks, 2, "DOUT needs a port and ON/OFF", line)
        d["port"] = _io(toks[0], line)
        d["value"] = 1 if toks[1].upper() in ("ON", "1", "HIGH") else 0
    elif name == "PULSEOUT":
        _need(toks, 1, "PULSEOUT needs a port", line)
        d["port"] = _io(toks[0], line)
        d["time"] = _scalar(kv.get("T", "0"))
    elif name in ("DIN", "AIN"):
        _need(toks, 2, f"{name} needs a variable and a port", line)
        d["varname"] = toks[0]
        d["port"] = _io(toks[1], line)
    elif name == "WAIT":
        _need(toks, 1, "WAIT needs a port", line)
        port, _, val = toks[0].partition("=")
        d["port"] = _io(port, line)
        d["value"] = 0 if val.upper() in ("OFF", "0", "LOW") else 1
        d["time"] = _scalar(kv.get("T", "0"))
    elif name == "AOUT":
        _need(toks, 2, "AOUT needs a port and a value", line)
        d["port"] = _io(toks[0], line)
        d["value"] = _scalar(toks[1])
    elif name == "SPEED":
        d["speed"] = _scalar(kv.get("SP", toks[0] if toks else "100"))
    elif name in ARITH:
        _need(toks, 2, f"{name} needs a variable and a value", line)
        d["varname"] = toks[0]
        d["value"] = _scalar(" ".join(toks[1:]))
    elif name == "LABEL":
        d["label"] = rest.lstrip("*")
    elif name == "JUMP":
        label, _, cond = rest.partition(" IF ")
        d["label"] = label.strip().lstrip("*")
        if cond.strip():
            d["condition"] = cond.strip()
    elif name == "CRAFTLINE":
        d["line"] = _scalar(toks[0]) if toks else 0
    elif name == "CMDNOTE":
        d["note"] = rest
    return d


def parse_listing(text: str) -> list[Instruction]:
    """A whole listing (one instruction per line; blank lines and NOP/END skipped)."""
    out = []
    for n, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.upper() in ("NOP", "END"):
            continue
        try:
            out.append(Instruction.from_listing(line))
        except ListingError as exc:
            raise ListingError(f"line {n}: {exc}", exc.fields) from None
    return out


__all__ = [
    "ARITH",
    "BARE",
    "CONDITIONAL",
    "EXTRA_SEP",
    "Instruction",
    "ListingError",
    "MOTION",
    "NAMES",
    "Para",
    "RobotPos",
    "TYPES",
    "V_UNITS",
    "fmt_num",
    "parse_listing",
]
