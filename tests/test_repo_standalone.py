"""The repository stands alone: no file points at documents outside the clone or at one machine's paths."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SKIP_DIRS = {".git", ".venv", "venv", "__pycache__", ".pytest_cache", ".mypy_cache", ".ruff_cache", "node_modules",
             "build", "dist"}
TEXT_SUFFIXES = {".py", ".md", ".toml", ".json", ".tcss", ".txt", ".cfg", ".ini", ".yml", ".yaml", ".sh", ".svg"}

#: absolute paths that exist on one machine only (a developer's checkout, a home directory)
MACHINE_PATH = re.compile(r"(?<![\w.~-])/(?:work|root|home|Users|mnt|opt|srv)/[\w.-]")
#: the notes and the specification this project was started from live beside a checkout, not in it
OUTSIDE = re.compile(r"\.\./shared\b|\bshared/protocol|protocol-notes\.md|protocol-spec\.txt|rtl2403-notes|"
                     r"(?<![\w/-])design\.md")
#: a Markdown file named in the text: it must be one of ours
MD_NAME = re.compile(r"(?<![\w/.:-])((?:[\w.-]+/)*[\w.-]+\.md)\b")


def repo_files() -> list[Path]:
    out = []
    for p in REPO.rglob("*"):
        rel = p.relative_to(REPO)
        if any(part in SKIP_DIRS or part.endswith(".egg-info") for part in rel.parts):
            continue
        if p.is_file() and p.suffix in TEXT_SUFFIXES and p != Path(__file__).resolve():
            out.append(p)
    return out


def offending_lines(pattern: re.Pattern) -> list[str]:
    bad = []
    for p in repo_files():
        try:
            text = p.read_text("utf-8")
        except (UnicodeDecodeError, OSError):
            continue
        for n, line in enumerate(text.splitlines(), 1):
            if pattern.search(line):
                bad.append(f"{p.relative_to(REPO)}:{n}: {line.strip()[:120]}")
    return bad


def test_the_scan_sees_the_repository():
    names = {str(p.relative_to(REPO)) for p in repo_files()}
    assert {"README.md", "docs/protocol.md", "pendant_tui/store.py", "tools/build_catalog.py"} <= names


def test_no_machine_paths():
    assert offending_lines(MACHINE_PATH) == []


def test_no_references_to_documents_outside_the_clone():
    assert offending_lines(OUTSIDE) == []


def test_every_markdown_file_named_is_in_the_repository():
    ours = {p.relative_to(REPO).as_posix() for p in REPO.rglob("*.md") if ".git" not in p.parts}
    basenames = {Path(x).name for x in ours}
    missing = []
    for p in repo_files():
        text = p.read_text("utf-8", errors="replace")
        for n, line in enumerate(text.splitlines(), 1):
            for m in MD_NAME.finditer(line):
                name = m.group(1)
                here = (p.parent / name).resolve()
                if name in ours or here.is_file() or ("/" not in name and name in basenames):
                    continue
                missing.append(f"{p.relative_to(REPO)}:{n}: {name}")
    assert missing == []


def test_the_checks_catch_what_they_are_for():
    """The patterns themselves: each flags the kind of line it exists for, and lets ours pass."""
    assert MACHINE_PATH.search('SPEC = Path("/work/shared/protocol-spec.txt")')
    assert MACHINE_PATH.search("see /home/alice/notes") and MACHINE_PATH.search("/root/.cache/x")
    assert not MACHINE_PATH.search("~/.local/share/pendant and /tmp/x and docs/work/x")
    assert OUTSIDE.search("SPEC defaults to ``../shared/protocol-spec.txt``")
    assert OUTSIDE.search("(protocol-notes.md: MOVJ 1)") and OUTSIDE.search("Safety hooks (design.md):")
    assert not OUTSIDE.search("docs/protocol.md and docs/architecture.md")
    assert [m.group(1) for m in MD_NAME.finditer("see docs/protocol.md#jog and README.md")] == ["docs/protocol.md", "README.md"]
