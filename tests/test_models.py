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
    assert UNRESOLVED == [], f"registry names missing from the catalog: {UNRESOLVED}"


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


def test_many_items_with_one_complaint_make_one_short_line():
    # Regression: 30 over-long IO names gave a 2000-character error line, one clause per item
    with pytest.raises(PayloadError) as info:
        dump_outbound("DIN_ANNOTATION_NAME_SET", {"name": ["x" * 100] * 30})
    text = str(info.value)
    assert "name.0, name.1 and 28 more: " in text and len(text) < 120
    assert len(info.value.fields) == 30 and len(info.value.problems) == 30  # the detail stays available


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


# -- instructions --------------------------------------------------------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from protocol.instructions import NAMES, TYPES, Instruction, ListingError, parse_listing  # noqa: E402

# One canonical listing line per supported instruction type.
LISTING_LINES = {
    "NOP": "NOP",
    "MOVJ": "MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10",
    "MOVL": "MOVL P0002 V=200mm/s PL=0 ACC=20 DEC=20",
    "MOVC": "MOVC GP0015 V=50cm/s PL=3 ACC=30 DEC=40",
    "MOVCA": "MOVCA P0003 V=100mm/s PL=1 ACC=10 DEC=10",
    "IMOV": 'IMOV #{"ctype":1,"data":[10.0,0.0,-5.5,0.0,0.0,0.0]} V=20mm/s PL=0 ACC=10 DEC=10',
    "MOVS": "MOVS E0001 V=I001mm/s PL=D002 ACC=GI003 DEC=10",
    "TIMER": "TIMER T=1.0",
    "IF": "IF I001>=3 AND IN#(2)==ON",
    "ELSE": "ELSE",
    "ELSEIF": "ELSEIF D001<0.5",
    "ENDIF": "ENDIF",
    "WHILE": "WHILE B001==1",
    "ENDWHILE": "ENDWHILE",
    "DOUT": "DOUT OT#(3) ON",
    "DIN": "DIN B001 IN#(7)",
    "WAIT": "WAIT IN#(4)=OFF T=2.5",
    "AOUT": "AOUT AO#(1) 2.75",
    "AIN": "AIN D003 AI#(2)",
    "PULSEOUT": "PULSEOUT OT#(5) T=0.25",
    "SPEED": "SPEED SP=50",
    "SET": "SET I001 I002",
    "ADD": "ADD I001 1",
    "SUB": "SUB D001 0.5",
    "MUL": "MUL GD002 -2",
    "DIV": "DIV D001 3",
    "MOD": "MOD I004 2",
    "LABEL": "LABEL *L1",
    "JUMP": "JUMP *L1 IF I001<10",
    "UNTIL": "UNTIL IN#(1)==ON",
    "ENDUNTIL": "ENDUNTIL",
    "ARCON": "ARCON",
    "ARCOF": "ARCOF",
    "CRAFTLINE": "CRAFTLINE 12",
    "CMDNOTE": "CMDNOTE pick the part; then place it",
    "END": "END",
}


def test_listing_table_covers_every_type():
    assert set(LISTING_LINES) == set(TYPES)


@pytest.mark.parametrize("name,line", sorted(LISTING_LINES.items()))
def test_listing_roundtrip_every_type(name, line):
    ins = Instruction.from_listing(line)
    assert ins.name == name and ins.type == TYPES[name]
    assert ins.to_listing() == line
    # The JSON round-trips too: listing -> model -> wire JSON -> model -> same listing.
    again = Instruction.inbound(json.loads(json.dumps(ins.wire_dict())))
    assert again.wire_dict() == ins.wire_dict()
    assert again.to_listing() == line
    # Commented out ("logout") is the // prefix.
    off = Instruction.from_listing("//" + line)
    assert off.logout and off.to_listing() == "//" + line
    assert off.wire_dict() == {**ins.wire_dict(), "logout": True}


def test_listing_examples_from_the_notes():
    ins = Instruction.move("MOVJ", "P0001", 10, acc=10, dec=10, pl=0)
    assert ins.to_listing() == "MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10"
    ins = Instruction.move("MOVL", "P0002", 200, acc=20, dec=20)
    assert ins.to_listing() == "MOVL P0002 V=200mm/s PL=0 ACC=20 DEC=20"
    assert Instruction.make("TIMER", time=1).to_listing() == "TIMER T=1.0"
    assert Instruction.make("DOUT", port=3, value=1).to_listing() == "DOUT OT#(3) ON"


