"""The command line's run options made from the run spec's fields, not written again by
hand: each field's option (its spelling, help, metavar) and how argparse takes it (its
kind: a flag, a choice, a number, a repeatable NAME=VALUE) come from the spec
(running/spec.py), so that an option added to the spec is an option of every command
that runs its group, and ``spec_of`` (specs.py) reads it back into the key.

A field whose option another field has already (``--step-size NAME=H`` beside
``--step-size H``) shares it: H sets the number, NAME=H an entry of the table.
"""
import argparse
import dataclasses
from dataclasses import fields


def _spelling(field):
    """The option of a field (--key-with-dashes, or its ``cli``), None if it has none."""
    cli = field.metadata["cli"]
    if cli == "":
        return None
    return "--" + field.name.replace("_", "-") if cli is None else cli.split()[0]


def doors(spec_class):
    """{key: (the option's dest, how its value reads, or None)} of every field of
    ``spec_class`` that has an option; a field sharing another's option has its own dest,
    its key."""
    out, seen = {}, set()
    for f in fields(spec_class):
        spelled = _spelling(f)
        if spelled is None:
            continue
        dest = f.name if spelled in seen else spelled[2:].replace("-", "_")
        seen.add(spelled)
        out[f.name] = (dest, f.metadata.get("reads"))
    return out


class _Shared(argparse.Action):
    """An option of a number and a table: H (the number's) or NAME=H (the table's own
    entry for NAME); repeatable."""

    def __init__(self, *args, table=None, **kwargs):
        super().__init__(*args, **kwargs)
        self.table = table

    def __call__(self, parser, namespace, text, option=None):
        name, _, value = text.rpartition("=")
        try:
            number = float(value)
        except ValueError:
            parser.error(f"{self.option_strings[0]} {text}: H or NAME=H, H in seconds")
        if name:
            own = dict(getattr(namespace, self.table, None) or {})
            own[name.strip()] = number
            setattr(namespace, self.table, own)
        else:
            setattr(namespace, self.dest, number)


def add(parser, spec_class, groups):
    """Add to ``parser`` the options of ``spec_class``'s fields in ``groups`` (their
    ``group``: "setup", "run", "rows", "one"), in the spec's order."""
    chosen = [f for f in fields(spec_class) if f.metadata["group"] in groups]
    spelled = {}
    for f in chosen:
        spelled.setdefault(_spelling(f), []).append(f)
    spelled.pop(None, None)
    for option, (f, *sharing) in spelled.items():
        md = f.metadata
        keywords = dict(md["kind"].command_line(), help=spec_class.usage.get(f.name) or
                        md.get("usage") or md["help"])
        if md.get("metavar"):
            keywords["metavar"] = md["metavar"]
        if "const" in md:
            keywords.update(nargs="?", const=md["const"])
        if "default" not in keywords and keywords.get("action") != "store_true":
            keywords["default"] = None if f.default is dataclasses.MISSING else f.default
        if sharing:
            keywords.update(action=_Shared, table=sharing[0].name)
            keywords.pop("type", None)
            parser.set_defaults(**{sharing[0].name: {}})
        parser.add_argument(option, dest=option[2:].replace("-", "_"), **keywords)
