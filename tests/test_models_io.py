"""protocol.models.io: the IO payloads, lenient inbound and strict outbound (docs/io.md)."""

from __future__ import annotations

import pytest

from protocol.models import PayloadError, dump_outbound, parse_payload
from protocol.models.io import AnalogValues, IoStatusOutputs, IoTriggerMessages, IoType


def test_the_spec_board_example_reads_with_totals_and_board_numbers():
    spec = {"num": 3, "type": ["IO板R1", "盟通", "虚拟IO"], "portNum": [[16, 16, 2, 2], [20, 16, 4, 2], [16, 16, 0, 0]],
            "simuNum": 1, "serialAnalog": {"type": "SUPER_ANAIO", "port": 1, "baudRate": 115200, "isConnect": True}}
    t = parse_payload("IO_TYPE_RESPOND", spec)
    assert isinstance(t, IoType) and t.totals() == {"din": 52, "dout": 48, "ain": 6, "aout": 4}
    assert t.board_of("din", 17) == (2, 1) and t.board_of("din", 36) == (2, 20) and t.board_of("din", 37) == (3, 1)
    # a controller sending numbers as text is read all the same
    lenient = IoType.inbound({"num": "1", "portNum": [["16", "16", "4", "4"]]})
    assert lenient.totals()["ain"] == 4


def test_inbound_lists_of_uneven_length_read_as_disabled_past_their_end():
    m = IoTriggerMessages.inbound({"enable": [1, 1, 0], "value": [0, 1], "msg": ["", "qwer"]})  # the spec's example is uneven
    assert m.entry(2) == (1, 1, "qwer") and m.entry(3) == (0, 0, "") and m.entry(40) == (0, 0, "")
    assert AnalogValues.inbound({"value": [1.5, "-1"]}).get(2) is None and AnalogValues.inbound({"value": [1.5]}).get(1) == 1.5


@pytest.mark.parametrize("word, payload, field", [
    ("IO_CONTROL_OUTPUT_SET", {"runOut": -1}, "runOut"),
    ("IO_CONTROL_OUTPUT_SET", {"outPut": [{"fault": 3, "bogus": 1}]}, "outPut.0"),
    ("IO_SAFE_CHECK_SET", {"robot": 5}, "robot"),
    ("IO_TYPE_SET", {"serialAnalog": {"type": "RS485"}}, "serialAnalog.type"),
    ("IN_TRIGGER_MSG_SET", {"enable": [1], "value": [1], "msg": ["x" * 65]}, "msg.0"),
    ("IO_CONTROL_IORESET_SET", {"robot": 1, "type": 1, "enable": [1], "value": []}, "value"),
])
def test_outbound_io_settings_are_strict_and_name_the_field(word, payload, field):
    with pytest.raises(PayloadError) as err:
        dump_outbound(word, payload)
    assert any(f.startswith(field) for f in err.value.fields), err.value.fields


def test_outbound_status_outputs_leave_unset_fields_out():
    assert dump_outbound("IO_CONTROL_OUTPUT_SET", IoStatusOutputs(runOut=3)) == {"runOut": 3}
