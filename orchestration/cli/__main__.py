"""``python -m heli_cosim.cli.main``: the same as the ``heli-cosim`` command."""
from .main import command

command()
