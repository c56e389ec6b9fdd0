"""Co-simulation FMUs made model-exchange only, as many tools export them: for the tests
of model exchange on FMUs other tools wrote (the Reference FMUs, OpenModelica's)."""
import re
import zipfile
from pathlib import Path


def model_exchange_only(source, target):
    """A copy of the FMU without its co-simulation interface."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb"<CoSimulation[^>]*?(/>|>.*?</CoSimulation>)", b"", data,
                              flags=re.S)
                assert b"<CoSimulation" not in data and b"<ModelExchange" in data
            zout.writestr(item, data)
    return Path(target)
