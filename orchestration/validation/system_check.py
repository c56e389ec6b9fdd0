"""``heli-cosim validate --system ARCHIVE``: what we do with every element of an SSP
archive, before a run.

An archive another tool wrote may say more than a master carries out; a run that ignores
part of it is silently wrong. This lists each element the reader met and what we do with
it (run it, apply it, list it as without effect), the values bound to each component,
the flows that lead nowhere, and then checks the system against its FMUs as a run would
(connectors, causalities, types, units, binaries) and says which interface of its FMU
each component runs. An element we do not carry out is not
listed: reading the archive fails on it, in one line (exit 2), as the run would.
"""
import tempfile

from ..building.runnable import NotRunnable, prepare
from ..ssp.archive import read_ssp
from ..system.system import SystemDescriptionError
from ..fmi.failures import ComponentError
from .validate import Report


def validate_system(archive, ssd_name=None):
    """The Report of an archive's elements and of its system check. Bad input (a file
    that is not there, an element we do not carry out) raises as ``run --system`` does."""
    with tempfile.TemporaryDirectory(prefix="heli_cosim_validate_") as tmp:
        system, experiment = read_ssp(archive, tmp, ssd_name)
        structure = system.structure
        report = Report(archive, None, title=f"heli-cosim validate: {archive}, SSP "
                                             f"{structure.version} system '{structure.name}'")
        for where, what in structure.elements:
            report.add("ok", f"{where}: {what}")
        for component, values in sorted(system.parameters.items()):
            for name, value in values.items():
                report.add("ok", f"parameter {component}.{name} = {value!r}")
        for connection in system.connections:
            change = connection.transformation
            if change is not None:
                report.add("ok", f"connection {connection}: {change.text or change.kind}")
        for flow in structure.unconnected:
            report.add("warn", f"leads nowhere (no value changes): {flow}")
        stop, step = experiment.stop_time, experiment.step_size
        report.add("ok", f"experiment: start {experiment.start_time:g} s, stop "
                         f"{'-' if stop is None else f'{stop:g} s'}, step "
                         f"{'-' if step is None else f'{step:g} s'}")
        try:
            system.check()
            prepare(system)
        except (SystemDescriptionError, NotRunnable, ComponentError) as error:
            report.add("FAIL", f"system check: {error}")
        else:
            report.add("ok", f"system check: {len(system.components)} components and "
                             f"{len(system.connections)} connections fit their FMUs")
            for name in system.components:
                asked = system.implementation(name)
                report.add("ok", f"component {name} runs the FMU's {system.interface(name)}"
                                 f" interface (implementation {asked})")
            for name in system.unconnected_inputs():
                report.add("warn", f"input {name} is not connected: it keeps its start or "
                                   "set value")
    return report
