"""Pydantic v2 payload models for the controller's JSON payloads.

Design: one model class per payload shape, used in both directions.

* Received data: ``parse_payload(code, payload)`` -> ``Model.inbound(payload)``: lenient. Unknown
  fields are kept (``obj.model_extra``), numeric strings are coerced (``"16"`` -> 16), IO levels
  ``1.0``/``-1.0`` become 1/-1, a float jog direction becomes its sign, known spelling variants are
  accepted (``robottype``/``robottypes``, ``jobName``/``jobname``, ``suffixname``/``suffix``,
  ``continueRun``/``conntinueRun``), ranges are not enforced. It never raises: a payload that does
  not fit (or a command without a model) comes back as the raw decoded JSON.
* Data to send: ``Model(...)`` or ``Model.outbound(**fields)``: strict. Unknown fields and out-of-range
  values raise :class:`PayloadError` (a ``ProtocolError``) whose ``fields`` name the culprits and whose
  text reads ``SpeedSet: speed: must be 1..100 (percent) or 101..103 (inching)``. ``obj.wire_dict()``
  is the exact JSON object to put on the wire (``protocol.frames.payload_bytes`` calls it).
  ``dump_outbound(code, dict_or_model)`` validates a payload for a command strictly and returns the
  wire dict (the client calls it before encoding, so nothing invalid is ever sent).

Attribute names are the wire field names (``curToolNum``, ``jobname``...), so the spec reads
directly onto the models. ``MODELS`` maps command code -> model class, built from catalog names.
Instructions (job program lines) live in :mod:`protocol.instructions` and are re-exported here.
"""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from ..catalog import CATALOG
from .base import INBOUND, MAX_EXTERNAL_AXES, ROBOT_AXES, Payload, PayloadError, is_inbound
from .io import *  # noqa: F403
from .io import __all__ as _io_all
from .state import *  # noqa: F403
from .state import __all__ as _state_all

# Registration: catalog name(s) -> model. "A|B" lists alternative spellings of one command's name
# (catalog names were still being settled when this was written; the first one found wins).
_REGISTRY: list[tuple[str, type[Payload]]] = [
    ("HEARTBEAT_RECV", Heartbeat),
    ("HEARTBEAT_SEND", Heartbeat),
    ("SERVO_STATUS_SET", ServoStatusSet),
    ("SERVO_STATUS_INQUIRE", RobotRef),
    ("SERVO_STATUS_RESPOND", ServoStatus),
    ("OPERATION_MODE_SET", OperationMode),
    ("OPERATION_MODE_RESPOND", OperationMode),
    ("TEACHTYPE_SET", TeachType),
    ("TEACHTYPE_RESPOND", TeachType),
    ("COORD_MODE_SET", CoordMode),
    ("COORD_MODE_INQUIRE", RobotRef),
    ("COORD_MODE_RESPOND", CoordMode),
    ("DEADMAN_STATUS_SET", Deadman),
    ("DEADMAN_STATUS_RESPOND", Deadman),
    ("DEADMAN_MODE_SET", DeadmanMode),
    ("DEADMAN_MODE_RESPOND", DeadmanMode),
    ("JOBEXE_MODE_SET", JobExeMode),
    ("REVERSEORDER_RUN", ReverseOrder),
    ("REVERSEORDER_RUN_RESPOND", ReverseOrder),
    ("START_JOB_RUN", StartJob),
    ("STOP_JOB_RUN", StopJob),
    ("SPEED_SET", Speed),
    ("SPEED_INQUIRE", RobotRef),
    ("SPEED_RESPOND", Speed),
    ("CONTROLLER_INIT_FINISH_RESPOND", ControllerInit),
    ("ROBGROUP_STATE_INQUIRE", RobGroupStateQuery),
    ("CURRENTROWRUN_SET", CurrentRowRun),
    ("CURRENTROWRUN_INQUIRE", RobotRef),
    ("CURRENTROWRUN_RESPOND", CurrentRowRun),
    ("SEVERO_ERROR", ControllerMessage),
    ("ROBOT_ERROR", ControllerMessage),
    ("CONTROLLER_ERROR", ControllerMessage),
    ("MEMORY_ERROR", ControllerMessage),
    ("WARING_TYPE", ControllerMessage),
    ("INFO_TYPE", ControllerMessage),
    ("CYCLE_INDEX_SET", CycleIndexSet),
    ("CYCLE_COUNT_INQUIRE", RobotRef),
    ("CYCLE_COUNT_RESPOND", CycleCount),
    ("RUNNING_TIME_INQUIRE", RobotRef),
    ("RUNNING_TIME_RESPOND", RunningTime),
    ("VERSIONNUM_INQUIRE", Version),
    ("VERSIONNUM_RESPOND", Version),
    ("INSTRUCTION_COMPLETION", JobLine),
    ("CRAFT_JUMP_LINE_NUM", CraftJumpLine),
    ("INSTRUCTION_SHOW_RESPOND", JobLine),
    ("PROGRAMRUN_STATUS_INQUIRE", RobotRef),
    ("PROGRAMRUN_STATUS_RESPOND", ProgramRunStatus),
    ("CURRENTPOS_INQUIRE", CurrentPosQuery),
    ("CURRENTPOS_RESPOND", CurrentPos),
    ("CURRENTVEL_INQUIRE", RobotRef),
    ("CURRENTVEL_RESPOND", MotorVelocity),
    ("CURRENTTORQ_INQUIRE|CURRENTTORQ_INQUIR", RobotRef),
    ("CURRENTTORQ_RESPOND|CURRENTTORQ_RESPON", MotorTorque),
    ("CURRENTTRACKINGERROR_INQUIRE", RobotRef),
    ("CURRENTTRACKINGERROR_RESPOND", TrackingError),
    ("MOTOR_LOAD_RATE_INQUIRE|MOTOR_LOAD_", RobotRef),
    ("MOTOR_LOAD_RATE_RESPOND|MOTOR_LOAD__2A0B", MotorLoad),
    ("MESSAGE_PROMPT", MessagePrompt),
    ("ERROR_CODE", ControllerMessage),
    ("WARING_CODE|WARNING_CODE", ControllerMessage),
    ("INFO_CODE", ControllerMessage),
    ("JOG_OPERATION_MOVE", JogStart),
    ("JOG_OPERATION_STOP", JogStop),
    ("FAULT_RESET", FaultReset),
    ("FAULT_RESET_RESPOND|FAULT_RESET_RESULT|FAULT_RESET_RESPONSE", FaultResetResult),
    ("ROBOT_SWITCH", RobotSwitch),
    ("ROBOT_RESPOND", RobotSwitch),
    ("ROBOT_TYPE_RESPOND", RobotType),
    ("ROBOT_SUM_RESPOND", RobotSum),
    ("CONTROL_CYCLE_SET", ControlCycle),
    ("CONTROL_CYCLE_RESPOND", ControlCycle),
    ("CONTROLLER_LIMIT_RESPOND", ControllerLimits),
    # IO
    ("GPIO_DOUT_SET", DoutSet),
    ("GPIO_DOUT_RESPOND", IoStatus),
    ("GPIO_DIN_RESPOND", IoStatus),
    ("ANALOG_OUT_SET", AoutSet),
    ("ANALOG_OUT_RESPOND", AnalogValues),
    ("ANALOG_IN_RESPOND", AnalogValues),
    ("DIN_ANNOTATION_NAME_SET", IoNames),
    ("DIN_ANNOTATION_NAME_RESPOND", IoNames),
    ("DOUT_ANNOTATION_NAME_SET", IoNames),
    ("DOUT_ANNOTATION_NAME_RESPOND", IoNames),
    ("AIN_ANNOTATION_NAME_SET", IoNames),
    ("AIN_ANNOTATION_NAME_RESPOND", IoNames),
    ("AOUT_ANNOTATION_NAME_SET", IoNames),
    ("AOUT_ANNOTATION_NAME_RESPOND", IoNames),
]

