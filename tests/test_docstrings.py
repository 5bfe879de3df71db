"""Every public function of the library documents its parameters (numpydoc ``Parameters`` sections).

Ruff's D1 rules check that docstrings exist; its argument check (D417) knows only the Google style,
so this test checks the numpydoc sections the project writes: each parameter of a public function
or method is named in its ``Parameters`` section.  ``cli/`` is exempt: a command's docstring is its
``--help`` text, and typer documents the options.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "orthosis_cli"


def _documented(doc: str) -> set[str]:
    """The names a docstring's Parameters section describes (``a, b : type`` lines)."""
    m = re.search(r"\nParameters\n-+\n(.*?)(?:\n[A-Z][a-z]+\n-+\n|\Z)", "\n" + doc, re.S)
    if m is None:
        return set()
    names: set[str] = set()
    for line in m.group(1).splitlines():
        if line and not line.startswith(" "):
            names.update(n.strip().lstrip("*") for n in line.split(":")[0].split(","))
    return names


def _undocumented_in(source: str, rel: str) -> list[str]:
    """``file:line name: missing parameters`` for each public function of ``source``."""
    bad = []

    def visit(node: ast.AST, prefix: str, in_class: bool) -> None:
        for n in getattr(node, "body", []):
            if isinstance(n, ast.ClassDef) and not n.name.startswith("_"):
                visit(n, n.name + ".", True)
            if not isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef) or n.name.startswith("_"):
                continue
            if any(isinstance(d, ast.Name) and d.id == "property" for d in n.decorator_list):
                continue
            args = [a.arg for a in n.args.posonlyargs + n.args.args + n.args.kwonlyargs]
            if in_class and args and args[0] in ("self", "cls"):
                args = args[1:]
            args += [a.arg for a in (n.args.vararg, n.args.kwarg) if a is not None]
            missing = set(args) - _documented(ast.get_docstring(n) or "")
            if missing:
                bad.append(f"{rel}:{n.lineno} {prefix}{n.name}: {', '.join(sorted(missing))}")

    visit(ast.parse(source), "", False)
    return bad


def _undocumented_parameters() -> list[str]:
    bad = []
    for f in sorted(PACKAGE.rglob("*.py")):
        rel = f.relative_to(PACKAGE.parent).as_posix()
        if "/cli/" in rel or any(p.startswith("_") and p != "__init__.py" for p in f.relative_to(PACKAGE).parts):
            continue
        bad += _undocumented_in(f.read_text(encoding="utf-8"), rel)
    return bad


def test_the_check_finds_a_parameter_missing_from_its_section() -> None:
    src = (
        "def f(a, b, *rest):\n"
        '    """Doc.\n\n    Parameters\n    ----------\n    a : int\n        A.\n\n'
        '    Returns\n    -------\n    b : int\n        Not a parameter entry.\n    """\n'
        "class C:\n"
        "    def m(self, x):\n"
        '        """Doc."""\n'
        "    def _private(self, y):\n"
        "        pass\n"
    )
    assert _undocumented_in(src, "m.py") == ["m.py:1 f: b, rest", "m.py:15 C.m: x"]


def test_every_public_function_names_each_parameter_in_its_parameters_section() -> None:
    bad = _undocumented_parameters()
    assert not bad, f"{len(bad)} public functions leave parameters undocumented:\n" + "\n".join(bad)