def test_nested_schema_fields():
    ins = Instruction.from_listing("MOVL P0002 V=I001mm/s PL=0 ACC=20 DEC=20")
    w = ins.wire_dict()
    assert w["type"] == 2 and w["positionId"] == "P0002" and w["logout"] is False
    assert w["ParaV"] == {"data": 0.0, "value": 0.0, "secondvalue": 0.0, "varname": "I001", "m_vUnit": 1}
    assert w["ParaACC"]["data"] == 20 and w["ParaPL"]["varname"] == ""


def test_flat_schema_read_and_nested_emitted():
    flat = {"type": 2, "velocity": 200, "vUnit": 1, "acc": 20, "dec": "20", "pl": 0, "pos": "P0002", "logout": 0}
    ins = Instruction.inbound(flat)
    assert ins.to_listing() == "MOVL P0002 V=200mm/s PL=0 ACC=20 DEC=20"
    w = ins.wire_dict()
    assert "velocity" not in w and "vUnit" not in w
    assert w["ParaV"]["data"] == 200 and w["ParaV"]["m_vUnit"] == 1 and w["ParaDEC"]["data"] == 20
    # A flat velocity naming a variable, and an inline position given as a plain list.
    ins = Instruction.inbound({"type": "MOVJ", "velocity": "I003", "pos": [0, 0, 90, 0, -90, 0]})
    assert ins.ParaV.varname == "I003" and ins.RobotPos.data == [0, 0, 90, 0, -90, 0]


def test_bare_parameter_values_read_as_objects():
    ins = Instruction.inbound({"type": 2, "positionId": "P0001", "ParaV": 250, "ParaACC": "30", "ParaPL": "I002"})
    assert ins.to_listing() == "MOVL P0001 V=250mm/s PL=I002 ACC=30 DEC=10"


def test_nested_schema_with_inline_robotpos():
    nested = {
        "type": 1,
        "RobotPos": {"ctype": 0, "key": "P0009", "data": [1, 2, 3, 4, 5, 6, 7]},
        "ParaV": {"data": 30, "value": 0, "secondvalue": 0, "varname": "", "m_vUnit": 2},
        "ParaACC": {"data": 10, "value": 0, "secondvalue": 0, "varname": ""},
        "ParaDEC": {"data": 10, "value": 0, "secondvalue": 0, "varname": ""},
        "ParaPL": {"data": 0, "value": 0, "secondvalue": 0, "varname": ""},
        "logout": False,
    }
    ins = Instruction.strict(nested)
    line = ins.to_listing()
    assert line.startswith('MOVJ #{"ctype":0,"data":[1.0,2.0,3.0,4.0,5.0,6.0,7.0],"key":"P0009"} VJ=30%')
    assert Instruction.from_listing(line).wire_dict() == ins.wire_dict()


def test_lossless_listing_keeps_what_the_line_cannot_show():
    d = Instruction.from_listing("MOVL P0002 V=200mm/s PL=0 ACC=20 DEC=20").wire_dict()
    d["ParaV"]["secondvalue"] = 7.5
    d["vendorFlag"] = {"x": 1}
    ins = Instruction.inbound(d)
    plain = ins.to_listing()
    assert plain == "MOVL P0002 V=200mm/s PL=0 ACC=20 DEC=20"
    full = ins.to_listing(lossless=True)
    assert full.startswith(plain + " ;; ")
    back = Instruction.from_listing(full)
    assert back.wire_dict() == ins.wire_dict()
    assert back.model_extra == {"vendorFlag": {"x": 1}}
    # Nothing hidden: no tail.
    assert Instruction.from_listing(plain).to_listing(lossless=True) == plain


def test_note_containing_the_separator_survives():
    ins = Instruction.make("CMDNOTE", note='a ;; {"type": 1}')
    line = ins.to_listing(lossless=True)
    assert Instruction.from_listing(line).note == 'a ;; {"type": 1}'


def test_unknown_instruction_type_round_trips_inbound():
    ins = Instruction.inbound({"type": 99, "foo": 1})
    assert ins.name == "CMD99"
    back = Instruction.from_listing(ins.to_listing(lossless=True))
    assert back.type == 99 and back.model_extra == {"foo": 1}
    with pytest.raises(PayloadError, match="type"):
        Instruction.strict({"type": 99})


