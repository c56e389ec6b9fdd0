"""A run option is named in at most four files of the package (the issue's measure, `grep
-rlw allow_ignored_values orchestration`): the spec that defines it, the set-up or the
run that carries it out, the engine's room that does it (the master, the pacer), and
at most one more. The layers that only pass options (the command line, the API, the
campaigns) take them from the spec generically (cli/options.py, cli/specs.py, api/runs.py),
so adding an option is not threading it through six layers by hand.

Some keys are also words of the engine's or the helicopter's own vocabulary, named in many
files for what they are there, not as the option: those few are listed with their reason,
and each must still need its place (a list that outlives its reason fails)."""
import re

from support.layers import PACKAGE

from heli_cosim.cli.main import parser
from heli_cosim.cli.options import doors
from heli_cosim.helicopter.spec import FlightSpec

MOST = 4

# key -> why its word is named in more files than the option's own four
WORDS = {
    "system": "the engine's central noun (System, the system run, heli_cosim.system)",
    "ssd": "the SSP's System Structure Description, the name of system/ssd*.py's rooms",
    "stop_time": "FMI's stopTime: the FMU calls, the SSP's DefaultExperiment, the master",
    "step_size": "FMI's communication step: the master, the pacer, the campaigns' steps",
    "ticks": "the clocks' ticks: the master's clocking, FMI 3.0's clocks, the system",
    "parameters": "FMI's parameters (a causality): model descriptions, blocks, the system",
    "replace": "an ordinary verb (str.replace, dataclasses.replace)",
    "record": "the recorders' verb (output/, the master's recording, the figures)",
    "spin": "a spin-wait: the pacer's (Python and the C stepper) and the FMU server's",
    "implementations": "System's own attribute: the implementation an SSD asks of each "
                       "component (system/, ssp/); the option is in spec, setup and texts",
    "isolate": "a verb (building/out_of_process.py), and the lines building/runnable.py and "
               "system/system.py tell the user, naming --isolate",
    "coupling": "the master's own concept (Master's coupling, the C stepper's), and what a "
                "steps campaign reports it flew",
    "record_every": "Master.run's own parameter and the C stepper's (master/), and the "
                    "helicopter's observer sizing its buffer of rows",
    "output_dir": "where each layer that writes files writes them (the API's own keyword "
                  "and Result attribute, the campaigns' folder)",
    "mission": "the helicopter's central noun: the references, the figures, the campaigns",
    "rcita": "position_ctrl's own parameter, which the blocks, validation and campaigns set",
    "native": "our native C FMUs: how the blocks are built, platforms, the out-of-process "
              "FMUs",
    "fmi_version": "the FMI version every builder of our blocks takes",
    "clocked": "FMI 3.0's clocked variables and partitions: the master, FMI, the SSD",
}


def _files_naming(word):
    pattern = re.compile(rf"(?<![A-Za-z0-9_]){re.escape(word)}(?![A-Za-z0-9_])")
    found = []
    for path in sorted(PACKAGE.rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts and path.suffix not in (
                ".so", ".dll", ".dylib", ".fmu", ".pyc"):
            if pattern.search(path.read_text(errors="replace")):
                found.append(str(path.relative_to(PACKAGE)))
    return found


def test_each_run_option_is_named_in_at_most_four_files():
    over = {}
    for key in FlightSpec.keys():
        files = _files_naming(key)
        if len(files) > MOST and key not in WORDS:
            over[key] = files
    assert not over, "run options named in more than %d files:\n%s" % (MOST, "\n".join(
        f"  {key} ({len(files)}): {', '.join(files)}" for key, files in over.items()))


def test_every_word_listed_still_needs_its_place():
    assert set(WORDS) <= set(FlightSpec.keys()), "WORDS lists a key the spec lacks"
    stale = [key for key in WORDS if len(_files_naming(key)) <= MOST]
    assert not stale, f"named in {MOST} files or fewer now, drop from WORDS: {stale}"


def test_run_has_every_option_of_the_spec_as_the_spec_spells_it():
    """`heli-cosim run` takes every key of the spec, from the spec's own fields."""
    top = parser()
    sub = next(a for a in top._actions if hasattr(a, "choices") and isinstance(a.choices, dict))
    run = sub.choices["run"]
    dests = {a.dest for a in run._actions} | set(run._defaults)
    missing = [key for key, (dest, _) in doors(FlightSpec).items() if dest not in dests]
    assert not missing, f"spec keys without an option of run: {missing}"
    assert len(doors(FlightSpec)) == len(FlightSpec.keys())
