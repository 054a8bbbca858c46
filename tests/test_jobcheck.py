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


# -- codes: each problem says which it is, so the UI can say it in its language --------------------

#: A job with every kind of problem, one a line (the points it knows: P0001).
EVERY = (
    "NOP\nELSE\nENDWHILE\nWHILE I001<3\nIF I001==1\nENDWHILE\nLABEL *A\nLABEL *A\nJUMP *NOPE\n"
    "MOVJ P0009 VJ=10% PL=0 ACC=10 DEC=10\nDIN D001 IN#(1)\nAIN B001 AI#(1)\nSET I001 1.5\nSET B001 2\n"
    "SET S001 1\nSET I002 S002\nADD B002 1\nMOVJ P0001 VJ=B001 PL=0 ACC=10 DEC=10\n"
    "MOVL P0001 V=S001 PL=0 ACC=10 DEC=10\nUNTIL I001>2\nEND\n"
)


def _codes_in_source() -> set[str]:
    """Every problem code written in protocol/jobcheck.py: ``Problem(line, "code", ...)`` and the
    ``("code", {...})`` pairs of the type checks (a code no job below happens to hit counts too)."""
    import ast
    import protocol.jobcheck as mod

    tree = ast.parse(open(mod.__file__, encoding="utf-8").read())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "Problem" and len(node.args) > 1:
            if isinstance(node.args[1], ast.Constant):
                out.add(node.args[1].value)
        if isinstance(node, ast.Tuple) and len(node.elts) == 2 and isinstance(node.elts[1], ast.Dict):
            first = node.elts[0]
            if isinstance(first, ast.Constant) and isinstance(first.value, str):
                out.add(first.value)
            if isinstance(first, ast.IfExp):
                out.update(e.value for e in (first.body, first.orelse) if isinstance(e, ast.Constant))
    return out


def test_every_code_is_produced_and_has_its_english_text():
    from protocol.jobcheck import PROBLEM_TEXTS

    got = check_program(parse_job_listing(EVERY), ("P0001",))
    assert {p.code for p in got} == set(PROBLEM_TEXTS) == _codes_in_source()
    for p in got:
        assert p.text == PROBLEM_TEXTS[p.code].format(**p.args) and "{" not in p.text
    by_code = {p.code: p for p in got}
    assert by_code["no_point"].args == {"op": "MOVJ", "point": "P0009"} and by_code["no_point"].line == 10
    assert by_code["param_string"].text == "MOVL V=S001: a string variable is not a number"


def test_every_problem_and_edit_refusal_has_english_and_chinese():
    """A new code cannot ship untranslated: the editor shows chk.<code> / ed.err.<code>."""
    import screens.editor  # noqa: F401  (registers the editor's strings)
    from pendant_tui import i18n
    from protocol.jobcheck import PROBLEM_TEXTS
    from protocol.jobedit import EDIT_ERROR_TEXTS

    keys = [f"chk.{c}" for c in PROBLEM_TEXTS] + [f"ed.err.{c}" for c in EDIT_ERROR_TEXTS]
    missing = [k for k in keys if not all(i18n.STRINGS.get(k, ("", "")))]
    assert missing == []
    # the Chinese takes the same arguments as the English
    got = check_program(parse_job_listing(EVERY), ("P0001",))
    for p in got:
        zh = i18n.t_in("zh", f"chk.{p.code}", **p.args)
        assert "{" not in zh and all(str(v) in zh for v in p.args.values()), (p.code, zh)