@pytest.mark.parametrize(
    "build,field",
    [
        (lambda: Instruction.move("MOVJ", "P0001", 150), "ParaV.data"),
        (lambda: Instruction.move("MOVL", "P0001", 0), "ParaV.data"),
        (lambda: Instruction.move("MOVL", "P0001", 100, acc=0), "ParaACC.data"),
        (lambda: Instruction.move("MOVL", "P0001", 100, pl=9), "ParaPL.data"),
        (lambda: Instruction.move("MOVL", "X1", 100), "positionId"),
        (lambda: Instruction.move("TIMER", "P0001", 100), "type"),
        (lambda: Instruction.strict({"type": 1}), "positionId"),
        (lambda: Instruction.make("DOUT", port=0, value=1), "port"),
        (lambda: Instruction.make("DOUT", port=1, value=2), "value"),
        (lambda: Instruction.make("DOUT", port=1), "value"),
        (lambda: Instruction.make("AOUT", port=1), "value"),
        (lambda: Instruction.make("ADD", varname="I001"), "value"),
        (lambda: Instruction.make("TIMER", time=-1), "time"),
        (lambda: Instruction.make("ADD", varname="x", value=1), "varname"),
        (lambda: Instruction.make("JUMP", label="bad label"), "label"),
        (lambda: Instruction.make("IF"), "condition"),
        (lambda: Instruction.make("SPEED", speed=0), "speed"),
        (lambda: Instruction.make("CMDNOTE", note="two\nlines"), "note"),
        (lambda: Instruction.make("FROB"), "type"),
    ],
)
def test_instruction_outbound_rejections(build, field):
    with pytest.raises(PayloadError) as info:
        build()
    assert field in info.value.fields


@pytest.mark.parametrize("line", ["", "FROB 1", "MOVJ", "DOUT 3 ON", "DOUT OT#(3)", "MOVL #{bad V=1mm/s", "AOUT AO#(1)"])
def test_bad_listing_lines_raise_listing_error(line):
    with pytest.raises(ListingError):
        Instruction.from_listing(line)


def test_parse_listing_skips_frame_and_reports_line_numbers():
    text = "NOP\nMOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10\n\nTIMER T=0.5\nEND\n"
    assert [i.name for i in parse_listing(text)] == ["MOVJ", "TIMER"]
    with pytest.raises(ListingError, match="line 3"):
        parse_listing("NOP\nTIMER T=1.0\nBOGUS\nEND")


_num = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False).map(lambda f: round(f, 3))


@settings(max_examples=60, deadline=None)
@given(
    kind=st.sampled_from(sorted(n for n in TYPES if n in ("MOVJ", "MOVL", "MOVC", "MOVCA", "IMOV", "MOVS"))),
    point=st.one_of(
        st.from_regex(r"\A(G?P|E)[0-9]{4}\Z"),
        st.lists(_num, min_size=6, max_size=9),
    ),
    speed=st.integers(1, 100),
    acc=st.integers(1, 100),
    dec=st.integers(1, 100),
    pl=st.integers(0, 5),
    logout=st.booleans(),
)
def test_motion_listing_roundtrip_property(kind, point, speed, acc, dec, pl, logout):
    ins = Instruction.move(kind, point, speed, acc=acc, dec=dec, pl=pl, logout=logout)
    back = Instruction.from_listing(ins.to_listing())
    assert back.wire_dict() == ins.wire_dict()


def test_instruction_names_table_consistent():
    assert all(TYPES[n] == t for t, n in NAMES.items())


# -- moves, go-to ----------------------------------------------------------------------------------

from protocol.models import (  # noqa: E402
    ConfigFileQuery,
    DownloadAnswer,
    EraseInstruction,
    GlobalAllPositions,
    GlobalVariantList,
    GlobalVariantSet,
    GoJobPosition,
    InsertInstruction,
    JobFileList,
    JobFileSum,
    LocalValue,
    ModifyInstruction,
    ModifyValueVar,
    MoveCircular,
    MoveJoint,
    MoveSpline,
    PositionEdit,
    RobotInstruction,
    ToolNumber,
    ToolParameter,
    UploadRequest,
    UserNumber,
)


