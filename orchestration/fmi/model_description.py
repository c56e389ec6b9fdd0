"""An FMU file's model description, read once per content and refused in one line where
the file is no FMU the master can run (not found, not a zip, no or an unreadable
modelDescription.xml, neither FMI 2.0 nor 3.0, no interface). Apart from ``component``:
the system, the building step and validation read descriptions without an instance.
"""
import zipfile
from pathlib import Path

from fmpy import __version__ as fmpy_version, read_model_description

from . import bounded
from ..cache import remembered
from .failures import ComponentError
from .unpack import content_digest

__all__ = ["load_model_description"]


def load_model_description(path, component="FMU"):
    path = Path(path)
    if not path.is_file():
        raise ComponentError(f"{component}: FMU file not found: {path}")
    name = bounded.shown(path)     # "square.ssp: resources/Plant.fmu" for an SSP's FMU
    if not zipfile.is_zipfile(path):
        raise ComponentError(f"{component}: {name} is not an FMU (not a zip archive)")
    with zipfile.ZipFile(path) as z:
        if "modelDescription.xml" not in z.namelist():
            raise ComponentError(f"{component}: {name}: no modelDescription.xml")
        bounded.read_member(z, "modelDescription.xml", name)     # a bomb refused first
    try:
        md = remembered("descriptions", [],     # parsed once per FMU content (unpack.py)
                        lambda: read_model_description(str(path), validate=False),
                        f"fmpy {fmpy_version} {content_digest(path)}")
    except Exception as error:   # fmpy raises a variety of parse errors
        raise ComponentError(f"{component}: cannot read the modelDescription.xml of "
                             f"{name}: {error}") from None
    if md.fmiVersion != "2.0" and not str(md.fmiVersion).startswith("3."):
        raise ComponentError(f"{component}: {path} is FMI {md.fmiVersion}; FMI 2.0 or 3.0 "
                             "is needed")
    if md.coSimulation is None and md.modelExchange is None and \
            getattr(md, "scheduledExecution", None) is None:
        raise ComponentError(f"{component}: {path} offers neither co-simulation, model "
                             "exchange nor scheduled execution")
    return md
