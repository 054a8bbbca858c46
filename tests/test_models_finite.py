"""NaN and infinity in outbound payloads: refused by the pendant's own validation, naming the field,
for a command with a model and for one without (issue 8 item 2: one check for both directions)."""

from __future__ import annotations

import math

import pytest

from protocol.models import DhParameter, PayloadError, dump_outbound, non_finite_field


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_dump_outbound_refuses_non_finite_numbers_naming_the_field(bad):
    with pytest.raises(PayloadError) as exc:  # a model with a plain float field (pydantic takes NaN)
        dump_outbound("DHPARAMETER_SET", {"robot": 1, "pitch": bad})
    assert exc.value.fields == ["pitch"] and "finite" in str(exc.value)
    with pytest.raises(PayloadError) as exc:  # nested, in a list
        dump_outbound("DHPARAMETER_SET", {"Link": [{"axis1": {"a": bad}}]})
    assert exc.value.fields == ["Link.0.axis1.a"]
    with pytest.raises(PayloadError) as exc:  # a command without a model
        dump_outbound("ISDEG_PARAM_SET", {"isDeg": bad})
    assert exc.value.fields == ["isDeg"]
    with pytest.raises(PayloadError):
        DhParameter.strict({"pitch": bad})


def test_finite_payloads_pass_unchanged():
    assert dump_outbound("ISDEG_PARAM_SET", {"isDeg": 1}) == {"isDeg": 1}
    assert dump_outbound("DHPARAMETER_SET", {"robot": 1, "pitch": 5.0}) == {"robot": 1, "pitch": 5.0}
    assert non_finite_field({"a": [1, 2.5, {"b": True}], "s": "NaN"}) is None
