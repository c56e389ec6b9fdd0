"""Model-exchange FMUs of our own for the tests: LinearExchange (tests/fmus/linear_exchange),
a hand-written FMI 2.0 model-exchange FMU in C, compiled by the system C compiler; its
parameters make it a lag, a step source, a sawtooth or a half of an algebraic loop."""
import zipfile
from pathlib import Path

import fmpy

from heli_cosim.building.toolchain import compile_shared

SOURCE = Path(__file__).parent / "fmus" / "linear_exchange"


def build_linear_exchange(folder, feedthrough=False):
    """LinearExchange.fmu built into folder; ``feedthrough``: its description declares y
    dependent on the input u (for d != 0), else on the state alone."""
    folder = Path(folder)
    name = "LinearExchangeFeedthrough" if feedthrough else "LinearExchange"
    binaries = folder / f"{name}.tree" / "binaries" / fmpy.platform
    binaries.mkdir(parents=True, exist_ok=True)
    binary = compile_shared([SOURCE / "model.c"], binaries / "LinearExchange.so",
                            libraries=["m"])
    text = (SOURCE / "modelDescription.xml").read_text().replace(
        "{Y_DEPENDENCIES}", "1 3" if feedthrough else "1")
    fmu = folder / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", text)
        z.write(binary, f"binaries/{fmpy.platform}/LinearExchange.so")
    return fmu
