"""The command catalog: completeness against the spec, names, replies, look-ups, search."""

from __future__ import annotations

import importlib.util
import json
import os
import re
import sys
from importlib import resources
from pathlib import Path

import pytest

from protocol.catalog import CATALOG, Catalog, Command, UnknownCommand

REPO = Path(__file__).resolve().parent.parent
#: The vendor's protocol specification is not in the repository: PENDANT_SPEC names the file.
_SPEC_ENV = os.environ.get("PENDANT_SPEC", "")
SPEC = Path(_SPEC_ENV).expanduser() if _SPEC_ENV and Path(_SPEC_ENV).expanduser().is_file() else None
needs_spec = pytest.mark.skipif(
    SPEC is None,
    reason=f"PENDANT_SPEC names no file ({_SPEC_ENV!r}): set it to the protocol specification to check the catalog against it"
    if _SPEC_ENV else "PENDANT_SPEC is not set: set it to the protocol specification's path to check the catalog against it",
)

#: Distinct 0xXXXX words in the spec, less the frame sync word 0x4E66.
SPEC_WORDS = 721
#: Words only real traffic shows (docs/protocol.md): 0x3202, 0x5512, 0x5513, 0x5522, 0x5523.
NOTES_WORDS = 5
UPPER_SNAKE = re.compile(r"^[A-Z][A-Z0-9_]*$")