def test_direct_moves_validate_and_emit_spec_fields():
    mj = MoveJoint(robot=1, vel=5, coord=0, pos=[1.1, 2.2, 3.3, 4.4, 5.5, 6.6])
    assert roundtrip(CATALOG.code("ROBOTMOVEJOINT"), mj).wire_dict() == {
        "robot": 1, "vel": 5, "coord": 0, "pos": [1.1, 2.2, 3.3, 4.4, 5.5, 6.6]
    }
    with pytest.raises(PayloadError, match="vel"):
        dump_outbound("ROBOTMOVEJOINT", {"robot": 1, "vel": 101, "coord": 0, "pos": [0] * 6})
    with pytest.raises(PayloadError, match="pos"):
        dump_outbound("ROBOTMOVELINEAR", {"robot": 1, "vel": 100, "coord": 1, "pos": [0] * 5})
    with pytest.raises(PayloadError, match="pos"):
        dump_outbound("ROBOTMOVELINEAR", {"robot": 1, "vel": 100, "coord": 1, "pos": [0, 0, 0, 0, 0, float("nan")]})
    mc = MoveCircular(vel=10, posOne=[0] * 6, posTwo=[1] * 7)
    assert set(mc.wire_dict()) == {"robot", "vel", "coord", "posOne", "posTwo"}


def test_spline_size_filled_and_checked():
    pts = [[float(i)] * 6 for i in range(4)]
    assert MoveSpline(vel=10, pos=pts).wire_dict()["size"] == 4
    with pytest.raises(PayloadError, match="size"):
        MoveSpline.outbound(vel=10, size=5, pos=pts)
    with pytest.raises(PayloadError, match="pos"):
        MoveSpline.outbound(vel=10, pos=pts[:3])


def test_go_position_splices_the_instruction_next_to_robot():
    cmd = Instruction.move("MOVJ", "P0001", 10)
    wire = dump_outbound("GO_POSITION", RobotInstruction(robot=2, cmd=cmd))
    assert wire["robot"] == 2 and wire["type"] == 1 and wire["positionId"] == "P0001" and "cmd" not in wire
    back = parse_payload("GO_POSITION", wire)
    assert isinstance(back, RobotInstruction) and back.cmd.to_listing() == cmd.to_listing()
    # A client that nests it under "cmd" is understood too.
    nested = parse_payload("GO_POSITION", {"robot": 1, "cmd": cmd.wire_dict()})
    assert nested.cmd.positionId == "P0001"


def test_go_job_position_aliases():
    g = parse_payload("GO_JOB_POSITION", {"robot": 1, "jobname": "Q1", "suffix": ".JBR", "posName": "P001"})
    assert isinstance(g, GoJobPosition)
    assert g.wire_dict() == {"robot": 1, "jobName": "Q1", "suffixname": ".JBR", "posName": "P001"}
    with pytest.raises(PayloadError, match="suffixname"):
        GoJobPosition.outbound(jobName="Q1", suffixname=".EXE", posName="P001")


# -- job files and edits --------------------------------------------------------------------------


def test_job_file_list_frames():
    s = parse_payload("JOBFILE_SUM_RESPOND", {"absolutepath": ["/job/R1/", "/job/R2/"], "jobfilenum": ["2", 33]})
    assert isinstance(s, JobFileSum) and s.jobfilenum == [2, 33]
    # The spec writes these lists with braces; a dict-shaped variant is read as its values.
    s2 = JobFileSum.inbound({"absolutepath": {"1": "/job/R1/"}, "jobfilenum": {"1": 2}})
    assert s2.absolutepath == ["/job/R1/"] and s2.jobfilenum == [2]
    lst = parse_payload(
        "JOBFILE_LIST_RESPOND",
        {"robot": 1, "listnum": 2, "jobfilelist": [{"name": "xxx.JBR", "MD5": "123"}, {"name": "yyy.JBP", "md5": "132"}]},
    )
    assert isinstance(lst, JobFileList)
    assert [(e.stem, e.suffix, e.MD5) for e in lst.jobfilelist] == [("xxx", ".JBR", "123"), ("yyy", ".JBP", "132")]


