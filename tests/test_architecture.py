"""The package's shape: layers that point down (import-linter, `make lint`), no import circles, no
loose modules at the root, and a test file for every module."""

from pathlib import Path

import grimp

ROOT = Path(__file__).parents[1]
ALLOWED_AT_ROOT = {"__init__.py"}


def test_no_two_modules_import_each_other_directly_or_through_others():
    graph = grimp.build_graph("l2e")
    circles = {
        tuple(sorted((module, imported)))
        for module in graph.modules
        for imported in graph.find_modules_directly_imported_by(module)
        if imported.startswith("l2e") and graph.chain_exists(importer=imported, imported=module)
    }
    assert circles == set()


def test_the_package_root_holds_folders_only():
    loose = {p.name for p in (ROOT / "l2e").glob("*.py")} - ALLOWED_AT_ROOT
    assert loose == set()


def test_every_module_with_code_has_its_test_file():
    untested = []
    for module in sorted((ROOT / "l2e").glob("*/*.py")):
        if module.name.startswith("__"):
            continue
        folder = module.parent.name
        if not (ROOT / "tests" / folder / f"test_{module.name}").is_file():
            untested.append(f"l2e/{folder}/{module.name}")
    assert untested == []
