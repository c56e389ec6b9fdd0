"""The tests' own layout: what tests share lives in the package tests/support (imported by
name, ``from support import chost``) or in a conftest.py, never in another test module; no
conftest.py puts a folder on the import path (pyproject.toml's pytest ``pythonpath`` puts
tests/ there, its one entry); no helper module lies loose in tests/."""
import ast
import tomllib
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]
ROOT = TESTS.parent
TEST_MODULES = {p.stem for p in TESTS.rglob("test_*.py")}
PYTHON = sorted(p for p in TESTS.rglob("*.py") if "fmus" not in p.relative_to(TESTS).parts)


def imported(source):
    """The absolute module names a source imports (``from . import x``: none)."""
    names = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names += [node.module] + [f"{node.module}.{alias.name}" for alias in node.names]
    return names


def modules_of_tests(names):
    """The names that are (or lie inside) a test module."""
    return [n for n in names if any(part in TEST_MODULES or part.startswith("test_")
                                    for part in n.split("."))]


def touches_import_path(source):
    """Whether a source reads or changes ``sys.path`` (or sets PYTHONPATH)."""
    tree = ast.parse(source)
    return any(isinstance(node, ast.Attribute) and node.attr == "path"
               and isinstance(node.value, ast.Name) and node.value.id == "sys"
               for node in ast.walk(tree)) or "PYTHONPATH" in source


def test_the_checks_see_what_they_look_for():
    assert modules_of_tests(imported("import test_cli\nfrom support import chost\n"
                                 "from test_ssd import ssd\nfrom . import helpers")) \
        == ["test_cli", "test_ssd", "test_ssd.ssd"]
    assert modules_of_tests(imported("def f():\n    from tests.cli.test_cli import cli"))
    assert touches_import_path("import sys\nsys.path.insert(0, 'tests')")
    assert not touches_import_path("import sys\nprint(sys.argv)")
    assert len(TEST_MODULES) > 70 and len(PYTHON) > 100


def test_no_test_module_imports_another():
    found = {str(p.relative_to(TESTS)): modules_of_tests(imported(p.read_text())) for p in PYTHON}
    assert {path: names for path, names in found.items() if names} == {}


def test_no_conftest_puts_folders_on_the_import_path():
    conftests = [p for p in PYTHON if p.name == "conftest.py"]
    assert conftests
    assert [str(p.relative_to(TESTS)) for p in conftests
            if touches_import_path(p.read_text())] == []
    ini = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert ini["pythonpath"] == ["tests"]


def test_helpers_live_in_the_support_package():
    assert sorted(p.name for p in TESTS.glob("*.py")) == ["conftest.py"]
    assert (TESTS / "support" / "__init__.py").is_file()
    assert not list((TESTS / "support").glob("test_*.py"))
