"""The command line's parser: argparse's, but its errors are one line on stderr like every
other bad input (exit 2), not fifteen lines of usage first; a choice or option that is
misspelt says which one was meant (difflib), and a choice lists the valid ones.

``--help`` is argparse's own, unchanged.
"""
import argparse

from ..errors import did_you_mean


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, ``heli-cosim: error: COMMAND: ...``
    (argparse gives every subcommand's parser the same class)."""

    def error(self, message):
        where = self.prog.partition(" ")[2]
        line = " ".join(message.split())            # (argparse's own may wrap)
        commands = self._commands()
        if commands and line.startswith("the following arguments are required"):
            line += f"; the commands are {', '.join(commands)} (heli-cosim --help)"
        self.exit(2, f"heli-cosim: error: {where + ': ' if where else ''}{line}\n")

    def _check_value(self, action, value):
        """A value outside an option's choices: the choices, and the one meant."""
        if action.choices is None or value in action.choices:
            return
        choices = [str(c) for c in action.choices]
        if isinstance(action, argparse._SubParsersAction):
            raise argparse.ArgumentError(
                None, f"'{value}' is not a command; the commands are {', '.join(choices)}"
                      f"{did_you_mean(value, choices)}")
        name = "/".join(action.option_strings) or action.metavar or action.dest
        raise argparse.ArgumentError(
            None, f"{name} {value}: not one of {', '.join(choices)}"
                  f"{did_you_mean(value, choices)}")

    def parse_args(self, args=None, namespace=None):
        known, extras = self.parse_known_args(args, namespace)
        if extras:
            self._chosen(known).error(_unrecognized(self._chosen(known), extras))
        return known

    def _commands(self):
        """The names of this parser's subcommands ([] for a subcommand's parser)."""
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                return list(action.choices)
        return []

    def _chosen(self, known):
        """The parser of the command given (the one whose options were meant)."""
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                return action.choices.get(getattr(known, action.dest, None), self)
        return self


def _unrecognized(parser, extras):
    """argparse's "unrecognized arguments", with the option meant for a misspelt one."""
    options = [o[2:] for action in parser._actions for o in action.option_strings
               if o.startswith("--")]                 # (compared without their dashes)
    hints = [did_you_mean(word.partition("=")[0][2:], options)
             for word in extras if word.startswith("--")]
    hints = [h[2:].replace("'", "'--", 1) for h in hints if h]
    return (f"unrecognized arguments: {' '.join(extras)}"
            + (f"; {'; '.join(hints)}" if hints else ""))

