"""The simulator stands alone (issue 23 item 2): ``sitl/`` imports nothing from ``gcs/``, and the
app imports ``sitl`` only on its dry-run path and in the profile's ``sim`` section.

Imports are read with ``ast`` (every ``import``/``from ... import`` at any depth, inside
functions and ``TYPE_CHECKING`` blocks too), plus ``importlib.import_module("...")`` /
``__import__("...")`` calls with a literal name, so a lazy import cannot slip past.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: The app modules that may import the simulator, and why.
SITL_ALLOWED_IN_GCS = {
    "gcs/dryrun.py": "the in-process simulator as a transport; sim_params builds sitl.params from the profile",
    "gcs/runtime/runner.py": "make_simulator: the dry run's in-process ArduSubVehicle",
    "gcs/cli.py": "`gcs sitl ...` hands its arguments to the simulator's own entry point",
    "gcs/profile/sim.py": "the profile's sim section is validated by the simulator's parameter types",
    "gcs/profile/yaml_io.py": "prints the simulator's parameter errors as profile errors (their kind, error_location)",
    "gcs/identify/report.py": "writes the plant overlay in the simulator's parameter set (its knobs folded in)",
}


def imported_modules(source: str) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``source``; relative imports are skipped
    (they stay inside their own package)."""
    found: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module))
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            f = node.func
            name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""
            if name in ("import_module", "__import__") and isinstance(node.args[0].value, str):
                found.append((node.lineno, node.args[0].value))
    return found


def _is(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def _sources(package: str) -> list[Path]:
    files = sorted((ROOT / package).rglob("*.py"))
    assert files, f"no sources under {package}/"
    return files


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def test_the_simulator_imports_nothing_from_the_app():
    offenders = [f"{_rel(p)}:{line}: {mod}" for p in _sources("sitl")
                 for line, mod in imported_modules(p.read_text(encoding="utf-8")) if _is(mod, "gcs")]
    assert offenders == [], "sitl/ must not import gcs:\n" + "\n".join(offenders)


def test_only_the_dry_run_path_and_the_profiles_sim_section_import_the_simulator():
    importers = {_rel(p) for p in _sources("gcs")
                 if any(_is(mod, "sitl") for _, mod in imported_modules(p.read_text(encoding="utf-8")))}
    assert importers <= set(SITL_ALLOWED_IN_GCS), f"gcs modules importing sitl outside the allowed set: " \
                                                  f"{sorted(importers - set(SITL_ALLOWED_IN_GCS))}"
    # the allowed set is what is true today: a module that stopped importing sitl leaves the list
    assert importers == set(SITL_ALLOWED_IN_GCS), sorted(set(SITL_ALLOWED_IN_GCS) - importers)


@pytest.mark.parametrize(("source", "want"), [
    ("import gcs", ["gcs"]),
    ("import gcs.link.codec as c", ["gcs.link.codec"]),
    ("from gcs.link import signing", ["gcs.link"]),
    ("def f():\n    from gcs.link.codec import mavlink", ["gcs.link.codec"]),
    ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import gcs.profile", ["typing", "gcs.profile"]),
    ("import importlib\nimportlib.import_module('gcs.link')", ["importlib", "gcs.link"]),
    ("__import__('gcs')", ["gcs"]),
    ("from . import wire\nfrom .wire import mavlink", []),
    ("import gcsx\nimport sitl.wire", ["gcsx", "sitl.wire"]),
])
def test_the_import_reader_sees_every_form(source, want):
    got = [mod for _, mod in imported_modules(source)]
    assert sorted(got) == sorted(want)
    assert any(_is(m, "gcs") for m in got) == any(_is(m, "gcs") for m in want)


def test_gcsx_is_not_gcs():
    assert not _is("gcsx", "gcs") and _is("gcs", "gcs") and _is("gcs.link", "gcs")
