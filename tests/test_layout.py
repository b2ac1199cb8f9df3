"""The package layout follows the method: a stage imports only stages earlier in swarmplan_cli/__init__.py's list."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "swarmplan_cli"

#: The stages each stage may import (besides itself): earlier ones, as swarmplan_cli/__init__.py lists them.
BELOW = {
    "util": set(),
    "geometry": {"util"},
    "scenario": {"util", "geometry"},
    "roadmap": {"util", "geometry", "scenario"},
    "safety": {"util", "geometry", "scenario"},
    "search": {"util"},
    "fleet": {"util", "geometry", "scenario", "roadmap", "safety", "search"},
    "output": {"util", "geometry", "scenario"},
    "check": {"util", "geometry", "scenario", "roadmap", "safety", "search", "fleet", "output"},
    # capacity studies plan (fleet) and validate (check) many drawn fleets: above both
    "study": {"util", "geometry", "scenario", "roadmap", "safety", "search", "fleet", "output", "check"},
}
#: The validator checks plans independently of the planner: it reads the scenario and its geometry only.
VALIDATOR = {"util", "geometry", "scenario"}


def _stage_imports(path: Path) -> set[str]:
    """The stages a module imports, at its top or inside functions."""
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    here = ["swarmplan_cli", *parts[:-1]]  # the package the module is in
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[: len(here) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
                names = [mod] if node.module else [f"{mod}.{a.name}" for a in node.names]
            else:
                names = [node.module or ""]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        for name in names:
            bits = name.split(".")
            if bits[0] == "swarmplan_cli" and len(bits) > 1:
                found.add(bits[1])
    return found


def _cross_stage_imports(path: Path):
    """``(module, names)`` of every import from another stage, as absolute dotted names."""
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    here = ["swarmplan_cli", *parts[:-1]]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = here[: len(here) - (node.level - 1)]
            mod = ".".join(base + ([node.module] if node.module else []))
            if mod.split(".")[:2] != here[:2]:
                yield mod, [a.name for a in node.names]


def _modules(stage: str):
    return sorted((PACKAGE / stage).rglob("*.py"))


def test_every_stage_is_listed():
    stages = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()}
    assert stages == set(BELOW)


@pytest.mark.parametrize("stage", sorted(BELOW))
def test_a_stage_imports_only_earlier_stages(stage):
    for path in _modules(stage):
        wrong = _stage_imports(path) - BELOW[stage] - {stage}
        assert not wrong, f"{path.relative_to(PACKAGE)} imports {sorted(wrong)}, not earlier than its stage {stage}"


@pytest.mark.parametrize("stage", sorted(BELOW))
def test_other_stages_are_used_through_their_faces(stage):
    for path in _modules(stage):
        for mod, names in _cross_stage_imports(path):
            assert mod.count(".") == 1 or mod == "swarmplan_cli.util.lazy", (
                f"{path.relative_to(PACKAGE)} imports {names} from {mod}: use the package's face")
            assert not [n for n in names if n.startswith("_")], f"{path.relative_to(PACKAGE)} imports private {names}"


def test_the_validator_knows_no_planner():
    validator = [p for p in _modules("check") if "regress" not in p.relative_to(PACKAGE / "check").as_posix()]
    assert validator
    for path in validator:
        wrong = _stage_imports(path) - VALIDATOR - {"check"}
        assert not wrong, f"{path.relative_to(PACKAGE)} imports {sorted(wrong)}: the validator must not use the planner"


@pytest.mark.parametrize("stage", sorted(BELOW))
def test_each_public_name_is_where_the_face_says(stage):
    pkg = importlib.import_module(f"swarmplan_cli.{stage}")
    assert pkg.__doc__ and len(pkg.__doc__.strip().splitlines()) >= 3, f"{stage} states no public face"
    for name in pkg.__all__:
        assert getattr(pkg, name) is not None


def test_loading_a_scenario_pulls_in_no_compiled_or_plotting_code():
    code = ("import sys, swarmplan_cli.cli, swarmplan_cli.scenario as s, swarmplan_cli.check as c; s.load_scenario;"
            " c.validate_plan; print(sorted(m for m in ('numba', 'matplotlib', 'distributed') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=PACKAGE.parent).stdout
    assert out.strip() == "[]"


def test_the_readme_code_map_names_real_entry_points():
    readme = (PACKAGE.parent / "README.md").read_text()
    rows = [line for line in readme[readme.index("## Code map"):].splitlines() if line.startswith("| `")]
    assert {r.split("`")[1].rstrip("/") for r in rows} == set(BELOW) | {"cli.py"}
    for row in rows:
        for entry in row.rsplit("|", 2)[1].split(","):
            stage, name = entry.strip().strip("`").split(".")
            assert getattr(importlib.import_module(f"swarmplan_cli.{stage}"), name) is not None, entry
