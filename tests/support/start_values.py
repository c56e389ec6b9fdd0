"""FMUs of ours that keep a value set the way real exporters do, or fail to, for the tests
of the start (tests/fmi/test_start_values.py): each QUIRK of tests/fmus/keeper.py, as a plain
pythonfmu (FMI 2.0) or pythonfmu3 (FMI 3.0) FMU, and as our native C plant (FMI 2.0 and
3.0) whose shipped sources are changed the way such an exporter's code behaves:

* ``reset``: the parameters back to their start values in fmi2SetupExperiment (FMI 3.0:
  fmi3EnterInitializationMode), as 20-sim's FMUs do;
* ``ignore``: a set of ``a1_e`` returns OK and keeps the old value;
* ``recompute``: ``a1_e`` clamped to CLAMP in initialisation.
"""
import shutil
import zipfile
from pathlib import Path

from pythonfmu import FmuBuilder

from heli_cosim.blocks.native import CFLAGS
from heli_cosim.building.toolchain import compile_shared
from heli_cosim.fmi.model_description import load_model_description
from heli_cosim.fmi.standards import standard

from .fmi3_fmus import pythonfmu3_build

HERE = Path(__file__).parents[1] / "fmus"
QUIRKS = ("reset", "ignore", "recompute")
CLAMP = 0.1                          # the native plant's a1_e at most (default 0.09438)

# (quirk, FMI version) -> (file of the plant's sources, text in it, the text put in its
# place); state_setup is fmi2SetupExperiment's, and the first half of FMI 3.0's
# fmi3EnterInitializationMode
_SETUP = "    s->time = start;\n"
NATIVE_EDITS = {
    ("reset", 2): ("instance.c", _SETUP, "    state_reset(s);\n" + _SETUP),
    ("ignore", 2): ("instance.c", "    *var = value;\n    model_initialize(m);",
                    "    if (vr != VR_a1_e) *var = value;\n    model_initialize(m);"),
    ("recompute", 2): ("instance.c", "    model_initialize(&s->model);\n    s->initialized = 1;",
                       f"    if (s->model.p.a1_e > {CLAMP!r}) s->model.p.a1_e = {CLAMP!r};\n"
                       "    model_initialize(&s->model);\n    s->initialized = 1;"),
}
NATIVE_EDITS["reset", 3] = NATIVE_EDITS["reset", 2]
NATIVE_EDITS["ignore", 3] = NATIVE_EDITS["ignore", 2]
NATIVE_EDITS["recompute", 3] = NATIVE_EDITS["recompute", 2]


def keeper(quirk, fmi_version, out_dir):
    """KeeperReset.fmu, Keeper3Ignore.fmu, ...: keeper.py (FMI 2.0) or keeper3.py (FMI
    3.0) with that quirk ("none" keeps all). Module and class are named after the quirk:
    the Python FMUs of one process share its interpreter, where a module of one name is
    imported once."""
    out_dir = Path(out_dir) / f"keeper-{quirk}-{fmi_version}"
    out_dir.mkdir(parents=True, exist_ok=True)
    base = "Keeper" if fmi_version == 2 else "Keeper3"
    model = f"{base}{quirk.capitalize()}"
    script = out_dir / f"{model.lower()}.py"
    text = (HERE / f"{base.lower()}.py").read_text()
    script.write_text(text.replace('QUIRK = "none"', f'QUIRK = "{quirk}"')
                      .replace(f"class {base}(", f"class {model}("))
    if fmi_version == 2:
        return Path(FmuBuilder.build_FMU(script, dest=out_dir))
    return pythonfmu3_build(script, out_dir, model)


def native_plant(quirk, native_plant_fmu, out_dir, edits=None):
    """Our native plant (an FMI 2.0 or 3.0 FMU of ours) recompiled from its own sources
    with the quirk's edit (or ``edits``: [(file, text, text put in its place)]), its
    binary for this machine replaced."""
    md = load_model_description(native_plant_fmu)
    version = standard(md).version
    out_dir = Path(out_dir) / f"plant-{quirk}-{version}"
    sources = out_dir / "sources"
    shutil.rmtree(out_dir, ignore_errors=True)
    with zipfile.ZipFile(native_plant_fmu) as z:
        names = z.namelist()
        for member in names:
            if member.startswith("sources/"):
                z.extract(member, out_dir)
        members = {m: z.read(m) for m in names}
    for file, old, new in edits or [NATIVE_EDITS[quirk, version]]:
        text = (sources / file).read_text()
        assert text.count(old) == 1, f"{file} changed: the {quirk} edit no longer applies"
        (sources / file).write_text(text.replace(old, new))
    binary = standard(md).binary(md)
    built = compile_shared(sorted(sources.glob("*.c")), out_dir / Path(binary).name,
                           [sources], CFLAGS, ["m"])
    fmu = out_dir / Path(native_plant_fmu).name
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        for member, data in members.items():
            z.writestr(member, built.read_bytes() if member == binary else data)
    return fmu


CRANE_SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="crane"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="crane_system">
    <ssd:Elements>
      <ssd:Component name="crane" source="resources/{fmu}" type="application/x-fmu-sharedlibrary">
        <ssd:Connectors>
          <ssd:Connector name="mt0_init" kind="parameter"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="mt0" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="crane">
                <ssv:Parameters>
                  <ssv:Parameter name="mt0_init"><ssv:Real value="{value!r}"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="{stop!r}"/>
</ssd:SystemStructureDescription>
"""


def crane_archive(fmu, path, value=69.0, stop=0.5):
    """An SSP 1.0 archive of one component, the FMU as ``crane``, binding ``mt0_init``
    inline at the component, as the 20-sim crane demo of an engine binds it."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", CRANE_SSD.format(fmu=Path(fmu).name, value=value,
                                                           stop=stop))
        z.write(fmu, f"resources/{Path(fmu).name}")
    return Path(path)