def test_job_file_operations_strict_names():
    assert dump_outbound("JOBFILE_RENAME", {"robot": 1, "lastname": "Q", "newname": "W"}) == {
        "robot": 1, "lastname": "Q", "newname": "W"
    }
    with pytest.raises(PayloadError, match="newname"):
        dump_outbound("JOBFILE_RENAME", {"robot": 1, "lastname": "Q", "newname": "a/b"})
    created = dump_outbound("JOBFILE_CREATE", {"robot": 1, "jobname": "NEW1"})
    assert created["jobName"] == "NEW1" and created["time"]
    with pytest.raises(PayloadError, match="jobfilename"):
        dump_outbound("JOBFILE_DELETE", {"robot": 1, "jobfilename": ""})


def test_instruction_edit_payloads():
    cmd = Instruction.make("TIMER", time=0.5)
    ins = InsertInstruction(pos=3, cmd=cmd, time="2020.02.26 10:11:06")
    wire = roundtrip(CATALOG.code("JOB_INSERT_INSTR"), ins).wire_dict()
    assert wire == {"pos": 3, "cmd": {"type": 7, "logout": False, "time": 0.5}, "time": "2020.02.26 10:11:06"}
    mod = ModifyInstruction(pos=2, cmd=Instruction.move("MOVL", "P0002", 200))
    assert mod.wire_dict()["paraFlag"] == 0 and len(mod.time) == 19
    # A bad instruction inside an edit names the nested field.
    with pytest.raises(PayloadError) as info:
        dump_outbound("JOB_INSERT_INSTR", {"pos": 2, "cmd": {"type": 16, "port": 0, "value": 1}})
    assert "cmd.port" in info.value.fields
    with pytest.raises(PayloadError, match="pos"):
        EraseInstruction.outbound(pos=0)
    # Inbound edits with the flat schema are read (the simulator receives these).
    flat = parse_payload("JOB_MODIFY_INSTR", {"pos": "2", "cmd": {"type": 2, "velocity": 200, "vUnit": 1, "pos": "P0002"}})
    assert flat.cmd.to_listing() == "MOVL P0002 V=200mm/s PL=0 ACC=10 DEC=10"
    pe = PositionEdit(robotpos={"ctype": 0, "key": "P0001", "data": [0, 0, 0, 0, -90, 0]})
    assert pe.wire_dict()["robotpos"]["key"] == "P0001"


def test_value_variable_edits_fit_their_type():
    assert ModifyValueVar(varType=2, varName="I001", varValue=3).wire_dict()["varValue"] == 3
    with pytest.raises(PayloadError, match="varValue"):
        ModifyValueVar.outbound(varType=2, varName="I001", varValue=3.5)
    with pytest.raises(PayloadError, match="varValue"):
        GlobalVariantSet.outbound(varName="GB001", varType=1, varValue=2)
    with pytest.raises(PayloadError, match="varName"):
        GlobalVariantSet.outbound(varName="bogus", varType=3, varValue=2)


# -- variables, frames, IO names, files --------------------------------------------------------------


def test_global_positions_and_variables_inbound():
    g = parse_payload(
        "GLOBAL_ALLPOSITION_RESPOUND",
        {"robot": 1, "globalPosition": {"G001": [0, 0, "1.1", 2.2, 3.3, 4.4, 5.5, 6.6]}, "note": {"G001": "qqqq", "G002": ""}},
    )
    assert isinstance(g, GlobalAllPositions) and g.globalPosition["G001"][2] == 1.1 and g.note["G001"] == "qqqq"
    v = parse_payload("GLOBAL_VARIANT_RESPOND", {"varType": 1, "varNum": 2, "varList": [{"varName": "R001", "varValue": 3.1, "varNote": "大吉大利"}]})
    assert isinstance(v, GlobalVariantList) and v.varList[0].varNote == "大吉大利"
    lv = parse_payload("LOCAL_POS_VALUE_VAR_RESPOND", {"robot": 1, "isExist": "true", "jobname": "Q1", "vartype": 1, "varname": "I001", "value": 2})
    assert isinstance(lv, LocalValue) and lv.isExist is True and lv.value == 2


