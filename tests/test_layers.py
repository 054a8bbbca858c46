"""Layer rules as a test (docs/architecture.md "Layers"): who may import what.

Every ``.py`` file of ``protocol/``, ``pendant_tui/`` and ``screens/`` is parsed with ``ast`` (never
imported), so an import inside a function counts as much as one at the top, and so does
``importlib.import_module("literal")``. Relative imports are resolved against the file's package.
An import under ``if TYPE_CHECKING:`` runs never; only the rules that say so let it pass.

The checker is tested on a planted tree first (it must see each kind of violation), then run on
the repository.
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("protocol", "pendant_tui", "screens")
SOCKETS = ("socket", "ssl", "socketserver", "asyncio.streams")
UI = ("textual", "rich")


@dataclass(frozen=True)
class Import:
    module: str  # absolute dotted name
    line: int
    type_checking: bool  # under ``if TYPE_CHECKING:``: never run


@dataclass(frozen=True)
class Rule:
    why: str
    files: str  # a package dir or one file, relative to the root ("pendant_tui/widgets")
    forbid: tuple[str, ...] = ()  # these modules and everything under them
    allow_only: tuple[str, ...] | None = None  # if set: only these (and the standard library)
    typing_ok: tuple[str, ...] = ()  # forbidden at run time, fine under TYPE_CHECKING

    def applies(self, rel: str) -> bool:
        return rel == self.files or rel.startswith(self.files.rstrip("/") + "/")

    def broken_by(self, imp: Import, allowed_extra: tuple[str, ...]) -> bool:
        if imp.type_checking and _under(imp.module, self.typing_ok):
            return False
        if _under(imp.module, self.forbid):
            return True
        if self.allow_only is not None:
            top = imp.module.split(".")[0]
            if top in sys.stdlib_module_names:
                return False
            return not _under(imp.module, self.allow_only + allowed_extra)
        return False


def _under(module: str, prefixes: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


def module_name(root: Path, path: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_package(root: Path, dotted: str) -> bool:
    return (root.joinpath(*dotted.split(".")) / "__init__.py").is_file()


def imports_of(root: Path, path: Path) -> list[Import]:
    """Every module ``path`` imports, wherever in the file, as absolute names."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    me = module_name(root, path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    found: list[Import] = []

    def resolve(level: int, module: str | None) -> str:
        if level == 0:
            return module or ""
        base = package.split(".")
        base = base[: len(base) - (level - 1)] if level > 1 else base
        return ".".join([*base, *([module] if module else [])])

    def visit(node: ast.AST, typing_only: bool) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.body:
                visit(child, True)
            for child in node.orelse:
                visit(child, typing_only)
            return
        if isinstance(node, ast.Import):
            for alias in node.names:
                found.append(Import(alias.name, node.lineno, typing_only))
        elif isinstance(node, ast.ImportFrom):
            base = resolve(node.level, node.module)
            if _is_package(root, base):  # ``from pkg import mod``: the submodules are what is imported
                for alias in node.names:
                    found.append(Import(f"{base}.{alias.name}" if alias.name != "*" else base, node.lineno, typing_only))
            else:
                found.append(Import(base, node.lineno, typing_only))
        elif isinstance(node, ast.Call) and _call_name(node.func) in ("import_module", "__import__") and node.args:
            arg = node.args[0]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                name = arg.value
                if name.startswith("."):
                    dots = len(name) - len(name.lstrip("."))
                    name = resolve(dots, name.lstrip(".") or None)
                found.append(Import(name, node.lineno, typing_only))
        for child in ast.iter_child_nodes(node):
            visit(child, typing_only)

    visit(tree, False)
    return found


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _call_name(func: ast.expr) -> str:
    if isinstance(func, ast.Name):
        return func.id
    if isinstance(func, ast.Attribute):
        return func.attr
    return ""


RULES = (
    Rule("protocol/ knows nothing of the app, the pages or the UI toolkit", "protocol", forbid=("pendant_tui", "screens", *UI)),
    # The simulator: the standard library, protocol/ and what protocol/ itself is built on (pydantic...).
    Rule("the simulator imports only protocol/ (and the standard library)", "pendant_tui/simulator",
         allow_only=("protocol", "pendant_tui.simulator")),
    Rule("a widget is set from state by its page: never the store, a domain, the client or the app", "pendant_tui/widgets",
         forbid=("pendant_tui.store", "pendant_tui.domains", "pendant_tui.app", "protocol.client", "protocol.filetransfer", *SOCKETS)),
    Rule("a page reads the store and calls intents: never the client or sockets, nor the app (it imports the pages)", "screens",
         forbid=("protocol.client", "protocol.filetransfer", "pendant_tui.app", *SOCKETS)),
    Rule("a domain reaches the controller only through the core, and knows nothing of the UI", "pendant_tui/domains",
         forbid=("protocol.client", "pendant_tui.store", "pendant_tui.app", "pendant_tui.widgets", "screens", *UI, *SOCKETS),
         typing_ok=("pendant_tui.store",)),
    Rule("the state types widgets import are types only", "pendant_tui/state.py", allow_only=()),
)


def python_files(root: Path) -> list[Path]:
    return sorted(p for pkg in PACKAGES if (root / pkg).is_dir() for p in (root / pkg).rglob("*.py"))


