"""Payload models: lenient inbound parsing, strict outbound validation, wire names, MODELS."""

from __future__ import annotations

import json

import pytest
from pydantic import ValidationError

from protocol.catalog import CATALOG
from protocol.frames import FrameDecoder, encode_frame
from protocol.models import (
    MODELS,
    UNRESOLVED,
    ControllerLimits,
    ControllerMessage,
    CoordMode,
    CurrentPos,
    Deadman,
    DoutSet,
    Heartbeat,
    IoNames,
    IoStatus,
    JogStart,
    JogStop,
    JobLine,
    MessagePrompt,
    OperationMode,
    Payload,
    PayloadError,
    ProgramRunStatus,
    RobotSwitch,
    ServoStatus,
    ServoStatusSet,
    Speed,
    StartJob,
    dump_outbound,
    model_for,
    parse_payload,
)


def roundtrip(code: int, obj: Payload):
    """Encode a model into a frame, decode the frame, parse it back."""
    frames = FrameDecoder().feed(encode_frame(code, obj))
    assert len(frames) == 1
    return parse_payload(frames[0].command, frames[0].json())


# -- registry ------------------------------------------------------------------------------------


def test_every_registered_name_is_in_the_catalog():
    assert UNRESOLVED == [] or all("FAULT_RESET" in u for u in UNRESOLVED), UNRESOLVED


def test_models_keyed_by_catalog_codes():
    assert MODELS[CATALOG.code("SERVO_STATUS_SET")] is ServoStatusSet
    assert MODELS[CATALOG.code("SERVO_STATUS_RESPOND")] is ServoStatus
    assert MODELS[CATALOG.code("JOG_OPERATION_MOVE")] is JogStart
    assert model_for("SPEED_SET") is Speed
    assert model_for("NOT_A_COMMAND") is None
    for code, cls in MODELS.items():
        assert CATALOG.get(code) is not None
        assert issubclass(cls, Payload)


# -- round trips ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name,obj",
    [
        ("HEARTBEAT_RECV", Heartbeat(time=1734000000123)),
        ("SERVO_STATUS_SET", ServoStatusSet(robot=2, status=1)),
        ("SERVO_STATUS_RESPOND", ServoStatus(mode=0, robot=1, status=3)),
        ("OPERATION_MODE_SET", OperationMode(mode=2)),
        ("COORD_MODE_SET", CoordMode(robot=1, coord=3)),
        ("DEADMAN_STATUS_SET", Deadman(deadman=1)),
        ("SPEED_SET", Speed(robot=1, speed=102)),
        ("JOG_OPERATION_MOVE", JogStart(axis=8, direction=-1)),
        ("JOG_OPERATION_STOP", JogStop(axis=3)),
        ("ROBOT_SWITCH", RobotSwitch(mode=1, robot=4)),
        ("CURRENTPOS_RESPOND", CurrentPos(robot=1, coord=1, pos=[1.5, 2, 3, 4, 5, 6, 7], configuration=1)),
        ("GPIO_DOUT_SET", DoutSet(port=5, status=1)),
        ("GPIO_DOUT_RESPOND", IoStatus(status=[0, 1, -1])),
        ("MESSAGE_PROMPT", MessagePrompt(kind=2, text="伺服未连接")),
        ("PROGRAMRUN_STATUS_RESPOND", ProgramRunStatus(robot=1, status=2)),
        ("INSTRUCTION_COMPLETION", JobLine(robot=1, jobname="Q1", num=3)),
        ("START_JOB_RUN", StartJob(robot=1, jobname="Q1", line=1, continueRun=0)),
    ],
)
def test_roundtrip_through_frames(name, obj):
    back = roundtrip(CATALOG.code(name), obj)
    assert type(back) is type(obj)
    assert back.wire_dict() == obj.wire_dict()


def test_command_without_model_roundtrips_as_plain_json():
    # A command word the catalog knows but no model covers (welding, say) stays plain JSON.
    code = next(c.code for c in CATALOG if c.code not in MODELS)
    payload = {"anything": [1, 2.5, "x"], "nested": {"a": None}}
    frames = FrameDecoder().feed(encode_frame(code, payload))
    assert frames[0].json() == payload
    assert parse_payload(code, frames[0].json()) == payload
    assert dump_outbound(code, payload) == payload


# -- lenient inbound -----------------------------------------------------------------------------


def test_numeric_strings_coerced_and_extras_kept():
    s = parse_payload(CATALOG.code("SPEED_RESPOND"), {"robot": "1", "speed": "16", "future": 3})
    assert isinstance(s, Speed)
    assert (s.robot, s.speed) == (1, 16)
    assert s.model_extra == {"future": 3}


def test_io_floats_normalised():
    io = parse_payload("GPIO_DIN_RESPOND", {"status": [1.0, -1.0, 0.0, "1", 0.9999999]})
    assert io.status == [1, -1, 0, 1, 1]
    assert io.level(1) == 1 and io.level(2) is None and io.level(99) is None


def test_jog_direction_float_becomes_sign():
    j = parse_payload("JOG_OPERATION_MOVE", {"axis": 3.0, "direction": -0.35})
    assert (j.axis, j.direction) == (3, -1)
    assert parse_payload("JOG_OPERATION_MOVE", {"axis": 1, "direction": 0.8}).direction == 1


