"""heli-cosim validate: our FMUs and the native ones pass; broken replacements fail, named."""
import zipfile

import pytest
from pythonfmu import FmuBuilder

from heli_cosim.blocks.python_fmus import BLOCKS

from support.cli import cli

# A stand-in plant as someone else might write it, in variants that break the contract.
BROKEN_PLANT = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class {name}(Fmi2Slave):
    """A crude plant: elevation and pitch integrate the voltages."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.Vf = self.Vb = 0.0
        self.elevation = self.pitch = self.travel = 0.0
        self.register_variable(Real("Vf", causality=Fmi2Causality.input))
        {vb}
        for name in ("elevation", "pitch", "travel"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))

    def do_step(self, t, h):
        self.elevation += h * 0.1 * (self.Vf + self.Vb)
        self.pitch += h * {sign} 0.5 * (self.Vf - self.Vb)
        return True
'''
VARIANTS = {
    "MissingInputPlant": ("", "+"),
    "WrongCausalityPlant": ('self.register_variable(Real("Vb", causality=Fmi2Causality.output))',
                            "+"),
    "SwappedSignPlant": ('self.register_variable(Real("Vb", causality=Fmi2Causality.input))',
                         "-"),
}


@pytest.fixture(scope="module")
def broken(tmp_path_factory):
    out = tmp_path_factory.mktemp("broken")
    fmus = {}
    for name, (vb, sign) in VARIANTS.items():
        script = out / f"{name.lower()}.py"
        script.write_text(BROKEN_PLANT.format(name=name, vb=vb, sign=sign))
        fmus[name] = FmuBuilder.build_FMU(script, dest=out / "fmus")
    return fmus


@pytest.mark.parametrize("block", ["plant", "position_ctrl", "attitude_ctrl", "reference"])
def test_our_fmus_pass(fmus, block, capsys):
    code, out, _ = cli(capsys, "validate", fmus[block], "--block", block)
    assert code == 0, out
    assert "result: PASS (0 failures" in out
    assert out.count("behaviour:") == 2 and "[FAIL]" not in out


@pytest.mark.parametrize("block", BLOCKS)
def test_native_blocks_pass(native_fmus, capsys, block):
    code, out, _ = cli(capsys, "validate", native_fmus[block], "--block", block)
    assert code == 0, out
    assert "result: PASS (0 failures, 0 warnings" in out
    assert out.count("behaviour:") == 2 and "[FAIL]" not in out


def test_missing_input(broken, capsys):
    code, out, _ = cli(capsys, "validate", broken["MissingInputPlant"], "--block", "plant")
    assert code == 1
    assert "[FAIL] input 'Vb': missing" in out
    assert "behaviour: not run" in out


def test_wrong_causality(broken, capsys):
    code, out, _ = cli(capsys, "validate", broken["WrongCausalityPlant"], "--block", "plant")
    assert code == 1
    assert "[FAIL] input 'Vb': causality is 'output'" in out


def test_swapped_sign_is_caught_by_the_smoke_test(broken, capsys):
    code, out, _ = cli(capsys, "validate", broken["SwappedSignPlant"], "--block", "plant")
    assert code == 1
    # the connectors are fine (no units declared: a warning) ...
    assert "[warn] input 'Vb': Real, no unit declared ('V' assumed)" in out
    assert "[FAIL] input" not in out and "[FAIL] output" not in out
    # ... the sign is not
    assert "[FAIL] behaviour: Vf > Vb tilts the pitch positive (pitch -1.0000 rad" in out
    assert "[ok  ] behaviour: equal voltages lift the elevation" in out


def test_wrong_unit(fmus, tmp_path, capsys):
    """Our plant with the elevation declared in degrees: the unit check fails."""
    bad = tmp_path / "DegreesPlant.fmu"
    with zipfile.ZipFile(fmus["plant"]) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                at = text.index('name="elevation"')
                end = text.index("</ScalarVariable>", at)
                text = text[:at] + text[at:end].replace('unit="rad"', 'unit="deg"') + text[end:]
                data = text.encode()
            zout.writestr(item, data)
    code, out, _ = cli(capsys, "validate", bad, "--block", "plant")
    assert code == 1
    assert "[FAIL] output 'elevation': unit is 'deg', 'rad' expected" in out


def test_wrong_block_and_missing_file(fmus, tmp_path, capsys):
    code, out, _ = cli(capsys, "validate", fmus["reference"], "--block", "attitude_ctrl")
    assert code == 1 and "[FAIL] input 'elevation': missing" in out
    code, _, err = cli(capsys, "validate", tmp_path / "none.fmu", "--block", "plant")
    assert code == 2 and "none.fmu" in err
