"""The syntax check (protocol/jobcheck.py): each kind of problem with its line, and a clean job."""

from protocol.jobcheck import check_program
from protocol.jobedit import parse_job_listing


def problems(text: str, points=("P0001",)):
    return [(p.line, p.text) for p in check_program(parse_job_listing(text), points)]


def test_clean_job_has_no_problems():
    text = "NOP\nMOVJ P0001 VJ=10% PL=0 ACC=10 DEC=10\nWHILE I001<3\nIF I001==1\nADD I001 1\nELSE\nSET D001 1.5\nENDIF\nENDWHILE\nLABEL *A\nJUMP *A\nEND\n"
    assert problems(text) == []


def test_unbalanced_blocks_name_their_lines():
    assert problems("NOP\nIF I001==1\nTIMER T=1\nEND\n") == [(2, "IF without its ENDIF")]
    assert problems("NOP\nENDWHILE\nEND\n") == [(2, "ENDWHILE without its WHILE")]
    assert problems("NOP\nELSE\nEND\n") == [(2, "ELSE outside an IF block")]
    got = problems("NOP\nWHILE I001<3\nIF I001==1\nENDWHILE\nEND\n")
    assert got and got[0][0] == 4 and "IF of line 3" in got[0][1]


def test_jump_to_a_missing_label_and_a_double_label():
    assert problems("NOP\nJUMP *NOWHERE\nEND\n") == [(2, "JUMP *NOWHERE: the job has no LABEL *NOWHERE")]
    assert problems("NOP\nLABEL *A\nLABEL *A\nEND\n") == [(3, "LABEL *A is also on line 2")]


def test_undefined_point_but_not_a_global_one():
    text = "NOP\nMOVJ P0002 VJ=10% PL=0 ACC=10 DEC=10\nMOVJ GP0002 VJ=10% PL=0 ACC=10 DEC=10\nMOVJ P1 VJ=10% PL=0 ACC=10 DEC=10\nEND\n"
    assert problems(text) == [(2, "MOVJ to P0002: the job has no such point")]


def test_wrong_variable_types():
    got = problems("NOP\nSET I001 1.5\nSET B001 2\nAIN B001 AI#(1)\nDIN D001 IN#(1)\nMOVJ P0001 VJ=B001 PL=0 ACC=10 DEC=10\nEND\n")
    assert [ln for ln, _ in got] == [2, 3, 4, 5, 6]
    assert "int" in got[0][1] and "bool" in got[1][1]


def test_commented_lines_are_not_checked():
    assert problems("NOP\n//JUMP *X\n//IF I001==1\nEND\n") == []
