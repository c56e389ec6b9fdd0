"""The command line's door to the run spec: a command's options read into a FlightSpec
(each key from its option, in the command line's spelling: --set, --tick, --out, ...),
over a spec file's keys (``--spec FILE``: TOML, JSON or a run's summary.json) where one is
given, the options given beside it winning; and a campaign's own keys of such a file.
Which option is which key, and how its text reads, is the spec's (options.doors)."""
import argparse

from ..errors import UsageError
from ..helicopter.spec import FlightSpec
from ..running.spec import read_spec_file, unknown_key
from .options import doors

def spec_of(args, own=()):
    """The FlightSpec of a command's options (``args``), over the keys of its --spec file
    if any; ``own``: the campaign's own keys such a file may hold too (read by
    ``campaign_keys``). A key the file has wrong, or misspelt, is one UsageError."""
    given = _given(args)
    base = {}
    if getattr(args, "spec", None):
        where, keys = read_spec_file(args.spec)
        base = {k: v for k, v in keys.items() if k not in own}
        _known(base, own, where)
        FlightSpec.of(base, where=where)                  # (its keys checked as written)
    values = {}
    for key, (dest, read) in doors(FlightSpec).items():
        if not hasattr(args, dest) or (base and dest not in given):
            continue
        value = getattr(args, dest)
        values[key] = read(value) if read else value
    spec = FlightSpec.of({**base, **values})
    if hasattr(args, "out") and spec.output_dir is None:
        raise UsageError("--out: the output folder is needed (or a spec file's output_dir)")
    return spec


def _known(keys, own, where):
    """A UsageError naming a key that is neither the run's nor the campaign's own."""
    known = FlightSpec.keys() + list(own)
    for key in keys:
        if key not in known:
            raise unknown_key(key, known, f"{where}: ")


def campaign_keys(args, own):
    """The campaign's own keys (``own``: {key: the option's dest}) of its --spec file,
    the options given beside it winning; set on ``args``."""
    if not getattr(args, "spec", None):
        return args
    where, keys = read_spec_file(args.spec)
    given = _given(args)
    for key, dest in own.items():
        if key in keys and dest not in given:
            setattr(args, dest, keys[key])
    return args


def _given(args):
    """The dests of the options given on the command line (not their defaults): the
    command's arguments parsed again with every default suppressed."""
    if getattr(args, "given_by", None) is None:
        return set(vars(args))
    parser, argv = args.given_by
    top = parser()
    for action in top._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                for each in sub._actions:
                    each.default = argparse.SUPPRESS
                    each.required = False
                sub._defaults = {}
    return set(vars(top.parse_args(argv))) - {"command"}
