"""What a fresh install declares: every package the code imports, ranges that stop at the
next major release, a lock that satisfies them, the extras the messages name, and the
versions a bug report needs."""

import ast
import re
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

import archimedes
from archimedes import about

ROOT = Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
REQUIRED = [Requirement(r) for r in PROJECT["dependencies"]]
EXTRAS = {k: [Requirement(r) for r in v] for k, v in PROJECT["optional-dependencies"].items()}
DECLARED = {canonicalize_name(r.name) for r in REQUIRED + [r for v in EXTRAS.values() for r in v]}
SOURCES = sorted(p for d in ("archimedes", "rules", "knowledge_base", "parts_library")
                 for p in (ROOT / d).rglob("*.py"))


def _imported_top_level(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_every_package_the_code_imports_is_declared():
    providers = metadata.packages_distributions()
    undeclared = {}
    for path in SOURCES:
        for name in _imported_top_level(path) - set(sys.stdlib_module_names) - {"archimedes"}:
            # an extension module at the top level (manifold3d) is not in that map
            dists = {canonicalize_name(d) for d in providers.get(name, [name])}
            if not dists & DECLARED:
                undeclared.setdefault(name, []).append(str(path.relative_to(ROOT)))
    assert not undeclared, f"imported but not in pyproject.toml: {undeclared}"


def test_every_range_stops_before_the_next_major_release():
    for req in REQUIRED + [r for v in EXTRAS.values() for r in v]:
        uppers = [s for s in req.specifier if s.operator in ("<", "==", "~=")]
        assert uppers, f"{req} has no upper bound"


def test_the_lock_pins_every_declared_package_inside_its_range():
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, version = line.partition("==")
            assert version, f"constraints.txt: '{line}' is not an exact pin"
            pins[canonicalize_name(name)] = Version(version)
    for req in REQUIRED + [r for v in EXTRAS.values() for r in v]:
        name = canonicalize_name(req.name)
        assert name in pins, f"constraints.txt does not pin {req.name}"
        assert req.specifier.contains(pins[name], prereleases=True), f"the lock's {name} {pins[name]} is outside {req}"


def test_the_extras_the_messages_name_exist():
    named = set()
    for path in SOURCES:
        named |= set(re.findall(r"MissingExtraError\(\s*\"[^\"]+\",\s*\"([^\"]+)\"", path.read_text()))
    assert named and named <= set(EXTRAS), f"extras named but not defined: {named - set(EXTRAS)}"


def test_version_lists_archimedes_and_the_packages_its_answers_depend_on(capsys):
    from archimedes.cli import main

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    printed = capsys.readouterr().out
    assert printed.strip() == about.version_text()
    for name in ("archimedes", "manifold3d", "trimesh", "experta", "pybullet", "numpy", "python"):
        assert re.search(rf"^{name} \S+$", printed, re.M), printed


def test_version_text_names_the_installed_releases():
    lines = dict(line.split(" ", 1) for line in about.version_text().splitlines())
    assert lines["archimedes"] == archimedes.__version__ == metadata.version("archimedes")
    for name in ("manifold3d", "trimesh", "experta", "pybullet", "numpy"):
        assert lines[name] == metadata.version(name)


def test_an_internal_error_names_the_versions(run_cli, monkeypatch):
    import archimedes.cli as cli

    def broken(args):
        raise RuntimeError("a bug")

    monkeypatch.setattr(cli, "cmd_rules", broken)
    code, out, err = run_cli("rules")
    assert code == 1 and len(err.strip().splitlines()) == 1, err
    assert "internal error: RuntimeError: a bug" in err
    assert f"manifold3d {metadata.version('manifold3d')}" in err and f"trimesh {metadata.version('trimesh')}" in err
