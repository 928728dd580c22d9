"""The import layers of docs/layout.md, as import-linter contracts (pyproject.toml,
[tool.importlinter]): lcmtypes -> auvbus -> process cores -> process nodes and mains -> scenario
schema -> launcher -> CLI; the process packages independent of each other; no process package
(nor the bus library) importing auvsim. The tree is linted in-process through import-linter's
own entry point (it reads the source files; it starts no process), so an upward import or a cycle
between the layers fails this test. The second half lints small trees of our own under the same
contracts, to show the check fails on an upward import, a cycle and a process importing the
schema, and passes on the same tree without them."""
from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

import pytest
from importlinter.cli import lint_imports

REPO = Path(__file__).resolve().parents[2]
CONTRACTS = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["importlinter"]


def _lint(config: Path) -> int:
    return lint_imports(config_filename=str(config), no_cache=True, no_logo=True)


def _packages_from_the_tree(monkeypatch) -> None:
    """The linter finds each root package through the import system: a root package imported
    from elsewhere (the test folder tests/links/ is a namespace package `links` once tests/ is on
    sys.path) is set aside for the lint, so it reads the project's own."""
    for name in CONTRACTS["root_packages"]:
        module = sys.modules.get(name)
        where = [str(p) for p in (getattr(module, "__path__", None) or [])]
        if module is not None and not any(p.startswith(str(REPO)) and not p.startswith(str(REPO / "tests"))
                                          for p in where):
            for sub in [m for m in sys.modules if m == name or m.startswith(name + ".")]:
                monkeypatch.delitem(sys.modules, sub)
    monkeypatch.syspath_prepend(str(REPO))


def test_the_tree_keeps_its_layers(monkeypatch, capsys):
    monkeypatch.chdir(REPO)
    _packages_from_the_tree(monkeypatch)
    assert _lint(REPO / "pyproject.toml") == 0, capsys.readouterr().out
    out = capsys.readouterr().out
    assert "3 kept, 0 broken" in out, out


# ----------------------------------------------------------------------------- the check can fail

PREFIX = "lt_"  # the project's package names, prefixed, so the trees below do not meet the real ones


def _prefixed(name: str) -> str:
    return PREFIX + name


def _module_names() -> set[str]:
    """Every module the contracts name."""
    names = set(CONTRACTS["root_packages"])
    for contract in CONTRACTS["contracts"]:
        for layer in contract.get("layers", []):
            names.update(n.strip() for n in re.split(r"[:|]", layer))
        for key in ("modules", "source_modules", "forbidden_modules"):
            names.update(contract.get(key, []))
    return names


def _config_text() -> str:
    """The project's [tool.importlinter] with every module name prefixed."""
    def q(s: str) -> str:
        return '"' + s + '"'

    def names(items: list[str]) -> str:
        return "[" + ", ".join(q(re.sub(r"([A-Za-z_][\w.]*)", lambda m: _prefixed(m.group(1)), i)) for i in items) + "]"

    lines = ["[tool.importlinter]", f"root_packages = {names(CONTRACTS['root_packages'])}", ""]
    for c in CONTRACTS["contracts"]:
        lines += ["[[tool.importlinter.contracts]]", f"id = {q(c['id'])}", f"name = {q(c['name'])}",
                  f"type = {q(c['type'])}"]
        for key in ("layers", "modules", "source_modules", "forbidden_modules"):
            if key in c:
                lines.append(f"{key} = {names(c[key])}")
        lines.append("")
    return "\n".join(lines)


def _tree(root: Path, imports: dict[str, str]) -> Path:
    """A package tree under `root` with a module for every name the contracts use (prefixed),
    `imports` (module -> the module it imports) written in, and its pyproject.toml."""
    for name in _module_names():
        parts = _prefixed(name).split(".")
        for i in range(1, len(parts) + 1):
            pkg = root.joinpath(*parts[:i])
            pkg.mkdir(exist_ok=True)
            (pkg / "__init__.py").touch()
    for module, target in imports.items():
        init = root.joinpath(*_prefixed(module).split(".")) / "__init__.py"
        init.write_text(f"import {_prefixed(target)}\n")
    config = root / "pyproject.toml"
    config.write_text(_config_text())
    return config


ALLOWED = {"autopilot.config": "autopilot.core", "autopilot.core": "auvbus", "auvsim.launcher": "auvsim.schema",
           "auvsim.schema": "autopilot.core", "auvsim.cli": "auvsim.launcher", "auvbus": "auv"}


@pytest.mark.parametrize("bad, broken", [
    ({}, 0),  # the same tree without a bad import: every contract kept
    ({"autopilot.config": "auvsim.schema"}, 2),  # a process reading the scenario schema: upward, and into auvsim
    ({"auvbus": "autopilot.core"}, 1),  # the bus library importing a core: a cycle through the layers
    ({"auvsim.schema": "auvsim.launcher"}, 1),  # the schema importing the launcher: upward
    ({"mission_planner.node": "autopilot.node"}, 1),  # one process importing another (one layer: independence)
])
def test_the_contracts_fail_on_an_upward_import_a_cycle_or_a_process_importing_another(
        tmp_path, monkeypatch, capsys, bad, broken):
    config = _tree(tmp_path, ALLOWED | bad)
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    code = _lint(config)
    out = capsys.readouterr().out
    assert f"Contracts: {len(CONTRACTS['contracts']) - broken} kept, {broken} broken." in out, out
    assert (code == 0) == (broken == 0), out
    for source, target in bad.items():  # the report names the import that breaks them
        assert f"{_prefixed(source)} -> {_prefixed(target)} (l.1)" in out, out
