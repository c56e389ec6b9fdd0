"""Archives another tool writes (pyssp-standard, checked against the SSP schema) and
another engine's run of them (Ecos), their tables read and compared: what the tests of
foreign FMUs and of their recorded values share (tests/fmi/test_foreign*.py)."""
import importlib.util
import re
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np

from . import foreign
from .chost import clean_environment, ecos_binary
from .system import missing

STEP = 0.01
ECOS_DIGITS = 5.0000001e-7          # Ecos prints 6 decimals


# -- archives written by pyssp-standard ---------------------------------------------------
def pyssp():
    if importlib.util.find_spec("pyssp_standard") is None:
        missing("pyssp-standard is not installed (pip install '.[test]' installs it)")
    import pyssp_standard.ssd
    return pyssp_standard


def fmu_set(name):
    return foreign.fmus(name)


SSC_TYPES = {"Real": "TypeReal", "Float64": "TypeReal", "Integer": "TypeInteger",
             "Int32": "TypeInteger", "Boolean": "TypeBoolean"}


def write_archive(path, components, connections, stop, version="1.0", bindings=None):
    """An .ssp written by pyssp-standard: ``components`` {name: .fmu}, a connector for each
    input and output of a type it writes (Real, Integer, Boolean), ``connections``
    [(component, output, component, input)], a DefaultExperiment to ``stop``, and
    ``bindings`` {component: {parameter: real}} as inline ParameterValues."""
    pyssp()
    from fmpy import read_model_description
    from pyssp_standard import common_content_ssc as ssc
    from pyssp_standard.parameter_types import ParameterType
    from pyssp_standard.ssd import (Component, Connection, Connector, DefaultExperiment,
                                    ParameterBinding, System)
    from pyssp_standard.ssp import SSP
    from pyssp_standard.ssv import Parameter, SSVElem
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with SSP(path, mode="w") as ssp:
        for fmu in sorted(set(components.values())):
            ssp.add_resource(fmu)
        with ssp.system_structure as ssd:
            ssd.name, ssd.version = path.stem, version
            ssd.system = System(name="root")
            for name, fmu in components.items():
                c = Component()
                c.name, c.component_type = name, "application/x-fmu-sharedlibrary"
                c.source = f"resources/{Path(fmu).name}"
                for v in read_model_description(str(fmu)).modelVariables:
                    if v.causality in ("input", "output") and v.type in SSC_TYPES:
                        kind = getattr(ssc, SSC_TYPES[v.type])
                        c.connectors.append(Connector(name=v.name, kind=v.causality,
                                                      type_=kind(None) if kind is ssc.TypeReal
                                                      else kind()))
                if bindings and name in bindings:
                    values = []
                    for parameter, value in bindings[name].items():
                        real = ParameterType("Real", {"value": repr(value)})
                        real.parameter = {"value": repr(value)}  # else it writes unit=None
                        values.append(Parameter(name=parameter, type_name="Real",
                                                type_value=real))
                    c.parameter_bindings = [ParameterBinding(
                        ssv=SSVElem(name="values", parameters=values))]
                ssd.system.elements.append(c)
            for a, output, b, input_ in connections:
                ssd.add_connection(Connection(start_element=a, start_connector=output,
                                              end_element=b, end_connector=input_))
            experiment = DefaultExperiment()
            experiment.start_time, experiment.stop_time = 0.0, stop
            ssd.default_experiment = experiment
    check_schema(path, version)
    return path


_SCHEMAS = {}


def check_schema(archive, version):
    """The archive's SystemStructure.ssd is valid against the SSP schema of its version
    (the XSDs pyssp-standard ships: SSP 1.0's, SSP 2.0's)."""
    import xmlschema
    from pyssp_standard.standard import ModelicaStandard
    key = {"1.0": "ssd11", "2.0": "ssd2_11"}[version]
    if key not in _SCHEMAS:
        _SCHEMAS[key] = xmlschema.XMLSchema11(str(ModelicaStandard.schemas[key]))
    with zipfile.ZipFile(archive) as z:
        text = z.read("SystemStructure.ssd")
    root = ET.fromstring(text)
    assert root.get("version") == version and root.get("generationTool") == "pyssp_standard"
    _SCHEMAS[key].validate(text.decode())


def read_table(path):
    """{column: array} of a CSV, Ecos's ``component::variable[REAL]`` headers as
    ``component.variable``; columns that are not numbers (strings) left out."""
    text = Path(path).read_text().splitlines()
    head = [re.sub(r"\[(REAL|INT|BOOL|STRING)\]$", "", h.strip().replace("::", "."))
            for h in text[0].split(",")]
    rows = [[x.strip() for x in line.split(",")] for line in text[1:] if line.strip()]
    table = {}
    for i, name in enumerate(head):
        try:
            table[name] = np.array([float(row[i]) for row in rows])
        except ValueError:
            pass
    return table


def ecos(archive, folder, stop, *options):
    """Ecos on the archive (single-threaded): (its table or None, the finished process)."""
    folder.mkdir(parents=True, exist_ok=True)
    binary, why_not = ecos_binary(folder)
    if binary is None:
        missing(why_not)
    done = subprocess.run([str(binary), "simulate", "--path", str(archive), "--stopTime",
                           repr(stop), "--stepSize", repr(STEP), "--noParallel", *options],
                          cwd=folder, capture_output=True, text=True,
                          env=clean_environment(), timeout=300)
    result = folder / f"{Path(archive).stem}.csv"
    return (read_table(result) if done.returncode == 0 else None), done


def deviation(a, b, columns=None):
    """The largest difference of the columns two tables share (or of ``columns``), over
    the rows both have, their times equal; and the columns compared."""
    shared = columns or sorted(k for k in a if k in b and k != "time")
    n = min(len(a["time"]), len(b["time"]))
    # Ecos leaves out a last step its summed clock would end past the stop time (1 s:
    # 100 steps of 0.01 sum to 1.0000000000000007): its table ends a row short
    assert n >= max(len(a["time"]), len(b["time"])) - 1
    assert np.max(np.abs(a["time"][:n] - b["time"][:n])) < 1e-9
    worst = max(float(np.max(np.abs(a[k][:n] - b[k][:n]))) for k in shared)
    print(f"largest deviation {worst:.3g} over {n} rows of {', '.join(shared)}")
    return worst, shared
