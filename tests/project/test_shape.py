"""The package's shape, as issue 36 left it and as the next option should find it: short
modules, functions that take a spec rather than a row of options, a master whose
couplings are classes (no coupling compared by its name), a Master.run that fits a screen."""
import ast
import re

from support.layers import PACKAGE

MODULE_LINES = 500
PARAMETERS = 10          # outside api/, whose functions keep today's keywords
RUN_LINES = 60


def _functions():
    for path in sorted(PACKAGE.rglob("*.py")):
        if "fmus" in path.relative_to(PACKAGE).parts:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                yield path, node


def _parameters(node):
    a = node.args
    names = [p.arg for p in a.posonlyargs + a.args + a.kwonlyargs]
    extra = (a.vararg is not None) + (a.kwarg is not None)
    return len([n for n in names if n not in ("self", "cls")]) + extra


def test_no_module_is_over_500_lines():
    long = [f"{p.relative_to(PACKAGE)}: {n}" for p in sorted(PACKAGE.rglob("*.py"))
            if "fmus" not in p.relative_to(PACKAGE).parts
            and (n := len(p.read_text().splitlines())) > MODULE_LINES]
    assert not long, long


def test_no_function_outside_the_api_takes_more_than_10_parameters():
    wide = [f"{p.relative_to(PACKAGE)}: {f.name} ({_parameters(f)})" for p, f in _functions()
            if "api" not in p.relative_to(PACKAGE).parts[:1] and _parameters(f) > PARAMETERS]
    assert not wide, wide
    probe = ast.parse("def f(a, b, c, d, e, f, g, h, i, j, k): pass").body[0]
    assert _parameters(probe) == 11                    # (what the check counts)


def test_the_master_compares_no_coupling_by_name_and_its_run_fits_a_screen():
    text = "\n".join(p.read_text() for p in PACKAGE.rglob("*.py"))
    assert not re.search(r"coupling\s*[!=]=", text)
    (run,) = [f for p, f in _functions()
              if p.name == "master.py" and p.parent.name == "master" and f.name == "run"]
    assert run.end_lineno - run.lineno + 1 < RUN_LINES