def third_party_of(root: Path, package: str) -> tuple[str, ...]:
    """Top-level names ``package`` imports that are neither the standard library nor ours (nor
    what the ``protocol/`` rule forbids it: a violation there is no licence for the simulator)."""
    tops = {
        imp.module.split(".")[0]
        for p in python_files(root)
        if p.relative_to(root).parts[0] == package
        for imp in imports_of(root, p)
    }
    ours = (*PACKAGES, *RULES[0].forbid)
    return tuple(sorted(t for t in tops if t and t not in sys.stdlib_module_names and not _under(t, ours)))


def violations(root: Path) -> list[str]:
    """``"file:line: imports X: why"`` for every import that breaks a rule."""
    extra = third_party_of(root, "protocol")  # what the simulator may use through protocol/ anyway
    out = []
    for path in python_files(root):
        rel = path.relative_to(root).as_posix()
        rules = [r for r in RULES if r.applies(rel)]
        if not rules:
            continue
        for imp in imports_of(root, path):
            for r in rules:
                if r.broken_by(imp, extra if r.allow_only else ()):
                    out.append(f"{rel}:{imp.line}: imports {imp.module}: {r.why}")
    return out


# ---------------------------------------------------------------------------- the checker itself
PLANTED = {
    "protocol/__init__.py": "",
    "protocol/frames.py": "import json\nfrom pydantic import BaseModel\n",
    "protocol/bad.py": "def helper():\n    from rich.text import Text\n    return Text\n",
    "pendant_tui/__init__.py": "",
    "pendant_tui/store.py": "",
    "pendant_tui/state.py": "import enum\n",
    "pendant_tui/app.py": "",
    "pendant_tui/widgets/__init__.py": "",
    "pendant_tui/widgets/good.py": "from ..state import StoreState\nfrom .. import i18n\n",
    "pendant_tui/widgets/bad.py": "from ..store import StoreState\n",
    "pendant_tui/simulator/__init__.py": "",
    "pendant_tui/simulator/good.py": "import json\nfrom protocol.frames import x\nfrom pydantic import ValidationError\nfrom . import other\n",
    "pendant_tui/simulator/bad.py": "import numpy\nfrom .. import app\n",
    "pendant_tui/domains/__init__.py": "",
    "pendant_tui/domains/good.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..store import Store\n",
    "pendant_tui/domains/bad.py": "from ..store import Store\nclass D:\n    async def run(self):\n        from protocol.client import ControllerClient\n",
    "screens/__init__.py": "",
    "screens/good.py": "from pendant_tui.state import Conn\nfrom textual.widgets import Static\n",
    "screens/bad.py": "import importlib\ndef f():\n    import socket\n    return importlib.import_module('protocol.client')\n"
    "def g():\n    from pendant_tui import app as app_module\n",
}


@pytest.fixture
def planted(tmp_path: Path) -> Path:
    for rel, text in PLANTED.items():
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text, encoding="utf-8")
    return tmp_path


def test_the_checker_sees_each_planted_violation_and_nothing_else(planted):
    found = {v.split(": imports ")[0] + " " + v.split(": imports ")[1].split(":")[0] for v in violations(planted)}
    assert found == {
        "protocol/bad.py:2 rich.text",  # a function-level import counts
        "pendant_tui/widgets/bad.py:1 pendant_tui.store",  # relative, resolved
        "pendant_tui/simulator/bad.py:1 numpy",  # not protocol/'s own dependency
        "pendant_tui/simulator/bad.py:2 pendant_tui.app",  # ``from .. import app``
        "pendant_tui/domains/bad.py:1 pendant_tui.store",  # at run time (TYPE_CHECKING is fine)
        "pendant_tui/domains/bad.py:4 protocol.client",
        "screens/bad.py:3 socket",
        "screens/bad.py:4 protocol.client",  # importlib.import_module("...")
        "screens/bad.py:6 pendant_tui.app",
    }


def test_relative_imports_resolve_against_the_package(planted):
    mods = [i.module for i in imports_of(planted, planted / "pendant_tui/widgets/good.py")]
    assert mods == ["pendant_tui.state", "pendant_tui.i18n"]
    mods = [i.module for i in imports_of(planted, planted / "pendant_tui/simulator/good.py")]
    assert mods == ["json", "protocol.frames", "pydantic", "pendant_tui.simulator.other"]


def test_the_simulator_may_use_only_what_protocol_is_built_on(planted):
    assert third_party_of(planted, "protocol") == ("pydantic",)
    (planted / "protocol/frames.py").write_text("import json\n", encoding="utf-8")
    assert "pendant_tui/simulator/good.py:3: imports pydantic" in "\n".join(violations(planted))


# ---------------------------------------------------------------------------- the repository
def test_the_scan_sees_the_repository():
    files = python_files(ROOT)
    assert len(files) > 50
    base = [i.module for i in imports_of(ROOT, ROOT / "screens/base.py")]
    assert "pendant_tui.widgets" in base or any(m.startswith("pendant_tui.widgets") for m in base)
    assert every_rule_has_files(ROOT)


def every_rule_has_files(root: Path) -> bool:
    rels = [p.relative_to(root).as_posix() for p in python_files(root)]
    return all(any(r.applies(rel) for rel in rels) for r in RULES)


def test_the_repository_keeps_its_layers():
    found = violations(ROOT)
    assert found == [], "layer rules broken (docs/architecture.md):\n" + "\n".join(found)
