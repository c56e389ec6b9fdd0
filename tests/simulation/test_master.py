"""The master's instance reuse (keep_instances): fmi2Reset between runs of a campaign."""
import numpy as np

from heli_cosim.cli.main import make_system
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder


def run(master, stop=3.0):
    memory = MemoryRecorder()
    result = master.run(stop, [memory])
    return result, memory.arrays()


def test_reset_instances_give_the_same_run_as_new_ones():
    system = make_system("square")
    fresh = run(Master(system))[1]
    master = Master(system, keep_instances=True)
    try:
        for _ in range(3):
            result, data = run(master)
            assert result.completed
            for name in fresh:
                assert np.array_equal(data[name], fresh[name]), name
        instances = {n: c.instance for n, c in master.components.items()}
        run(master)
        # the same fmpy instances, reset rather than loaded again
        assert {n: c.instance for n, c in master.components.items()} == instances
    finally:
        master.close()


def test_a_failed_run_frees_the_instances_and_the_next_one_loads_them_again():
    system = make_system("hover")
    master = Master(system, keep_instances=True)
    try:
        assert run(master, 0.5)[0].completed
        system.set_parameter("plant", "Vop", -1.0)
        result, _ = run(master, 0.5)
        assert not result.completed and "Vop" in result.error
        assert master.components == {}
        system.set_parameter("plant", "Vop", 14.9)
        result, data = run(master, 0.5)
        assert result.completed and len(data["time"]) == 51
    finally:
        master.close()


def test_the_compiled_loop_equals_the_python_loop_bit_for_bit():
    """The master's compiled hot path (stepper.c) against its Python loop, the reference:
    every column of the square mission, with encoders and with ideal sensors, and a
    decimated recording."""
    for encoders in (True, False):
        system = make_system("square")
        if not encoders:
            for axis in "ept":
                system.set_parameter("plant", f"counts_{axis}", 0)
        runs = {}
        for compiled in (True, False):
            master = Master(system, compiled=compiled)
            memory = MemoryRecorder()
            assert master.run(60.0, [memory], record_every=7).completed
            assert master.loop_used == ("compiled" if compiled else "python")
            runs[compiled] = memory.arrays()
        assert len(runs[True]["time"]) == len(runs[False]["time"]) == 859
        for name in runs[False]:
            assert np.array_equal(runs[True][name], runs[False][name]), name


def test_an_early_end_in_the_compiled_loop_is_reported_as_in_the_python_loop(tmp_path):
    """A plant whose doStep returns fmi2Discard at t = 0.5 s (plain pythonfmu, its outputs
    declared free of direct feedthrough, so that no algebraic loop forms; pythonfmu says
    fmi2Terminated with it, fmi2LastSuccessfulTime the step's start: the FMU ended the
    simulation inside that step): the same end, steps, last recorded time and rows in
    both loops."""
    from pathlib import Path
    from pythonfmu import FmuBuilder
    built = FmuBuilder.build_FMU(Path(__file__).parents[1] / "fmus" / "failing_plant.py",
                                 dest=tmp_path)
    plant = without_feedthrough(Path(built), tmp_path / "FailingPlant.fmu")
    results = {}
    for compiled in (True, False):
        system = make_system("hover", replaces=[f"plant={plant}"],
                             sets=["plant.fail_at=0.5"])
        master = Master(system, compiled=compiled)
        memory = MemoryRecorder()
        results[compiled] = (master.run(1.0, [memory]), memory.arrays(), master.loop_used)
    (a, rows_a, used_a), (b, rows_b, used_b) = results[True], results[False]
    assert (used_a, used_b) == ("compiled", "python")
    assert a.completed and str(a.ended) == str(b.ended) == (
        "plant: the FMU ended the simulation in its doStep at t = 0.5 s "
        "(fmi2Discard, fmi2Terminated)")
    assert not a.ended.reached and a.steps == b.steps == 50
    assert a.last_time == b.last_time == 0.5 and len(rows_a["time"]) == 51
    for name in rows_b:
        assert np.array_equal(rows_a[name], rows_b[name]), name


def without_feedthrough(fmu, out):
    """A copy of a pythonfmu FMU whose outputs declare no direct dependencies (pythonfmu
    writes no dependencies, which FMI 2.0 reads as: on every input)."""
    import re
    import zipfile
    with zipfile.ZipFile(fmu) as z:
        items = {item: z.read(item) for item in z.namelist()}
    xml = items["modelDescription.xml"].decode()
    xml = re.sub(r'<Unknown index="(\d+)"\s*/>', r'<Unknown index="\1" dependencies=""/>',
                 xml.split("<InitialUnknowns>")[0]) + (
        "<InitialUnknowns>" + xml.split("<InitialUnknowns>")[1] if "<InitialUnknowns>" in xml
        else "")
    items["modelDescription.xml"] = xml.encode()
    with zipfile.ZipFile(out, "w") as z:
        for item, data in items.items():
            z.writestr(item, data)
    return out


def test_results_csv_is_the_same_text_from_either_loop(tmp_path):
    """The compiled loop's chunks are written by the CSV writer process with the same
    text as the Python loop's rows."""
    from heli_cosim.output.recorders import CsvRecorder
    system = make_system("square")
    for compiled in (True, False):
        assert Master(system, compiled=compiled).run(
            30.0, [CsvRecorder(tmp_path / f"{compiled}.csv")]).completed
    text = (tmp_path / "True.csv").read_bytes()
    assert text == (tmp_path / "False.csv").read_bytes()
    assert text.count(b"\r\n") == 3002


def test_the_summary_and_figure_series_are_the_same_from_either_loop():
    """LoopRecorder takes the compiled loop's blocks in the same 5000-row chunks as rows
    one by one: the same summary dict and series, to the last bit."""
    import json
    from heli_cosim.helicopter.loop_recorder import LoopRecorder
    system = make_system("square")
    out = {}
    for compiled in (True, False):
        loop = LoopRecorder("square", (-16.55, 16.55))
        assert Master(system, compiled=compiled).run(45.0, [loop]).completed
        out[compiled] = (json.dumps(loop.report()), loop.series.arrays())
    assert out[True][0] == out[False][0]
    for name, values in out[False][1].items():
        assert np.array_equal(out[True][1][name], values), name
