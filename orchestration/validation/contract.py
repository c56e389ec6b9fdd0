"""What a block's FMU must offer to take that block's place in the system.

Written once, from what already defines the system: the connectors come from the SSD
(every input the system feeds, every output it reads), the parameters from what the
command line sets (the mission code, the RCITA switch), the types and units from our own
facades. A replacement may have more outputs and parameters; it may not have an input the
system does not feed.
"""
from dataclasses import dataclass

from ..errors import UsageError, did_you_mean
from ..blocks.python_fmus import BLOCKS, facade_class
from ..helicopter.structure import read_loop

# parameters the command line sets on a block (heli_cosim.helicopter.runner.make_system)
SET_BY_THE_CLI = {"reference": ("mission",), "position_ctrl": ("rcita",)}
_FMI_TYPE = {bool: "Boolean", int: "Integer", float: "Real"}


@dataclass(frozen=True)
class Port:
    name: str
    causality: str        # input, output, parameter
    type: str             # Real, Integer, Boolean
    unit: str             # "" for none
    description: str


def block_contract(block):
    """The ports a replacement for ``block`` must have, inputs first."""
    if block not in BLOCKS:
        raise UsageError(f"unknown block '{block}'; known: {', '.join(BLOCKS)}"
                         f"{did_you_mean(block, BLOCKS)}")
    system = read_loop()
    facade = facade_class(block)
    declared = {v.name: v for v in (*facade.inputs, *facade.outputs)}
    ports = []
    for c in system.connections:
        if c.target == block:
            ports.append(("input", c.input))
        if c.source == block:
            ports.append(("output", c.output))
    out = []
    for causality, name in sorted(set(ports), key=lambda p: (p[0] != "input", p[1])):
        d = declared[name]
        out.append(Port(name, causality, "Real", d.unit, d.description))
    defaults = facade.model_class.Parameters
    for p in facade.parameters:
        if p.name in SET_BY_THE_CLI.get(block, ()):
            kind = _FMI_TYPE[type(getattr(defaults, p.name))]
            out.append(Port(p.name, "parameter", kind, p.unit, p.description))
    return out
