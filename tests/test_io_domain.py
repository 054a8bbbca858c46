"""The IO domain's reading of what controllers send (a Store that is not started: the real
handlers, no link) and its refusals before anything is sent."""

from __future__ import annotations

from protocol.catalog import CATALOG
from pendant_tui.store import Store

C = CATALOG.code


def store():
    return Store("127.0.0.1", 1)


def test_values_tolerant_and_minus_one_is_absent():
    s = store()
    h = s._handlers
    h[C("GPIO_DIN_RESPOND")]({"status": ["1", 0.0, -1.0, True, "x"]}, C("GPIO_DIN_RESPOND"), None)
    h[C("ANALOG_IN_RESPOND")]({"value": [2.5, "1.25", -1]}, C("ANALOG_IN_RESPOND"), None)
    io = s.io
    assert [io.value("din", p) for p in range(1, 7)] == [1.0, 0.0, None, 1.0, None, None]
    assert io.value("ain", 1) == 2.5 and io.value("ain", 2) == 1.25 and io.value("ain", 3) is None
    assert io.count("din") == 3  # no board report: the real entries
    h[C("IO_TYPE_RESPOND")]({"num": 1, "type": ["IO板R1"], "portNum": [[16, 16, 4, 4]], "simuNum": 0}, C("IO_TYPE_RESPOND"), None)
    assert io.count("din") == 16 and io.board_of("ain", 4) == (1, 4)


def test_stale_until_read_on_this_link():
    s = store()
    assert s.io.stale("din")  # never read
    s._handlers[C("GPIO_DIN_RESPOND")]({"status": [0] * 16}, C("GPIO_DIN_RESPOND"), None)
    assert s.io.stale("din")  # the core's stale (not connected) still holds
    s.io.link_lost()
    assert "din" not in s.io.state.io_read_at


def test_writes_refused_before_sending():
    s = store()
    s._handlers[C("IO_TYPE_RESPOND")]({"num": 1, "type": ["IO板R1"], "portNum": [[16, 16, 4, 4]]}, C("IO_TYPE_RESPOND"), None)
    s._handlers[C("ANALOG_OUT_RESPOND")]({"value": [0.0] * 4 + [-1.0] * 12}, C("ANALOG_OUT_RESPOND"), None)
    io = s.io
    assert "DOUT 17 does not exist (this controller has DOUT 1..16)" == io.set_dout(17, True)
    assert "AOUT 5 does not exist" in io.set_aout(5, 1.0)
    assert "AOUT 1" in io.set_aout(1, 10.5) and "0..10 V" in io.set_aout(1, 10.5)
    assert "AOUT 1" in io.set_aout(1, "abc")
    assert io.set_dout(3, True) == "not connected to the controller"  # valid, but no link: nothing queued
    assert io.state.io_writes == {}


def test_refusals_are_in_the_ui_language():
    from pendant_tui import i18n

    s = store()
    s._handlers[C("IO_TYPE_RESPOND")]({"num": 1, "type": ["IO板R1"], "portNum": [[16, 16, 4, 4]]}, C("IO_TYPE_RESPOND"), None)
    i18n.set_language("zh")
    try:
        assert s.io.set_dout(17, True) == "DOUT 17 不存在（此控制器有 DOUT 1..16）"
        assert s.io.set_dout(3, True) == "未连接控制器"
    finally:
        i18n.set_language("en")
