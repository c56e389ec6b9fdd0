"""The package's layering, read from the code: every import inside heli_cosim (function-level
ones included) goes to a module its subpackage's docstring allows ("May import: ..."), and
no two modules import each other through any chain (no circle)."""

import ast
import re

from support.layers import (ARCHITECTURE, FMU_SOURCES, PACKAGE, TOP_LEAVES, against_layering,
                            imports_in, imports_of, layer, mermaid, modules)

# the generic engine, bottom up, and the helicopter's layers above it
ENGINE = ("fmi", "building", "system", "ssp", "master", "realtime", "output", "running")
HELICOPTER = ("analysis", "blocks", "helicopter", "validation", "campaigns", "api", "cli")
# what only the helicopter's layers may name: its blocks and their options
OURS = re.compile(r"rcita|position_ctrl|attitude_ctrl|v_min")


def test_every_subpackage_says_what_it_may_import_and_imports_only_that():
    subpackages = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()}
    assert set(ENGINE) | set(HELICOPTER) <= subpackages
    wrong = [line for name, path in sorted(modules().items())
             for line in against_layering(name, imports_of(path))]
    assert not wrong, "imports against the layering:\n" + "\n".join(wrong)


def test_top_level_leaves_import_nothing_but_each_other():
    for name in TOP_LEAVES - {"fmus"}:
        for target in imports_of(PACKAGE / f"{name}.py"):
            assert layer(target) in TOP_LEAVES, f"heli_cosim.{name} imports {target}"


def test_the_fmu_sources_import_nothing_of_the_orchestration():
    """heli_cosim.fmus runs inside the FMUs, in any host: no import of heli_cosim, and no
    relative import that leaves the fmus package."""
    files = list(FMU_SOURCES.rglob("*.py"))
    assert len(files) >= 12
    wrong = []
    for path in files:
        depth = len(path.relative_to(FMU_SOURCES).parts)   # fmus/x.py: 1, fmus/a/x.py: 2
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (
                    node.level > depth or node.level == 0 and
                    (node.module or "").split(".")[0] == "heli_cosim"):
                wrong.append(f"{path}: from {'.' * node.level}{node.module or ''}")
            elif isinstance(node, ast.Import) and any(
                    a.name.split(".")[0] == "heli_cosim" for a in node.names):
                wrong.append(f"{path}: import heli_cosim")
    assert not wrong, "\n".join(wrong)
    probe = "from ...master import master\n"
    assert ast.parse(probe).body[0].level > 2            # (what the check catches)


def test_no_circle_between_modules():
    mods = modules()
    graph = {}
    for name, path in mods.items():
        targets = set()
        for target in imports_of(path):
            # "from .pkg import module" names a module; "from .mod import name" the module
            targets.add(target if target in mods else target.rsplit(".", 1)[0])
        graph[name] = {t for t in targets if t in mods and t != name}
    # a package's __init__ is not a step of a chain (it is its own docstring and re-exports)
    state, circles = {}, []

    def visit(node, stack):
        state[node] = "open"
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                circles.append(" -> ".join(stack[stack.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt, stack + [nxt])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert not circles, "import circles:\n" + "\n".join(circles)


def test_the_checker_sees_an_upward_import():
    """The walk itself: a module of a lower layer that imports the CLI, at module level or
    inside a function, relatively or absolutely, is caught; a downward import is not."""
    for source in ("from ..cli.main import command\n",
                   "def f():\n    from ..cli import main\n",
                   "import heli_cosim.campaigns.cluster\n"):
        assert against_layering("fmi.probe", imports_in("fmi.probe", source)), source
    assert not against_layering("master.probe",
                                imports_in("master.probe", "from ..fmi import values\n"))
    assert against_layering("master.probe",
                            imports_in("master.probe", "from ..helicopter import runner\n"))


def test_the_architecture_page_holds_the_picture_of_todays_code():
    """docs/architecture.md's picture is generated (python tests/support/layers.py), never
    drawn: it must be what the code's imports give now."""
    page = ARCHITECTURE.read_text()
    assert mermaid() in page, "regenerate the picture: python tests/support/layers.py"


def test_the_engine_knows_no_helicopter():
    """The engine's layers import none of the helicopter's, and their files (Python, C and
    any other) name none of our blocks or their options: any SSP runs on it as ours does."""
    for name, path in modules().items():
        if layer(name) in ENGINE:
            climbing = [t for t in imports_of(path) if layer(t) in HELICOPTER]
            assert not climbing, f"heli_cosim.{name} imports {climbing}"
    named = []
    for room in ENGINE:
        for path in sorted((PACKAGE / room).rglob("*")):
            if path.is_file() and path.suffix in (".py", ".c", ".h", ".ssd", ".xml"):
                for number, line in enumerate(path.read_text().splitlines(), 1):
                    if OURS.search(line):
                        named.append(f"{path.relative_to(PACKAGE)}:{number}: {line.strip()}")
    assert not named, "the engine names the helicopter:\n" + "\n".join(named)
