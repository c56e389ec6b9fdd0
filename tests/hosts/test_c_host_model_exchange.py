"""The native plant imported as model exchange by a plain C host (tests/harness/me_host.c),
no Python in the process: the host's own solver, classical RK4 at 10 ms with the event
indicators checked at the end of each step, is the CS plant's integrator, so the model
exchange gives the CS plant's states bit for bit, into the upper elevation stop and
resting there (the event's reset is the CS plant's stop); under valgrind, no error."""
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description

from heli_cosim.blocks.native import ensure_native
from heli_cosim.fmus.plant.model import HelicopterPlantModel

from support.chost import build_me_host, clean_environment, extracted
from support.system import need_program


@pytest.mark.parametrize("valgrind", [False, True], ids=["plain", "valgrind"])
def test_the_native_plant_as_model_exchange_in_a_c_host_is_the_cs_plant(tmp_path, valgrind):
    if valgrind:
        need_program("valgrind")
    fmu = ensure_native(["plant"], "2.0")["plant"]
    md = read_model_description(str(fmu))
    binary, _, guid, uri = extracted(fmu, md, tmp_path / "fmu")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    steps, vf, vb = 300 if valgrind else 1000, 10.0, 10.0     # 3 s, 10 s: up to the stop
    command = [str(build_me_host(tmp_path)), str(binary), guid, uri, "6", "4",
               str(vr["Vf"]), str(vr["Vb"]), repr(vf), repr(vb), "0.01", str(steps)]
    if valgrind:
        command = ["valgrind", "--error-exitcode=99", "--leak-check=full", "--quiet", *command]
    done = subprocess.run(command, capture_output=True, text=True, env=clean_environment(),
                          timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    me = np.array([[float(v) for v in line.split()[1:]] for line in lines
                   if line.startswith("x ")])
    events = int(lines[-1].split()[1])
    model = HelicopterPlantModel()
    model.Vf, model.Vb = vf, vb
    cs = []
    for i in range(steps):
        model.step(i * 0.01, 0.01)
        cs.append([i * 0.01 + 0.01, *model.x])      # (the host's t + h)
    cs = np.array(cs)
    assert me.shape == cs.shape
    assert np.array_equal(me, cs)                             # to the bit
    top = model.p.elevation_max
    if not valgrind:
        assert events == 1 and np.sum(me[:, 1] == top) > 100  # one impact, then resting
