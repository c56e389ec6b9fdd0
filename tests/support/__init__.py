"""What the tests share: helpers that build, run and compare (C hosts, foreign FMUs, the
other engines, cross-platform runners, ...), imported by name (``from support import
chost``). pyproject.toml's pytest ``pythonpath`` puts tests/ on the import path, the one
entry; the tests' groups are never on it, so that no test module imports another: what two
test modules share lives here, the fixtures they share in a conftest.py."""
from pathlib import Path

TESTS = Path(__file__).parents[1]      # (tests/: the FMU sources in fmus/, harness/, ...)