MODELS: dict[int, type[Payload]] = {}
#: Registry entries whose catalog name was not found (kept visible so a test can flag them).
UNRESOLVED: list[str] = []


def _build() -> None:
    for names, cls in _REGISTRY:
        for name in names.split("|"):
            cmd = CATALOG.by_name(name)
            if cmd is not None:
                MODELS[cmd.code] = cls
                break
        else:
            UNRESOLVED.append(names)


_build()


def model_for(command: int | str) -> type[Payload] | None:
    """The payload model of a command (code or catalog name), or None."""
    cmd = CATALOG.find(command)
    code = cmd.code if cmd is not None else command if isinstance(command, int) else None
    return MODELS.get(code) if code is not None else None


def parse_payload(command: int | str, payload: Any) -> Any:
    """Received payload -> lenient model instance, or the raw value when there is no model or it
    does not fit. Never raises."""
    try:
        cls = model_for(command)
        if cls is None or not isinstance(payload, dict):
            return payload
        return cls.inbound(payload)
    except (ValidationError, PayloadError, ValueError, TypeError):
        return payload
    except Exception:  # pragma: no cover - inbound parsing must never break the receive path
        return payload


def dump_outbound(command: int | str, payload: Any, *, context: dict[str, Any] | None = None) -> Any:
    """Validate ``payload`` (a dict or a model) strictly for ``command`` and return the wire dict.

    Raises :class:`PayloadError` naming the field. Without a model, a model instance is dumped with
    its own ``wire_dict()`` and anything else is returned unchanged.
    """
    cls = model_for(command)
    if cls is None:
        if isinstance(payload, Payload):
            return payload.wire_dict()
        return payload
    if payload is None:
        payload = {}
    if isinstance(payload, Payload) and not isinstance(payload, cls):
        raise PayloadError(
            f"{type(payload).__name__} is not the payload of {CATALOG.name(cls_code(command))} (expects {cls.__name__})",
            ["payload"],
        )
    if not isinstance(payload, (dict, Payload)):
        raise PayloadError(f"{cls.__name__}: payload must be a JSON object, not {type(payload).__name__}", ["payload"])
    return cls.strict(payload, context).wire_dict()


def cls_code(command: int | str) -> int:
    return CATALOG.code(command)


__all__ = [
    "MODELS",
    "UNRESOLVED",
    "INBOUND",
    "MAX_EXTERNAL_AXES",
    "ROBOT_AXES",
    "Payload",
    "PayloadError",
    "dump_outbound",
    "is_inbound",
    "model_for",
    "parse_payload",
    *_state_all,
    *_io_all,
]
