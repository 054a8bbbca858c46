"""Every UI string registered into pendant_tui/i18n.py (by the app, its pages, domains and widgets)
has its English and its Chinese, and the Chinese uses no placeholder the English lacks (the
callers pass the English one's arguments: an extra one would show as ``{name}``)."""

from __future__ import annotations

import importlib
import pkgutil
import string


def _load_everything():
    import pendant_tui.app  # noqa: F401
    import pendant_tui.domains
    import pendant_tui.widgets
    import screens

    for pkg in (screens, pendant_tui.domains, pendant_tui.widgets):
        for m in pkgutil.iter_modules(pkg.__path__):
            importlib.import_module(f"{pkg.__name__}.{m.name}")
    from pendant_tui import i18n

    return i18n.STRINGS


def _fields(text: str) -> set[str]:
    return {f for _, f, _, _ in string.Formatter().parse(text) if f}


def test_every_string_has_both_languages_and_matching_placeholders():
    strings = _load_everything()
    assert len(strings) > 500  # the pages registered theirs
    empty = [k for k, (en, zh) in strings.items() if not en or not zh]
    extra = [k for k, (en, zh) in strings.items() if not _fields(zh) <= _fields(en)]
    assert empty == [] and extra == []


def test_every_job_name_refusal_is_said_in_both_languages():
    """The protocol names why a job name is refused by code; the Programs page says each in the UI's
    language (the Chinese UI showed the English reason)."""
    from pendant_tui import i18n
    from protocol.models.jobs import NAME_PROBLEM_TEXTS, job_name_refusal
    from screens.programs import ProgramsPage

    samples = {"": "empty", "a/b": "path", "x\x01y": "control", "a": "length", "1abc": "first", "ab c": "char"}
    assert {job_name_refusal(n)[0] for n in samples} == set(NAME_PROBLEM_TEXTS) == set(samples.values())
    try:
        for name, code in samples.items():
            i18n.set_language("en")
            en = ProgramsPage.name_check(name + ".JBR")
            i18n.set_language("zh")
            zh = ProgramsPage.name_check(name + ".JBR")
            assert en == NAME_PROBLEM_TEXTS[code].format(**job_name_refusal(name)[1])
            assert zh != en and any("\u4e00" <= c <= "\u9fff" for c in zh), (code, zh)
        assert ProgramsPage.name_check("Q1.JBR") is None
    finally:
        i18n.set_language("en")