def test_tool_and_user_frame_numbers():
    assert dump_outbound("TOOLNUMBER_SWITCH", {"robot": 1, "curToolNum": 2}) == {"robot": 1, "curToolNum": 2}
    with pytest.raises(PayloadError, match="curToolNum"):
        dump_outbound("TOOLNUMBER_SWITCH", {"robot": 1, "curToolNum": 10})
    assert isinstance(parse_payload("TOOLNUMBER_RESPOND", {"robot": 1, "curToolNum": "3"}), ToolNumber)
    assert parse_payload("USERCOORDINATE_RESPOND", {"robot": 1, "curUserNum": 1.0}).curUserNum == 1
    assert isinstance(parse_payload("USERCOORDINATE_RESPOND", {"robot": 1, "curUserNum": 1}), UserNumber)
    tp = ToolParameter(toolNum=2, tool={"note": "gripper", "x": 0, "y": 0, "z": 120.5, "A": 0, "B": 0, "C": 0})
    assert roundtrip(CATALOG.code("TOOLPARAMETER_SET"), tp).tool.z == 120.5
    with pytest.raises(PayloadError, match="tool.z"):
        ToolParameter.outbound(toolNum=2, tool={"z": float("inf")})
    with pytest.raises(PayloadError, match="pos"):
        dump_outbound("USERPARAMETER_SET", {"userNum": 1, "pos": [0, 0, 0]})


def test_file_transfer_payloads():
    assert UploadRequest(name="job/R1/Q1.JBR", size=4096).wire_dict() == {"name": "job/R1/Q1.JBR", "size": 4096}
    for bad in ("../etc/passwd", "/abs/path", "job\\R1", "", "job//x"):
        with pytest.raises(PayloadError, match="name"):
            dump_outbound("REQUEST_DOWNLOAD_FILE", {"name": bad})
    ans = parse_payload("REQUEST_DOWNLOAD_RESPOND", {"answer": "nofile", "name": "log.0", "size": 0})
    assert isinstance(ans, DownloadAnswer) and not ans.accepted
    assert dump_outbound("UPLOAD_FILE_FINISH", {"finish": True}) == {"finish": True}
    assert dump_outbound("SEND_INTERRUPT", {}) == {}
    q = ConfigFileQuery(global_=False)
    assert q.wire_dict()["global"] is False and "global_" not in q.wire_dict()
    assert ConfigFileQuery.inbound({"global": True, "robot": 0}).global_ is True
    with pytest.raises(PayloadError, match="num"):
        dump_outbound("LOGFILE_LIST_INQUIRE", {"num": 7})


def test_real_controller_style_frame_parses():
    # jsoncpp FastWriter output: sorted keys, doubles as 1.0, trailing newline inside LEN.
    data = b'{"coord":1,"configuration":0,"pos":[400.0,0.0,500.0,180.0,0.0,0.0,0.0],"robot":1}\n'
    frame = FrameDecoder().feed(encode_frame(CATALOG.code("CURRENTPOS_RESPOND"), data))[0]
    pos = parse_payload(frame.command, frame.json())
    assert isinstance(pos, CurrentPos) and pos.pos[0] == 400.0 and pos.coord == 1


def test_inbound_never_raises_on_junk():
    junk = [None, 1, "x", [], {"robot": {"a": 1}}, {"status": "??"}, {"pos": "nope"}, {"cmd": 5}, {"type": "MOVJ", "ParaV": 7}]
    for code in MODELS:
        for payload in junk:
            parse_payload(code, payload)  # must not raise


def test_jog_parameters():
    from protocol.models import JogJointParameter, JogSensitivity

    p = parse_payload("JOG_JOINTPARAMETER_RESPOND", {"AxisNum": "1", "MaxSpeed": 10, "MaxAcc": 10})
    assert isinstance(p, JogJointParameter) and p.AxisNum == 1
    with pytest.raises(PayloadError, match="MaxSpeed"):
        dump_outbound("JOG_JOINTPARAMETER_SET", {"AxisNum": 1, "MaxSpeed": 0, "MaxAcc": 10})
    assert dump_outbound("JOG_SENSITIVITY_SET", JogSensitivity(Sensitivity=0.001)) == {"Sensitivity": 0.001}


def test_error_wording_is_plain():
    with pytest.raises(PayloadError) as info:
        Speed.outbound(robot=1)
    assert str(info.value) == "Speed: speed: required"
    assert info.value.problems == [("speed", "required")]
    with pytest.raises(PayloadError, match="robot: must be a whole number"):
        Speed.outbound(robot="one", speed=5)
