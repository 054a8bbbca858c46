"""The kit's parameter form (pendant_tui/widgets/form.py): built from a payload model, validated by
it, keyboard only. The form never touches a store: these tests set ``current`` and read the
``Apply`` messages, as a page does."""

from __future__ import annotations

import pytest
from textual.app import App, ComposeResult

from pendant_tui import i18n
from pendant_tui.widgets.form import FieldRow, ParamForm, format_value, parse_value, ParseError
from protocol.models import GlobalVariantSet, ToolParameter
from protocol.models.fields import describe


class FormApp(App):
    def __init__(self, form: ParamForm) -> None:
        super().__init__()
        self.form = form
        self.applied: list[ParamForm.Apply] = []

    def compose(self) -> ComposeResult:
        yield self.form

    def on_param_form_apply(self, message: ParamForm.Apply) -> None:
        self.applied.append(message)


def row(form: ParamForm, path: str) -> FieldRow:
    return next(r for r in form.query(FieldRow) if r.desc.path == path)


def row_text(form: ParamForm, path: str) -> str:
    r = row(form, path)
    return " | ".join(str(s.render()) for s in r.query("Static") if s.display)


async def edit(pilot, form: ParamForm, path: str, text: str) -> None:
    row(form, path).focus()
    await pilot.press("enter")
    editor = row(form, path).query_one("FieldInput")
    editor.value = ""
    await pilot.press(*text) if text else None
    await pilot.press("enter")
    await pilot.pause()


TOOL3 = {"toolNum": 3, "tool": {"note": "gripper", "x": 0.0, "y": 0.0, "z": 120.0, "A": 0.0, "B": 0.0, "C": 0.0}}


def test_describe_reads_kinds_rules_and_words_from_the_model():
    by_path = {d.path: d for d in describe(ToolParameter, fixed=("toolNum",))}
    assert list(by_path) == ["toolNum", "tool.note", "tool.x", "tool.y", "tool.z", "tool.A", "tool.B", "tool.C"]
    assert by_path["toolNum"].fixed and by_path["toolNum"].rule() == "0..9"
    assert by_path["tool.x"].kind == "float" and by_path["tool.x"].unit == "mm"
    assert by_path["tool.note"].kind == "str" and by_path["tool.note"].zh == "注释"
    var = {d.path: d for d in describe(GlobalVariantSet)}
    assert var["varType"].value_name(2) == "int" and var["varType"].value_name(2, "zh") == "整数"


def test_parse_value_refuses_what_does_not_fit_the_kind():
    d = {d.path: d for d in describe(ToolParameter)}
    assert parse_value(d["tool.x"], " 12.5 ") == 12.5
    with pytest.raises(ParseError, match="number"):
        parse_value(d["tool.x"], "abc")
    with pytest.raises(ParseError, match="finite"):
        parse_value(d["tool.x"], "nan")
    with pytest.raises(ParseError, match="whole"):
        parse_value(d["toolNum"], "1.5")
    assert parse_value(d["tool.note"], "two words ") == "two words "
    var = {d.path: d for d in describe(GlobalVariantSet)}
    assert parse_value(var["varType"], "int") == 2 and format_value(var["varType"], 2) == "2 int"


async def test_invalid_value_is_named_inline_and_nothing_is_applied():
    form = ParamForm(ToolParameter, fixed={"toolNum": 3})
    app = FormApp(form)
    async with app.run_test(size=(100, 20)) as pilot:
        form.current = TOOL3
        await pilot.pause()
        await edit(pilot, form, "tool.x", "abc")
        assert "must be a number" in row_text(form, "tool.x")
        assert not form.valid
        await pilot.press("ctrl+s")
        await pilot.pause()
        assert app.applied == [], "nothing is sent while a field is invalid"
        assert app.focused is row(form, "tool.x"), "Apply takes the operator to the field to correct"
        # The typed text is kept (nothing the user typed is lost), and correcting it clears the error.
        await pilot.press("enter")
        assert row(form, "tool.x").query_one("FieldInput").value == "abc"
        await pilot.press("escape")
        await edit(pilot, form, "tool.x", "12.5")
        assert form.valid and "must be" not in row_text(form, "tool.x")


async def test_model_rules_apply_across_fields():
    """An int variable refuses 1.5: the model's own check, shown on the value field."""
    form = ParamForm(GlobalVariantSet, fixed={"varName": "GI001", "varType": 2})
    app = FormApp(form)
    async with app.run_test(size=(100, 20)) as pilot:
        form.current = {"varName": "GI001", "varType": 2, "varValue": 4.0, "varNote": ""}
        await pilot.pause()
        await edit(pilot, form, "varValue", "1.5")
        assert "int variable needs a whole number" in row_text(form, "varValue")
        await pilot.press("ctrl+s")
        await pilot.pause()
        assert app.applied == []