def test_known_aliases_accepted():
    lim = parse_payload("CONTROLLER_LIMIT_RESPOND", {"robotsum": 2, "robottypes": {"R_SCARA": True}, "craft": {"weld": 1}})
    assert isinstance(lim, ControllerLimits)
    assert lim.robottype == {"R_SCARA": True}
    assert lim.craft_enabled("weld") and not lim.craft_enabled("spray")
    job = parse_payload("START_JOB_RUN", {"robot": 1, "jobName": "Q1", "conntinueRun": 1})
    assert (job.jobname, job.continueRun) == ("Q1", 1)
    # ...and emits the spec's spelling.
    assert job.wire_dict() == {"robot": 1, "jobname": "Q1", "line": 1, "continueRun": 1}


def test_inbound_does_not_enforce_ranges():
    # A controller reporting something odd is information, not an error to reject.
    s = parse_payload("SPEED_RESPOND", {"robot": 1, "speed": 150})
    assert isinstance(s, Speed) and s.speed == 150


def test_inbound_that_does_not_fit_returns_raw():
    raw = {"robot": 1, "speed": "fast"}
    assert parse_payload("SPEED_RESPOND", raw) is raw
    assert parse_payload("SPEED_RESPOND", "not a dict") == "not a dict"
    assert parse_payload("SPEED_RESPOND", None) is None
    assert parse_payload(0xFFFF, {"a": 1}) == {"a": 1}


def test_controller_message_text():
    m = parse_payload("ERROR_CODE", {"code": 1001, "data": "伺服报警", "kind": 2, "robot": 1})
    assert isinstance(m, ControllerMessage)
    assert m.text == "伺服报警" and m.code == 1001


# -- strict outbound -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name,payload,field",
    [
        ("SERVO_STATUS_SET", {"robot": 1, "status": 3}, "status"),
        ("SERVO_STATUS_SET", {"robot": 1, "status": 2}, "status"),
        ("SPEED_SET", {"robot": 1, "speed": 0}, "speed"),
        ("SPEED_SET", {"robot": 1, "speed": 104}, "speed"),
        ("SPEED_SET", {"robot": 5, "speed": 50}, "robot"),
        ("SPEED_SET", {"robot": 1, "speed": 50, "sped": 1}, "sped"),
        ("JOG_OPERATION_MOVE", {"axis": 0, "direction": 1}, "axis"),
        ("JOG_OPERATION_MOVE", {"axis": 3, "direction": 0}, "direction"),
        ("JOG_OPERATION_MOVE", {"axis": 3, "direction": 0.5}, "direction"),
        ("JOG_OPERATION_MOVE", {"axis": 3}, "direction"),
        ("COORD_MODE_SET", {"robot": 1, "coord": 4}, "coord"),
        ("OPERATION_MODE_SET", {"mode": 3}, "mode"),
        ("GPIO_DOUT_SET", {"port": 0, "status": 1}, "port"),
        ("GPIO_DOUT_SET", {"port": 1, "status": 2}, "status"),
        ("START_JOB_RUN", {"robot": 1, "jobname": "../etc/passwd"}, "jobname"),
    ],
)
def test_outbound_rejections_name_the_field(name, payload, field):
    with pytest.raises(PayloadError) as info:
        dump_outbound(name, payload)
    assert field in info.value.fields
    assert f"{field}:" in str(info.value)


def test_speed_error_text_reads_well():
    with pytest.raises(PayloadError, match=r"speed: must be 1\.\.100 \(percent\) or 101\.\.103"):
        Speed.outbound(robot=1, speed=0)


def test_direct_construction_is_strict_too():
    with pytest.raises(ValidationError):
        ServoStatusSet(robot=1, status=3)
    with pytest.raises(ValidationError):
        JogStart(axis=1, direction=1, extra=1)


def test_jog_axis_bound_by_external_axis_count():
    assert JogStart.outbound({"external_axes": 2}, axis=9, direction=1).axis == 9
    with pytest.raises(PayloadError, match="axis"):
        JogStart.outbound({"external_axes": 1}, axis=9, direction=1)
    with pytest.raises(PayloadError, match="axis"):
        dump_outbound("JOG_OPERATION_MOVE", {"axis": 9, "direction": 1}, context={"external_axes": 0})


def test_jog_stop_all_axes_is_empty_object():
    assert JogStop().wire_dict() == {}
    assert dump_outbound("JOG_OPERATION_STOP", {}) == {}
    assert dump_outbound("JOG_OPERATION_STOP", None) == {}


def test_dump_outbound_accepts_models_and_revalidates_inbound_ones():
    assert dump_outbound("SPEED_SET", Speed(robot=1, speed=5)) == {"robot": 1, "speed": 5}
    lenient = Speed.inbound({"robot": 1, "speed": 500})
    with pytest.raises(PayloadError, match="speed"):
        dump_outbound("SPEED_SET", lenient)
    with pytest.raises(PayloadError, match="payload"):
        dump_outbound("SPEED_SET", Deadman(deadman=1))
    with pytest.raises(PayloadError):
        dump_outbound("SPEED_SET", [1, 2])


def test_wire_json_is_compact_and_exact():
    frame = FrameDecoder().feed(encode_frame(CATALOG.code("SERVO_STATUS_SET"), ServoStatusSet(robot=1, status=0)))[0]
    assert frame.data == b'{"robot":1,"status":0}'
    assert json.loads(frame.data) == {"robot": 1, "status": 0}


def test_io_names_set_payload_padded_to_32():
    names = IoNames.with_name([], 3, "clamp closed")
    assert len(names.name) == 32 and names.get(3) == "clamp closed" and names.get(1) == ""
