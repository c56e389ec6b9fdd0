"""docs/usage.md's option tables are the parser's: every option of every command, and each
command's exit statuses, generated (heli_cosim.cli.usage); a change to either side
without the other fails here."""
import argparse
from pathlib import Path

from heli_cosim.cli import usage
from heli_cosim.cli.main import parser

DOC = Path(__file__).resolve().parents[2] / "docs" / "usage.md"


def test_the_option_tables_of_docs_usage_are_the_parsers():
    doc = DOC.read_text()
    assert usage.generated_part(doc) == usage.section(), \
        "docs/usage.md's options drift from the parser: python -m heli_cosim.cli.usage --write"


def test_every_option_of_every_command_is_in_the_section():
    text = usage.section()
    commands = next(a for a in parser()._actions if isinstance(a, argparse._SubParsersAction))
    for name, sub in commands.choices.items():
        part = text.split(f"### `heli-cosim {name}`")[1].split("### ")[0]
        for action in sub._actions:
            for option in action.option_strings:
                if option not in ("-h", "--help"):
                    assert f"`{option}`" in part, (name, option)
        assert "Exit status:" in part and "**70** internal error" in part, name
        assert "**2** bad input" in part and "**143**" in part and "**130**" in part, name


def test_the_options_the_issue_found_missing_are_documented():
    text = usage.section()
    campaigns = {c: text.split(f"### `heli-cosim {c}`")[1].split("### ")[0]
                 for c in ("montecarlo", "sweep", "steps", "validate")}
    for command in ("montecarlo", "sweep", "steps"):
        for option in ("--stop-time", "--set", "--replace", "--isolate", "--tick",
                       "--no-reuse"):
            assert f"`{option}`" in campaigns[command], (command, option)
    assert "`--system`" in campaigns["validate"] and "`--max-unpacked-size`" in campaigns["validate"]
    assert "**1** a check failed" in campaigns["validate"]


def test_a_new_option_makes_the_section_differ():
    """The check can fail: an option added to the parser is not in the page as written."""
    p = parser()
    commands = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    commands.choices["run"].add_argument("--brand-new", help="not documented yet")
    assert usage.section(p) != usage.generated_part(DOC.read_text())
    assert "`--brand-new`" in usage.section(p)


def test_written_replaces_only_between_the_marks():
    doc = f"before\n{usage.BEGIN}\nold\n{usage.END}\nafter\n"
    assert usage.written("NEW", doc) == "before\nNEW\nafter\n"
