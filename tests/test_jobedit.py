"""protocol.jobedit: listing diff -> edit words, their inverse, and the strict listing parser (no I/O)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import protocol.jobedit as jobedit
from protocol.instructions import Instruction, ListingError
from protocol.jobedit import (
    Edit,
    EditError,
    apply_edits,
    diff_listing,
    format_listing,
    invert,
    job_file_listing,
    job_instructions,
    parse_job_listing,
    same_listing,
)

POOL_TEXT = [
    "MOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10",
    "MOVJ P0001 VJ=20% PL=0 ACC=10 DEC=10",
    "MOVL P0002 V=200mm/s PL=0 ACC=20 DEC=20",
    "TIMER T=0.5",
    "DOUT OT#(3) ON",
    "//DOUT OT#(3) ON",
    "WAIT IN#(2)=ON T=1.0",
    "SET I001 3",
    "CMDNOTE hello",
]
POOL = [Instruction.from_listing(t) for t in POOL_TEXT]
listings = st.lists(st.sampled_from(range(len(POOL))), max_size=14).map(lambda ix: [POOL[i] for i in ix])


def levenshtein(a, b) -> int:
    """Reference: the full table, no shortcuts."""
    ka = [jobedit.instruction_key(x) for x in a]
    kb = [jobedit.instruction_key(x) for x in b]
    prev = list(range(len(kb) + 1))
    for i in range(1, len(ka) + 1):
        cur = [i] + [0] * len(kb)
        for j in range(1, len(kb) + 1):
            cur[j] = min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (ka[i - 1] != kb[j - 1]))
        prev = cur
    return prev[-1]


def controller_apply(old, edits):
    """Apply the payloads as a controller would (line pos, NOP = 1), independent of apply_edits."""
    lines = ["NOP", *(i.to_listing(lossless=True) for i in old), "END"]
    for e in edits:
        p = e.payload()
        pos = p["pos"]
        if e.word == "JOB_INSERT_INSTR":
            lines.insert(pos - 1, Instruction.inbound(p["cmd"]).to_listing(lossless=True))
        elif e.word == "JOB_MODIFY_INSTR":
            assert 2 <= pos < len(lines)
            lines[pos - 1] = Instruction.inbound(p["cmd"]).to_listing(lossless=True)
        else:
            assert e.word == "JOB_ERASE_INSTR" and 2 <= pos < len(lines)
            del lines[pos - 1]
    return lines


@settings(max_examples=300, deadline=None)
@given(listings, listings)
def test_edits_turn_old_into_new_and_the_inverse_restores_old(old, new):
    edits = diff_listing(old, new)
    assert same_listing(apply_edits(old, edits), new)
    assert same_listing(apply_edits(apply_edits(old, edits), invert(edits)), old)
    # every edit's ``previous`` is what its line holds when it applies (the editor applies strictly)
    assert same_listing(apply_edits(apply_edits(old, edits, strict=True), invert(edits), strict=True), old)
    # the payloads, applied line by line as the controller counts them, give the same listing
    assert controller_apply(old, edits) == ["NOP", *(i.to_listing(lossless=True) for i in new), "END"]
    assert controller_apply(new, invert(edits)) == ["NOP", *(i.to_listing(lossless=True) for i in old), "END"]


@settings(max_examples=300, deadline=None)
@given(listings, listings)
def test_the_sequence_is_the_smallest_and_never_longer_than_rewriting_everything(old, new):
    edits = diff_listing(old, new)
    assert len(edits) == levenshtein(old, new)
    assert len(edits) <= len(old) + len(new)
    assert len(invert(edits)) == len(edits)


@settings(max_examples=100, deadline=None)
@given(listings, listings)
def test_over_the_band_budget_the_fallback_is_still_correct(old, new):
    saved = jobedit.BAND_BUDGET
    jobedit.BAND_BUDGET = 1  # every non-trivial middle takes the difflib script
    try:
        edits = diff_listing(old, new)
    finally:
        jobedit.BAND_BUDGET = saved
    assert same_listing(apply_edits(old, edits), new)
    assert same_listing(apply_edits(new, invert(edits)), old)
    assert len(edits) <= len(old) + len(new)


def test_identical_listings_need_no_edit():
    assert diff_listing(POOL, list(POOL)) == []


def test_unchanged_lines_are_kept_and_a_modify_keeps_the_instruction_type():
    old = parse_job_listing("NOP\nMOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10\nTIMER T=0.5\nDOUT OT#(3) ON\nEND\n")
    new = parse_job_listing("NOP\nMOVJ P0001 VJ=20% PL=0 ACC=10 DEC=10\nDOUT OT#(3) ON\nWAIT IN#(2)=ON T=1.0\nEND\n")
    edits = diff_listing(old, new)
    assert [(e.op, e.line) for e in edits] == [("insert", 5), ("delete", 3), ("modify", 2)]
    assert edits[2].instruction.to_listing() == "MOVJ P0001 VJ=20% PL=0 ACC=10 DEC=10"
    assert edits[0].payload()["pos"] == 5 and edits[0].word == "JOB_INSERT_INSTR"
    assert edits[1].payload() == {"pos": 3}


def test_a_long_job_with_a_few_edits_is_diffed_exactly():
    old = [POOL[i % len(POOL)] for i in range(3000)]
    new = list(old)
    new[10] = POOL[3] if old[10] is not POOL[3] else POOL[4]
    del new[1500]
    new.insert(2900, POOL[0])
    edits = diff_listing(old, new)
    assert len(edits) <= 3
    assert same_listing(apply_edits(old, edits), new)


def test_edits_on_lines_that_do_not_exist_are_refused():
    with pytest.raises(EditError, match="line 5"):
        apply_edits(POOL[:2], [Edit("delete", 5)])
    with pytest.raises(EditError, match="insert at line 9"):
        apply_edits(POOL[:2], [Edit("insert", 9, POOL[0])])
    with pytest.raises(ValueError, match="line 1 is NOP"):
        Edit("delete", 1)
    with pytest.raises(ValueError, match="cannot be inverted"):
        Edit("delete", 2).inverse()


def test_strict_edits_refuse_a_line_that_is_no_longer_what_they_took_away():
    # the job changed since the edit was made (an undo after a reload, a form opened before it)
    edit = Edit("modify", 2, POOL[3], previous=POOL[0])
    assert same_listing(apply_edits(POOL[1:3], [edit]), [POOL[3], POOL[2]])  # not strict: as before
    with pytest.raises(EditError, match=r"modify of line 2: the line is now .*MOVJ P0001 VJ=20%.*the job changed"):
        apply_edits(POOL[1:3], [edit], strict=True)
    with pytest.raises(EditError, match="delete of line 3"):
        apply_edits(POOL[:3], [Edit("delete", 3, previous=POOL[0])], strict=True)
    assert same_listing(apply_edits(POOL[:3], [edit], strict=True), [POOL[3], *POOL[1:3]])


@pytest.mark.parametrize(
    "text, where, reason",
    [
        ("", "line 1", "empty"),
        ("MOVJ P0001 VJ=10%\nEND\n", "line 1", "starts with NOP"),
        ("NOP\nTIMER T=1.0\n", "line 2", "missing END"),
        ("NOP\nTIMER T=1.0\n\n; a comment\n", "line 2", "missing END"),
        ("NOP\n\nFOO 3\nEND\n", "line 3", "unknown instruction 'FOO'"),
        ("NOP\nTIMER T=abc\nEND\n", "line 2", "time: must be a number"),
        ("NOP\nMOVJ P0001 VJ=1O% PL=0\nEND\n", "line 2", "not a number and not a variable name"),
        ("NOP\nDOUT 3 ON\nEND\n", "line 2", "expected a port"),
        ("NOP\nEND\nTIMER T=1.0\nEND\n", "line 2", "END may only be"),
    ],
)
def test_parse_errors_name_the_line_and_the_reason(text, where, reason):
    with pytest.raises(ListingError) as err:
        parse_job_listing(text)
    assert str(err.value).startswith(where + ":")
    assert reason in str(err.value)
    assert "\n" not in str(err.value)


def test_format_and_parse_round_trip_and_job_files():
    text = format_listing(POOL)
    assert same_listing(parse_job_listing(text), POOL)
    job = (
        "; pendant job file - format: docs/job-format.md\nJOB Q1\nROBOT 1\n/INST\n" + text
        + '/POS\nP0001 = {"ctype":0,"data":[0,0,0,0,0,0]}\n/VAR\nI001 = 3\n'
    )
    assert job_file_listing(job.encode()) == text
    assert same_listing(job_instructions(job.encode()), POOL)
    assert same_listing(job_instructions("TIMER T=0.5\n"), [POOL[3]])  # a bare listing
    with pytest.raises(ListingError, match="not UTF-8"):
        job_instructions(b"\xff\xfe\x00")


def test_variables_are_not_number_typos():
    (ins,) = parse_job_listing("NOP\nMOVL P0002 V=D001mm/s PL=I002 ACC=20 DEC=20\nEND\n")
    assert ins.ParaV.varname == "D001" and ins.ParaPL.varname == "I002"


def test_edit_errors_carry_a_code_and_params_and_keep_their_english():
    from protocol.jobedit import EDIT_ERROR_TEXTS

    old = parse_job_listing("NOP\nTIMER T=1\nEND\n")
    was = parse_job_listing("NOP\nTIMER T=2\nEND\n")[0]
    cases = [
        ([Edit("insert", 9, old[0])], "insert_beyond", {"line": 9, "last": 3}),
        ([Edit("delete", 5)], "delete_no_line", {"line": 5}),
        ([Edit("modify", 2, old[0], was)], "modify_changed", {"line": 2, "now": "TIMER T=1.0", "was": "TIMER T=2.0"}),
    ]
    for edits, code, params in cases:
        with pytest.raises(EditError) as info:
            apply_edits(old, edits, strict=True)
        assert (info.value.code, info.value.params) == (code, params)
        assert str(info.value) == EDIT_ERROR_TEXTS[code].format(**params)


def test_check_instructions_refuses_what_the_listing_would_not_read_back():
    from protocol.jobedit import check_instructions

    typo = Instruction.from_listing("MOVJ P0001 VJ=1O% PL=0 ACC=10 DEC=10")  # letter O: a "variable" 1O
    with pytest.raises(ListingError, match=r"line 5: MOVJ VJ=1O: not a number"):
        check_instructions([typo], [5])
    check_instructions([Instruction.from_listing("MOVJ P0001 VJ=I001 PL=0 ACC=10 DEC=10")])