async def test_edit_shows_controller_value_and_apply_sends_the_strict_payload():
    form = ParamForm(ToolParameter, fixed={"toolNum": 3})
    app = FormApp(form)
    async with app.run_test(size=(100, 20)) as pilot:
        form.current = TOOL3
        await pilot.pause()
        await edit(pilot, form, "tool.z", "150")
        text = row_text(form, "tool.z")
        assert "150" in text and "*" in text and "was 120" in text
        await pilot.press("ctrl+s")
        await pilot.pause()
        (msg,) = app.applied
        assert msg.payload.wire_dict() == {"toolNum": 3, "tool": {**TOOL3["tool"], "z": 150.0}}
        assert "Applying" in str(form.query_one("#pf-apply").render())
        await pilot.press("ctrl+s")
        await pilot.pause()
        assert len(app.applied) == 1, "no second Apply while one is pending"


async def test_fields_the_controller_did_not_take_are_marked_and_keep_the_edit():
    form = ParamForm(ToolParameter, fixed={"toolNum": 3})
    app = FormApp(form)
    async with app.run_test(size=(100, 20)) as pilot:
        form.current = TOOL3
        await pilot.pause()
        await edit(pilot, form, "tool.x", "5")
        await edit(pilot, form, "tool.y", "7")
        await pilot.press("ctrl+s")
        await pilot.pause()
        readback = {"toolNum": 3, "tool": {**TOOL3["tool"], "x": 5.0, "y": 0.0}}
        assert form.applied(readback) == ["tool.y"]
        await pilot.pause()
        assert "not taken: controller keeps 0" in row_text(form, "tool.y")
        assert "*" not in row_text(form, "tool.x") and form.edits == {"tool.y": 7.0}


async def test_failed_apply_keeps_every_edit():
    form = ParamForm(ToolParameter, fixed={"toolNum": 3})
    app = FormApp(form)
    async with app.run_test(size=(100, 20)) as pilot:
        form.current = TOOL3
        await pilot.pause()
        await edit(pilot, form, "tool.note", "long gripper")
        await pilot.press("ctrl+s")
        await pilot.pause()
        form.apply_failed("Link lost: nothing was applied")
        await pilot.pause()
        assert form.edits == {"tool.note": "long gripper"} and form.pending is None
        assert "Link lost" in str(form.query_one(".pf-status").render())
        await pilot.press("ctrl+s")
        await pilot.pause()
        assert len(app.applied) == 2, "the kept edit can be applied again"


async def test_escape_cancels_an_edit_and_arrows_step_enums():
    form = ParamForm(GlobalVariantSet, fixed={"varName": "GD002"})
    app = FormApp(form)
    async with app.run_test(size=(100, 20)) as pilot:
        form.current = {"varName": "GD002", "varType": 3, "varValue": 2.5, "varNote": ""}
        await pilot.pause()
        row(form, "varValue").focus()
        await pilot.press("enter", "9", "9")
        await pilot.press("escape")
        await pilot.pause(0.2)
        assert form.edits == {} and "2.5" in row_text(form, "varValue")
        assert app.focused is row(form, "varValue")
        row(form, "varType").focus()
        await pilot.press("right")
        await pilot.pause()
        assert form.edits == {"varType": 4} and "4 string" in row_text(form, "varType")  # GS variables
        await pilot.press("right")
        await pilot.pause()
        assert form.edits == {"varType": 1} and "1 bool" in row_text(form, "varType")
        # A controller update does not overwrite the operator's edit; it shows beside it.
        form.current = {"varName": "GD002", "varType": 2, "varValue": 3.0, "varNote": ""}
        await pilot.pause()
        assert form.edits["varType"] == 1 and "was 2 int" in row_text(form, "varType")
        assert "3" in row_text(form, "varValue")


async def test_labels_follow_the_language():
    form = ParamForm(ToolParameter, fixed={"toolNum": 3})
    app = FormApp(form)
    i18n.set_language("zh")
    try:
        async with app.run_test(size=(100, 20)) as pilot:
            form.current = TOOL3
            await pilot.pause()
            assert row_text(form, "tool.note").startswith("注释")
            assert "应用" in str(form.query_one("#pf-apply").render())
    finally:
        i18n.set_language("en")
