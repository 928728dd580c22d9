"""The bus contract is defined once (auvbus): no module outside the bus library assigns a nav_t
VALID_* bit or defines a wrap_angle."""
from __future__ import annotations

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SKIP = {"auvbus", "build", ".venv", ".git", "runs", "node_modules"}


def _python_files():
    for path in REPO.rglob("*.py"):
        if not SKIP.intersection(path.relative_to(REPO).parts):
            yield path


def _retyped(tree: ast.AST) -> list[str]:
    found = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name == "wrap_angle":
            found.append(f"def wrap_angle (line {node.lineno})")
        targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(
            node, ast.AnnAssign) else []
        for target in targets:
            for name in ast.walk(target):
                if isinstance(name, ast.Name) and re.fullmatch(r"_?VALID_[A-Z_]+", name.id):
                    found.append(f"{name.id} = ... (line {node.lineno})")
    return found


def test_the_scan_finds_a_retyped_constant():
    source = "VALID_DEPTH = 2\ndef wrap_angle(a):\n    return a\nA, VALID_X = 1, 2\n"
    assert sorted(_retyped(ast.parse(source))) == ["VALID_DEPTH = ... (line 1)", "VALID_X = ... (line 4)",
                                                   "def wrap_angle (line 2)"]


def test_no_module_outside_auvbus_retypes_a_valid_bit_or_wrap_angle():
    offenders = {str(p.relative_to(REPO)): found for p in _python_files()
                 if (found := _retyped(ast.parse(p.read_text(), str(p))))}
    assert offenders == {}

