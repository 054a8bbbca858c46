"""Base class and field types shared by every payload model.

One model class per payload shape, used in both directions:

* ``Model.inbound(data)`` parses what a controller (or a pendant, for the simulator) sent, the
  lenient way: unknown fields are kept (``model_extra``), numeric strings are coerced, known field
  aliases are accepted, and value ranges are *not* enforced (a controller that reports speed 120
  is telling us something, not making a mistake we can fix).
* ``Model(...)`` / ``Model.outbound(**kw)`` builds a payload to send, strictly: unknown fields are
  rejected, value ranges are enforced, and the error names the field. ``wire_dict()`` returns
  exactly the JSON object the controller expects (spec field names, ``None`` fields left out).

The switch between the two is the validation context (``{"inbound": True}``), so nested models
follow their parent's mode without any extra plumbing.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Any, ClassVar

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    ValidationError,
    ValidationInfo,
    model_validator,
)
from pydantic_core import PydanticCustomError

from ..frames import ProtocolError

INBOUND: dict[str, Any] = {"inbound": True}

#: How many external axes a robot may have beyond its 7 own axes (jog axis / pos length bound).
MAX_EXTERNAL_AXES = 6
ROBOT_AXES = 7


def is_inbound(info: ValidationInfo | None) -> bool:
    ctx = info.context if info is not None else None
    return bool(ctx and ctx.get("inbound"))


# Operator-facing wording for pydantic's built-in error types (the rest keep pydantic's text).
_PLAIN = {
    "missing": "required",
    "int_parsing": "must be a whole number",
    "int_from_float": "must be a whole number",
    "int_type": "must be a whole number",
    "float_parsing": "must be a number",
    "float_type": "must be a number",
    "bool_parsing": "must be true or false",
    "bool_type": "must be true or false",
    "string_type": "must be text",
    "list_type": "must be a list",
    "dict_type": "must be an object",
    "model_type": "must be an object",
    "model_attributes_type": "must be an object",
    "finite_number": "must be a finite number",
}


class PayloadError(ProtocolError, ValueError):
    """An outbound payload failed validation. ``fields`` names the offending fields (dotted paths).

    ``str()`` reads like ``speed: must be 1..100 (percent) or 101..103 (inching)``.
    """

    def __init__(self, message: str, fields: list[str] | None = None, problems: list[tuple[str, str]] | None = None):
        super().__init__(message)
        self.fields = fields or []
        #: (field, message) pairs, one per problem.
        self.problems = problems or []

    @classmethod
    def from_validation_error(cls, exc: ValidationError, model: str | None = None) -> "PayloadError":
        problems: list[tuple[str, str]] = []
        for err in exc.errors(include_url=False):
            loc = [str(p) for p in err.get("loc", ())]
            ctx = err.get("ctx") or {}
            if ctx.get("field"):  # model-level checks say which field they are about
                loc.extend(str(ctx["field"]).split("."))
            field = ".".join(loc) or "payload"
            msg = _PLAIN.get(err.get("type", ""), err.get("msg", "invalid"))
            # pydantic prefixes messages of ValueErrors raised in validators; drop the noise.
            for prefix in ("Value error, ", "Assertion failed, "):
                if msg.startswith(prefix):
                    msg = msg[len(prefix) :]
            problems.append((field, msg))
        fields = list(dict.fromkeys(f for f, _ in problems))
        # One line a person reads: the same complaint about 30 list items is said once, with the count.
        shown: list[str] = []
        by_msg: dict[str, list[str]] = {}
        for f, m in problems:
            by_msg.setdefault(m, []).append(f)
        for m, fs in by_msg.items():
            if len(fs) > 3:
                shown.append(f"{fs[0]}, {fs[1]} and {len(fs) - 2} more: {m}")
            else:
                shown.extend(f"{f}: {m}" for f in fs)
        text = "; ".join(shown)
        if model:
            text = f"{model}: {text}"
        return cls(text, fields, problems)


def non_finite_field(data: Any, _path: str = "") -> str | None:
    """The dotted path of the first NaN or infinity in ``data`` (dicts, lists, models), or None.

    Python's json module reads and writes NaN/Infinity, but they are not JSON: a controller drops
    the frame, and a reply carrying one is not JSON either. One check for both directions: the
    pendant's strict outbound validation and the simulator's input check call this.
    """
    if isinstance(data, float):
        return None if math.isfinite(data) else (_path or "payload")
    if isinstance(data, dict):
        for k, v in data.items():
            if isinstance(v, (float, dict, list, tuple, BaseModel)):
                found = non_finite_field(v, f"{_path}.{k}" if _path else str(k))
                if found is not None:
                    return found
    elif isinstance(data, (list, tuple)):
        for i, v in enumerate(data):
            if isinstance(v, (float, dict, list, tuple, BaseModel)):
                found = non_finite_field(v, f"{_path}.{i}" if _path else str(i))
                if found is not None:
                    return found
    elif isinstance(data, BaseModel):
        return non_finite_field({**dict(data), **(data.model_extra or {})}, _path)
    return None


def reject_non_finite(data: Any, model: str | None = None) -> None:
    """Raise :class:`PayloadError` naming the field when ``data`` holds a NaN or infinity."""
    field = non_finite_field(data)
    if field is not None:
        text = f"{field}: must be a finite number (not NaN or infinity)"
        raise PayloadError(f"{model}: {text}" if model else text, [field], [(field, "must be a finite number")])


def field_error(field: str, message: str) -> PydanticCustomError:
    """An error for a model-level check that still names its field (``PayloadError.fields``)."""
    return PydanticCustomError("field_error", message.replace("{", "{{").replace("}", "}}"), {"field": field})


def _check(pred, message: str):
    """An after-validator that enforces ``pred`` on outbound data only."""

    def check(value: Any, info: ValidationInfo) -> Any:
        if value is None or is_inbound(info):
            return value
        if not pred(value):
            raise ValueError(message)
        return value

    return AfterValidator(check)


#: What each Range/OneOf validator allows ({"lo", "hi"} or {"choices"}), so a form can show the rule
#: beside its field without restating it (``protocol.models.fields.describe``).
RULES: dict[AfterValidator, dict[str, Any]] = {}


def Range(lo: float | None = None, hi: float | None = None) -> AfterValidator:  # noqa: N802 - reads like a type
    if lo is not None and hi is not None:
        msg = f"must be {lo}..{hi}"
        check = _check(lambda v: lo <= v <= hi, msg)
    elif lo is not None:
        check = _check(lambda v: v >= lo, f"must be {lo} or more")
    else:
        check = _check(lambda v: v <= hi, f"must be {hi} or less")
    RULES[check] = {"lo": lo, "hi": hi}
    return check


def OneOf(*allowed: Any) -> AfterValidator:  # noqa: N802
    shown = " or ".join(repr(a) if isinstance(a, str) else str(a) for a in allowed)
    check = _check(lambda v: v in allowed, f"must be {shown}")
    RULES[check] = {"choices": tuple(allowed)}
    return check


def Check(pred, message: str) -> AfterValidator:  # noqa: N802
    return _check(pred, message)


_NUM_RE = re.compile(r"^\s*[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?\s*$")


def _lenient_int(value: Any, info: ValidationInfo) -> Any:
    """Inbound: "16" -> 16, 16.0 -> 16, "16.0" -> 16, 1.6 -> 2 (controllers send doubles)."""
    if not is_inbound(info):
        return value
    if isinstance(value, str) and _NUM_RE.match(value):
        value = float(value)
    if isinstance(value, float) and math.isfinite(value):
        return int(round(value))
    return value


def _lenient_float(value: Any, info: ValidationInfo) -> Any:
    if is_inbound(info) and isinstance(value, str) and _NUM_RE.match(value):
        return float(value)
    return value


def _lenient_bool(value: Any, info: ValidationInfo) -> Any:
    """Inbound: 1/0, 1.0, "true"/"1"/"yes" all read as booleans."""
    if not is_inbound(info):
        return value
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return value != 0
    if isinstance(value, str):
        v = value.strip().lower()
        if v in ("1", "true", "yes", "on", "1.0"):
            return True
        if v in ("0", "false", "no", "off", "0.0", ""):
            return False
    return value


def _lenient_str(value: Any, info: ValidationInfo) -> Any:
    if is_inbound(info) and isinstance(value, (int, float)) and not isinstance(value, bool):
        return str(value)
    if is_inbound(info) and value is None:
        return ""
    return value


def _io_level(value: Any, info: ValidationInfo) -> Any:
    """IO levels arrive as 1.0 / -1.0 / "1": normalise to -1, 0, 1 (sign; -1 means no such port)."""
    if not is_inbound(info):
        return value
    value = _lenient_float(value, info)
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (int, float)) and math.isfinite(value):
        return 0 if value == 0 else (1 if value > 0 else -1)
    return value


def _direction(value: Any, info: ValidationInfo) -> Any:
    """Inbound jog direction: gamepad clients send a float in -1..1; only the sign matters."""
    if not is_inbound(info):
        if isinstance(value, bool) or value not in (-1, 1):
            raise ValueError("must be -1 or 1")
        return int(value)
    value = _lenient_float(value, info)
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
        return 0 if value == 0 else (1 if value > 0 else -1)
    return value


Int = Annotated[int, BeforeValidator(_lenient_int)]
Float = Annotated[float, BeforeValidator(_lenient_float)]
Bool = Annotated[bool, BeforeValidator(_lenient_bool)]
Str = Annotated[str, BeforeValidator(_lenient_str)]
IoLevel = Annotated[int, BeforeValidator(_io_level)]
Direction = Annotated[int, BeforeValidator(_direction), OneOf(-1, 1)]

#: Robot number 1..4 (single-robot and multi-robot controllers).
Robot = Annotated[Int, Range(1, 4)]
#: Robot number where 0 means "all robots".
RobotOrAll = Annotated[Int, Range(0, 4)]
#: Coordinate system: 0 joint, 1 Cartesian, 2 tool, 3 user.
Coord = Annotated[Int, Range(0, 3)]
Flag01 = Annotated[Int, OneOf(0, 1)]
FloatList = list[Float]

_NAME_BAD = re.compile(r"[\\/\x00-\x1f*?\"<>|:]")


def _safe_name(v: str) -> bool:
    return bool(v) and len(v) <= 64 and not _NAME_BAD.search(v) and v not in (".", "..")


#: A job (program) or point/variable name going out: non-empty, no path separators or control chars.
JobName = Annotated[Str, Check(_safe_name, "must be a plain name (1-64 characters, no / \\ : * ? \" < > |)")]


class Payload(BaseModel):
    """Base of all payload models (see the module docstring for the two directions)."""

    model_config = ConfigDict(
        extra="allow",
        populate_by_name=True,
        validate_default=False,
        ser_json_inf_nan="constants",
        # Field names mirror the wire names, some of which start with "model"/look odd.
        protected_namespaces=(),
    )

    #: The catalog names this model is the payload of (filled by ``protocol.models`` registration).
    commands: ClassVar[tuple[str, ...]] = ()

    @model_validator(mode="after")
    def _no_unknown_fields_outbound(self, info: ValidationInfo):
        if not is_inbound(info) and self.model_extra:
            name = next(iter(self.model_extra))
            raise PydanticCustomError("unknown_field", "unknown field '{field}'", {"field": name})
        return self

    # -- construction ---------------------------------------------------------------------------

    @classmethod
    def inbound(cls, data: Any):
        """Lenient parse of a received payload. Raises pydantic's ValidationError when it cannot fit."""
        if isinstance(data, cls):
            return data
        if data is None:
            data = {}
        return cls.model_validate(data, context=INBOUND)

    @classmethod
    def outbound(cls, _context: dict[str, Any] | None = None, /, **fields: Any):
        """Strict construction of a payload to send. Raises :class:`PayloadError` naming the field."""
        return cls.strict(fields, _context)

    @classmethod
    def strict(cls, data: Any, context: dict[str, Any] | None = None):
        """Strictly validate ``data`` (a dict or a model instance). Raises :class:`PayloadError`."""
        if isinstance(data, Payload):
            data = data.wire_dict()
        reject_non_finite(data, cls.__name__)  # pydantic's float fields take NaN; the wire does not
        try:
            return cls.model_validate(data, context=context or {})
        except ValidationError as exc:
            raise PayloadError.from_validation_error(exc, cls.__name__) from None

    # -- output ---------------------------------------------------------------------------------

    def wire_dict(self) -> dict[str, Any]:
        """The JSON object to send: wire field names, ``None`` fields left out, extras kept."""
        return self.model_dump(mode="json", by_alias=True, exclude_none=True)
