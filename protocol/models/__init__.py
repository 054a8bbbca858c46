"""Pydantic v2 payload models for the controller's JSON payloads.

Design: one model class per payload shape, used in both directions.

* Received data: ``parse_payload(code, payload)`` -> ``Model.inbound(payload)``: lenient. Unknown
  fields are kept (``obj.model_extra``), numeric strings are coerced (``"16"`` -> 16), IO levels
  ``1.0``/``-1.0`` become 1/-1, a float jog direction becomes its sign, known spelling variants are
  accepted (``robottype``/``robottypes``, ``jobName``/``jobname``, ``suffixname``/``suffix``,
  ``continueRun``/``conntinueRun``), ranges are not enforced. It never raises: a payload that does
  not fit (or a command without a model) comes back as the raw decoded JSON.
* Data to send: ``Model.outbound(**fields)`` / ``Model.strict(dict)``: strict. Unknown fields and
  out-of-range values raise :class:`PayloadError` (a ``ProtocolError``) whose ``fields`` name the
  culprits (dotted for nested ones: ``cmd.port``) and whose text reads
  ``Speed: speed: must be 1..100 (percent) or 101..103 (inching)``. Plain ``Model(...)`` and
  ``Model.model_validate(d)`` are just as strict but raise pydantic's ``ValidationError``
  (``PayloadError.from_validation_error(exc)`` converts). ``obj.wire_dict()`` is the exact JSON object
  to put on the wire (``protocol.frames.payload_bytes`` calls it). ``dump_outbound(code, dict_or_model)``
  validates a payload for a command strictly and returns the wire dict (the client calls it before
  encoding, so nothing invalid is ever sent; NaN and infinity are refused for every command, with or
  without a model: ``non_finite_field(data)`` / ``reject_non_finite(data)``). A controller simulator that wants to refuse a bad
  request validates what it received with ``Model.strict(payload)``.

Attribute names are the wire field names (``curToolNum``, ``jobname``...), so the spec reads
directly onto the models. ``MODELS`` maps command code -> model class, built from catalog names.
Instructions (job program lines) live in :mod:`protocol.instructions` and are re-exported here.
"""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from ..catalog import CATALOG
from .base import (
    INBOUND, MAX_EXTERNAL_AXES, ROBOT_AXES, Payload, PayloadError, is_inbound, non_finite_field, reject_non_finite,
)
from .coordinates import *  # noqa: F403
from .coordinates import __all__ as _coordinates_all
from .files import *  # noqa: F403
from .files import __all__ as _files_all
from .instructions import *  # noqa: F403
from .instructions import __all__ as _instructions_all
from .io import *  # noqa: F403
from .io import __all__ as _io_all
from .jobs import *  # noqa: F403
from .jobs import __all__ as _jobs_all
from .motion import *  # noqa: F403
from .motion import __all__ as _motion_all
from .state import *  # noqa: F403
from .state import __all__ as _state_all
from .variables import *  # noqa: F403
from .variables import __all__ as _variables_all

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
    ("JOG_JOINTPARAMETER_SET", JogJointParameter),
    ("JOG_JOINTPARAMETER_INQUIRE", JogJointQuery),
    ("JOG_JOINTPARAMETER_RESPOND", JogJointParameter),
    ("JOG_RECTPARAMETER_SET", JogRectParameter),
    ("JOG_RECTPARAMETER_RESPOND", JogRectParameter),
    ("JOG_SENSITIVITY_SET", JogSensitivity),
    ("JOG_SENSITIVITY_RESPOND", JogSensitivity),
    ("DHPARAMETER_SET", DhParameter),
    ("INTERPOLATION_MODE_SET", InterpolationMode),
    ("INTERPOLATION_MODE_RESPOND", InterpolationMode),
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
    ("IO_TYPE_SET", IoTypeSet),
    ("IO_TYPE_RESPOND", IoType),
    ("IO_CONTROL_OUTPUT_SET", IoStatusOutputs),
    ("IO_CONTROL_OUTPUT_RESPOND", IoStatusOutputs),
    ("IO_CONTROL_IORESET_SET", IoReset),
    ("IO_CONTROL_IORESET_INQUIRE", IoResetQuery),
    ("IO_CONTROL_IORESET_RESPOND", IoReset),
    ("IO_SAFE_CHECK_SET", IoSafeCheck),
    ("IO_SAFE_CHECK_INQUIRE", RobotRef),
    ("IO_SAFE_CHECK_RESPOND", IoSafeCheck),
    ("IN_TRIGGER_MSG_SET", IoTriggerMessages),
    ("DIN_TRIGGER_MSG_RESPOND", IoTriggerMessages),
    ("DOUT_TRIGGER_MSG_SET", IoTriggerMessages),
    ("DOUT_TRIGGER_MSG_RESPOND", IoTriggerMessages),
    # tool and user frames
    ("TOOLCALIBRATION_SET", ToolQuery),
    ("TOOLCALIBRATION_INQUIRE", ToolCalibrationPointQuery),
    ("TOOLCALIBRATION_RESPOND", ToolCalibrationPoint),
    ("TOOLCALIBRATION_RESULT", CalibrationResult),
    ("TOOL_CALIBRATION_MARK_INQUIRE", ToolQuery),
    ("TOOL_CALIBRATION_MARK_RESPOND", ToolCalibrationMarks),
    ("TOOL_CALIBRATION_MARK_CLEAR", ToolCalibrationMarkClear),
    ("TOOLPARAMETER_SET", ToolParameter),
    ("TOOLPARAMETER_INQUIRE", ToolQuery),
    ("TOOLPARAMETER_RESPOND", ToolParameter),
    ("TOOLNUMBER_SWITCH", ToolNumber),
    ("TOOLNUMBER_INQUIRE", RobotRef),
    ("TOOLNUMBER_RESPOND", ToolNumber),
    ("TOOL_CALIBRATION_POINTS_POS_INQUIRE", ToolCalibrationPointQuery),
    ("TOOL_CALIBRATION_POINTS_POS_RESPOND", ToolCalibrationPoint),
    ("USERCALIBRATION_CALC", UserCalibrationCalc),
    ("USERCALIBRATION_RESULT", UserCalibrationResult),
    ("USERCALIBRATION_RECORD", UserCalibrationRecordQuery),
    ("USERCALIBRATION_RECORD_RESPOND", UserCalibrationRecord),
    ("USERPARAMETER_SET", UserParameter),
    ("USERPOSDATA_INQUIRE", UserPosDataQuery),
    ("USERPOSDATA_RESPOND", UserPosData),
    ("USERCOORDINATE_SWITCH", UserNumberSwitch),
    ("USERCOORDINATE_INQUIRE", RobotRef),
    ("USERCOORDINATE_RESPOND", UserNumber),
    ("USERANNOTATION_SET", UserAnnotation),
    ("USERANNOTATION_INQUIRE", UserQuery),
    ("USERANNOTATION_RESPOND", UserAnnotation),
    # global and local positions / variables
    ("GLOBAL_ALLPOSITION_INQUIRE", GlobalAllPositionsQuery),
    ("GLOBAL_ALLPOSITION_RESPOUND|GLOBAL_ALLPOSITION_RESPOND", GlobalAllPositions),
    ("GLOBAL_POSITION_SET", GlobalPositionSet),
    ("GLOBAL_POSITION_INQUIRE", GlobalPositionQuery),
    ("GLOBAL_POSITION_RESPOUND|GLOBAL_POSITION_RESPOND", GlobalPosition),
    ("GLOBAL_VARIANT_SET", GlobalVariantSet),
    ("GLOBAL_VARIANT_INQUIRE", GlobalVariantTypeQuery),
    ("GLOBAL_VARIANT_RESPOND", GlobalVariantList),
    ("GLOBAL_VARIANT_INQUIRE_560B|GLOBAL_ONE_VARIANT_INQUIRE", GlobalVariantQuery),
    ("GLOBAL_VARIANT_RESPOUND|GLOBAL_ONE_VARIANT_RESPOND", GlobalVariant),
    ("LOCAL_POS_P_VAR_INQUIRE", LocalPosQuery),
    ("LOCAL_POS_P_VAR_RESPOND", LocalPos),
    ("LOCAL_POS_E_VAR_INQUIRE", LocalPosQuery),
    ("LOCAL_POS_E_VAR_RESPOND", LocalPos),
    ("LOCAL_POS_VALUE_VAR_INQUIRE", LocalValueQuery),
    ("LOCAL_POS_VALUE_VAR_RESPOND", LocalValue),
    # moves
    ("ROBOTMOVEJOINT", MoveJoint),
    ("ROBOTMOVELINEAR", MoveLinear),
    ("ROBOTMOVECIRULAR|ROBOTMOVECIRCULAR", MoveCircular),
    ("ROBOTMOVESPLINE", MoveSpline),
    ("FILE_INSTRUCTION", RobotInstruction),
    ("GO_HOME", GoHome),
    ("GO_POSITION", RobotInstruction),
    ("GO_SYNCPOSITION", RobotInstruction),
    ("GO_JOB_POSITION", GoJobPosition),
    ("GO_USER_CALIBRATION_POSITION", GoUserCalibrationPosition),
    ("GO_RESET_POSITION", RobotRef),
    # job files and edits
    ("JOBFILE_SUM_RESPOND", JobFileSum),
    ("JOBFILE_LIST_RESPOND", JobFileList),
    ("JOBFILE_DELETE", JobFileDelete),
    ("JOBFILE_RENAME", JobFileRename),
    ("JOBFILE_CREATE", JobFileCreate),
    ("JOBFILE_OPEN", JobFileOpen),
    ("JOBFILE_COPY", JobFileCopy),
    ("JOBFILE_EMPTY", RobotRef),
    ("JOBFILE_MAINJOB_SET", MainJob),
    ("JOBFILE_MAINJOB_INQUIRE|JOBFILE_MAINJOB_", RobotRef),
    ("JOBFILE_MAINJOB_RESPOND", MainJob),
    ("JOB_INSERT_INSTR", InsertInstruction),
    ("JOB_MODIFY_INSTR", ModifyInstruction),
    ("JOB_ERASE_INSTR", EraseInstruction),
    ("JOB_INSERT_POS", PositionEdit),
    ("JOB_MODIFY_POS", PositionEdit),
    ("JOB_MODIFY_VALUEVAR", ModifyValueVar),
    # file transfer and file lists
    ("REQUEST_UPLOAD_FILE", UploadRequest),
    ("REQUEST_UPLOAD_RESPOND", TransferAnswer),
    ("REQUEST_DOWNLOAD_FILE", DownloadRequest),
    ("REQUEST_DOWNLOAD_RESPOND", DownloadAnswer),
    ("UPLOAD_FINISH|SEND_FILE_FINISH|UPLOAD_FILE_FINISH", TransferFinish),
    ("DOWNLOAD_FINISH|RECEIVE_FILE_FINISH|DOWNLOAD_FILE_FINISH", TransferFinish),
    ("SEND_INTERRUPT", Empty),
    ("CONFIG_FILE_INQUIRY", ConfigFileQuery),
    ("CONFIG_FILE_RESPOND", ConfigFileList),
    ("LOGFILE_LIST_INQUIRE", LogFileQuery),
    ("LOGFILE_LIST_RESPOND", LogFileList),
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
                cls.commands = cls.__dict__.get("commands", ()) + (cmd.name,)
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
            payload = payload.wire_dict()
        reject_non_finite(payload)  # no model, but NaN/Infinity are still not JSON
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
    "non_finite_field",
    "parse_payload",
    "reject_non_finite",
    *_state_all,
    *_io_all,
    *_coordinates_all,
    *_files_all,
    *_instructions_all,
    *_jobs_all,
    *_motion_all,
    *_variables_all,
]