def _tool(name: str):
    """A script of tools/ as a module."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, REPO / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up while loading
    spec.loader.exec_module(module)
    return module


def _builder():
    return _tool("build_catalog")


# --- completeness ---------------------------------------------------------------------------


def test_exact_count():
    assert len(CATALOG) == SPEC_WORDS + NOTES_WORDS
    assert sum(c.source == "spec" for c in CATALOG) == SPEC_WORDS
    assert sorted(c.code for c in CATALOG if c.source == "notes") == [0x3202, 0x5512, 0x5513, 0x5522, 0x5523]


def test_sync_word_is_not_a_command():
    assert CATALOG.get(0x4E66) is None


@needs_spec
def test_every_spec_word_is_in_the_catalog():
    text = SPEC.read_text(encoding="utf-8")
    appendix = text.index("附件1")
    words = {int(m, 16) for m in re.findall(r"0[xX]([0-9A-Fa-f]{4})(?![0-9A-Fa-f])", text)} - {0x4E66}
    in_appendix = {int(m, 16) for m in re.findall(r"0[xX]([0-9A-Fa-f]{4})(?![0-9A-Fa-f])", text[appendix:])}
    spec_codes = {c.code for c in CATALOG if c.source == "spec"}
    assert len(words) == SPEC_WORDS
    assert words == spec_codes
    assert in_appendix <= spec_codes
    assert len(in_appendix) == 679  # the appendix lacks 42 body words (0x2103, 0x3005, 0x50B1 ...)


@needs_spec
def test_generated_json_matches_the_builder():
    builder = _builder()
    fresh = builder.render(builder.build(SPEC.read_text(encoding="utf-8")))
    committed = resources.files("protocol").joinpath("catalog.json").read_text("utf-8")
    assert fresh == committed, "run: python tools/build_catalog.py"


@needs_spec
def test_builder_parses_spec_names_and_groups():
    spec = _builder().parse_spec(SPEC.read_text(encoding="utf-8"))
    assert spec[0x2001].spec_name == "SERVO_STATUS_SET"
    assert spec[0x2001].group == "伺服状态设置及获取"
    # A name split by a stray space is joined; a later definition fills in a missing name.
    assert spec[0x2A0A].spec_name == "MOTOR_LOAD_RATE_INQUIRE"
    assert spec[0x3121].spec_name == "JOB_INSERT_INSTR"
    # "返回0x4108" under a payload names the reply word.
    assert spec[0x4109].spec_reply == 0x4108
    # Empty appendix cells are U+3000 and must not split a row: 0x7301 opens its own group.
    assert spec[0x7301].group == "3D鼠标控制"


def test_builder_check_mode_without_spec(tmp_path, capsys):
    rc = _builder().main([str(tmp_path / "missing.txt"), "--check"])
    assert rc == 2
    assert "spec not found" in capsys.readouterr().err


def test_builders_take_the_spec_from_an_option_or_the_environment(tmp_path, capsys, monkeypatch):
    """No built-in location: without --spec and PENDANT_SPEC both tools say what to do."""
    gen = _tool("gen_sim_defaults")
    monkeypatch.delenv("PENDANT_SPEC", raising=False)
    for main in (lambda: _builder().main(["--check"]), lambda: gen.main(["--out", str(tmp_path / "d.json")])):
        assert main() == 2
        assert "pass" in (err := capsys.readouterr().err) and "PENDANT_SPEC" in err
    monkeypatch.setenv("PENDANT_SPEC", str(tmp_path / "missing.txt"))
    assert _builder().main(["--check"]) == 2
    assert f"spec not found: {tmp_path / 'missing.txt'}" in capsys.readouterr().err
    assert _builder().main(["--check", "--spec", str(tmp_path / "other.txt")]) == 2  # the option wins
    assert "other.txt" in capsys.readouterr().err
    assert not (tmp_path / "d.json").exists()


@needs_spec
def test_simulator_defaults_match_the_generator(tmp_path):
    out = tmp_path / "defaults.json"
    assert _tool("gen_sim_defaults").main(["--spec", str(SPEC), "--out", str(out)]) == 0
    committed = resources.files("pendant_tui.simulator").joinpath("defaults.json").read_text("utf-8")
    assert out.read_text("utf-8") == committed, "run: python tools/gen_sim_defaults.py --spec SPEC"


# --- names ----------------------------------------------------------------------------------


def test_codes_and_names_unique_and_upper_snake():
    raw = json.loads(resources.files("protocol").joinpath("catalog.json").read_text("utf-8"))
    codes = [r["code"] for r in raw]
    names = [r["name"] for r in raw]
    assert len(set(codes)) == len(codes)
    assert len(set(names)) == len(names)
    assert all(UPPER_SNAKE.match(n) for n in names), [n for n in names if not UPPER_SNAKE.match(n)]
    assert not [n for n in names if re.fullmatch(r"CMD_[0-9A-F]{4}", n)]
    every = [n.upper() for c in CATALOG for n in (c.name, *c.aliases)]
    assert len(set(every)) == len(every)


@pytest.mark.parametrize(
    "name, code",
    [
        ("SERVO_STATUS_SET", 0x2001),
        ("JOG_OPERATION_MOVE", 0x2901),
        ("JOG_OPERATION_STOP", 0x2902),
        ("START_JOB_RUN", 0x2501),
        ("STOP_JOB_RUN", 0x2503),
        ("MESSAGE_PROMPT", 0x2B01),
        ("FAULT_RESET", 0x3201),
        ("SEND_INTERRUPT", 0x5525),
        ("TEACHBOX_STATE_RECV", 0x7277),
        ("TEACHBOX_RECONNECT", 0x7278),
        ("HEARTBEAT_RECV", 0x7266),
        ("HEARTBEAT_SEND", 0x7267),
        ("MOTOR_LOAD_", 0x2A0A),
        ("PAL_GRIPPER_PARM_SET_4227", 0x4227),
        ("PRESET_ROBOT_INQUIRE", 0x3E02),
        ("MEMORY_ERROR", 0x6040),
    ],
)
def test_fixed_names(name, code):
    assert CATALOG.code(name) == code
    assert CATALOG.name(code) == name


def test_duplicate_spec_name_keeps_the_first():
    assert CATALOG.code("PAL_GRIPPER_PARM_SET") == 0x4201
    assert CATALOG.code("ENCODE_OVERFLOW_PARM_SET") == 0x3B07
    assert CATALOG.code("ENCODE_OVERFLOW_PARM_SET_7027") == 0x7027


def test_every_entry_has_texts_area_kind_direction():
    kinds = {"set", "inquire", "respond", "action", "push"}
    directions = {"to_controller", "to_pendant", "both"}
    for c in CATALOG:
        assert c.zh.strip() and re.search(r"[\u4e00-\u9fff]", c.zh), c
        assert c.en.strip() and c.en.isascii() and (c.en[0].isupper() or c.en[0].isdigit()), c
        assert c.area and re.fullmatch(r"[a-z0-9_]+", c.area), c
        assert c.kind in kinds and c.direction in directions, c
    assert {"servo", "jog", "job", "io", "welding", "file", "link"} <= set(CATALOG.areas())


def test_kinds_and_directions():
    assert CATALOG.resolve("SERVO_STATUS_SET").kind == "set"
    assert CATALOG.resolve("SERVO_STATUS_INQUIRE").kind == "inquire"
    assert CATALOG.resolve("SERVO_STATUS_RESPOND").kind == "respond"
    assert CATALOG.resolve("SERVO_STATUS_RESPOND").direction == "to_pendant"
    assert CATALOG.resolve("JOG_OPERATION_MOVE").direction == "to_controller"
    assert CATALOG.resolve("ERROR_CODE").kind == "push"
    assert CATALOG.resolve("TOOLNUMBER_SWITCH").kind == "set"  # heads 0x380B/0x380C
    assert CATALOG.resolve("SEND_INTERRUPT").direction == "both"


# --- replies --------------------------------------------------------------------------------


def test_inquiry_reply_is_plus_one():
    assert CATALOG.get(0x2002).reply == 0x2003
    assert CATALOG.get(0x3402).reply == 0x3403
    for c in CATALOG:
        if c.kind == "inquire":
            assert c.reply is not None, c
            assert CATALOG.get(c.reply) is not None and CATALOG.get(c.reply).kind == "respond", c


@pytest.mark.parametrize(
    "code, reply, more",
    [
        (0x3201, 0x3202, ()),
        (0x50B1, 0x50B3, ()),
        (0x5532, 0x5533, (0x5534, 0x5535)),
        (0x5501, 0x5502, ()),
        (0x5504, 0x5505, ()),
        (0x5507, 0x5508, ()),
        (0x5542, 0x5543, ()),
        (0x7266, 0x7267, ()),
    ],
)
def test_reply_exceptions(code, reply, more):
    cmd = CATALOG.get(code)
    assert cmd.reply == reply
    assert cmd.reply_more == more


@pytest.mark.parametrize("code", [0x2901, 0x2902, 0x4501, 0x4502, 0x4503, 0x4504])
def test_motion_words_get_no_reply(code):
    cmd = CATALOG.get(code)
    assert cmd.reply is None and cmd.respond is None and cmd.answer is None


def test_sets_get_no_direct_reply_but_a_respond_word():
    servo = CATALOG.resolve("SERVO_STATUS_SET")
    assert servo.reply is None
    assert servo.respond == 0x2003
    assert servo.answer == 0x2003
    assert CATALOG.resolve("TOOLNUMBER_SWITCH").respond == 0x380C
    assert CATALOG.resolve("IO_CONTROL_RESETPOS_SET").respond == 0x2F06
    assert CATALOG.resolve("TOOLCALIBRATION_SET").respond == 0x3804  # the calculated result
    for c in CATALOG:
        if c.kind == "set" and c.code != 0x50B1:
            assert c.reply is None, c
        if c.respond is not None:
            assert CATALOG.get(c.respond).kind == "respond", c


def test_reply_words_exist():
    for c in CATALOG:
        for word in (c.reply, c.respond, *c.reply_more):
            assert word is None or word in CATALOG, (c, word)


# --- look-ups and search --------------------------------------------------------------------


def test_lookup_by_name_alias_hex_and_int():
    cmd = CATALOG.get(0x2A0A)
    assert CATALOG.find("motor_load_rate_inquire") is cmd  # the spec's spelling, as an alias
    assert CATALOG.find("SendInterrupt_") is CATALOG.get(0x5525)  # mixed-case spec name kept
    assert CATALOG.find("TeachBoxState_Recv") is CATALOG.get(0x7277)
    assert CATALOG.find("VISION_DEBUGGING_POS_CLEAR") is CATALOG.get(0x4109)  # typo corrected
    assert CATALOG.find("0x2001") is CATALOG.find(" 0X2001 ") is CATALOG.get(0x2001)
    assert CATALOG.find(0x2001).name == "SERVO_STATUS_SET"
    assert CATALOG.by_name("servo_status_set").code == 0x2001
    assert "MOVJ" in CATALOG and 0x4501 in CATALOG
    assert CATALOG.find("0xZZZZ") is None
    assert CATALOG.code(0x1234) == 0x1234  # unknown ints pass: the wire allows them
    assert CATALOG.name(0x1234) == "UNKNOWN_1234"


def test_unknown_name_is_a_clear_error():
    with pytest.raises(UnknownCommand) as err:
        CATALOG.code("NO_SUCH_COMMAND")
    assert str(err.value) == "unknown command 'NO_SUCH_COMMAND'"
    with pytest.raises(KeyError):
        CATALOG.resolve(0x1234)


def test_search():
    assert [c.code for c in CATALOG.search("2001")] == [0x2001]
    assert [c.code for c in CATALOG.search("0x2902")] == [0x2902]
    heartbeat = {c.code for c in CATALOG.search("heartbeat")}
    assert heartbeat == {0x7266, 0x7267}
    servo = CATALOG.search("servo status")
    assert {0x2001, 0x2002, 0x2003} <= {c.code for c in servo}
    assert 0x2101 not in {c.code for c in servo}  # every word must match
    assert 0x2001 in {c.code for c in CATALOG.search("伺服")}
    welding = CATALOG.search("welding")
    assert len(welding) > 20 and all("weld" in (c.en + c.area).lower() for c in welding)
    assert CATALOG.search("") == []
    assert CATALOG.search("no-such-thing-at-all") == []


def test_by_area():
    jog = CATALOG.by_area("jog")
    assert {0x2901, 0x2902, 0x2604} <= {c.code for c in jog}
    assert all(c.area == "jog" for c in jog)


def test_describe_and_hex():
    cmd = CATALOG.get(0x2001)
    assert cmd.hex == "0x2001"
    assert cmd.describe("zh") == cmd.zh
    assert cmd.describe() == cmd.en


def test_model_cls_uses_models_table():
    try:
        from protocol import models
    except ImportError:
        models = None
    table = getattr(models, "MODELS", {}) if models else {}
    for code in (0x2001, 0x2901, 0x7503):
        assert CATALOG.get(code).model_cls is table.get(code)


def test_catalog_rejects_duplicates():
    with pytest.raises(ValueError, match="duplicate command code"):
        Catalog([Command(0x2001, "A"), Command(0x2001, "B")])
    with pytest.raises(ValueError, match="duplicate command name"):
        Catalog([Command(0x2001, "A"), Command(0x2002, "B", aliases=("a",))])
