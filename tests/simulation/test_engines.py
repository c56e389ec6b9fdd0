"""Our exported SSP archive in co-simulation engines written by others, run as a user
runs them; each must exit 0 (not only write results) and fly the mission.

Ecos comes from the package registry (ecospy, a test dependency); its binary needs
Debian's libtbb12 (.ci/run installs it). So does libcosim, as libcosimpy (a test dependency
on x86_64 Linux), whose libcosimc needs Debian's libatomic1; libcosim's ``cosim`` command
and OMSimulator build from their public sources: point HELI_COSIM_COSIM or
HELI_COSIM_OMSIMULATOR at a binary to run them here. Ecos and libcosim step every FMU, then pass values (one step of delay per
connection); OMSimulator, like our master, follows the direct feedthrough. Each engine
runs the archive with our Python FMUs and the one with the native FMUs (export-ssp --native).

FMI 3.0 archives (export-ssp --fmi-version 3, Python and native): Ecos 0.7 runs them;
libcosim 0.11 has no FMI 3.0 (its importer knows FMI 1.0 and 2.0 only) and OMSimulator 2.1.3
refuses them ("Unsupported FMI version"); OMSimulator's development version runs them:
point HELI_COSIM_OMSIMULATOR_FMI3 at such a binary.
"""
import csv
import os
import subprocess

import numpy as np
import pytest

from heli_cosim.analysis.tracking import summary
from heli_cosim.cli.main import main

from support.chost import clean_environment, ecos_binary, libcosim_process
from support.system import missing

STOP = 200.0


@pytest.fixture(scope="module", params=["python", "native"])
def archive(request, tmp_path_factory):
    """Our archive with the Python FMUs, then with the four native ones."""
    path = tmp_path_factory.mktemp("engines") / "heli.ssp"
    native = ["--native"] if request.param == "native" else []
    assert main(["export-ssp", str(path), "--mission", "square", *native]) == 0
    return path


@pytest.fixture(scope="module", params=["python", "native"])
def archive3(request, tmp_path_factory):
    """Our FMI 3.0 archive with the Python FMUs, then with the four native ones."""
    path = tmp_path_factory.mktemp("engines3") / "heli.ssp"
    native = ["--native"] if request.param == "native" else []
    assert main(["export-ssp", str(path), "--mission", "square", "--fmi-version", "3",
                 *native]) == 0
    return path


def read_csv(path, rename):
    with open(path, newline="") as f:
        reader = csv.reader(f, skipinitialspace=True)
        head = [h.strip() for h in next(reader)]
        rows = np.array([[float(x) for x in row] for row in reader if row])
    data = {rename(h): rows[:, i] for i, h in enumerate(head)}
    keep = np.r_[np.diff(data["time"]) > 1e-9, True]          # one row per time point
    return {k: v[keep] for k, v in data.items()}


def check_flight(data, elevation_peak, travel_peak):
    assert data["time"][-1] == pytest.approx(STOP)
    assert len(data["time"]) == 20001
    e = summary(data, "square")["errors_deg"]
    print(e)
    assert data["reference.travel_ref"].max() > np.radians(19)      # the mission was flown
    assert e["elevation"]["peak"] < elevation_peak
    assert e["travel"]["peak"] < travel_peak
    assert e["travel"]["steady_max"] < 0.1
    return e


@pytest.mark.parametrize("parallel", [True, False], ids=["parallel", "noParallel"])
def test_ecos_runs_the_archive_and_exits_0(archive, tmp_path, parallel):
    run_ecos(archive, tmp_path, parallel)


@pytest.mark.parametrize("parallel", [True, False], ids=["parallel", "noParallel"])
def test_ecos_runs_the_fmi3_archive_and_exits_0(archive3, tmp_path, parallel):
    run_ecos(archive3, tmp_path, parallel)


def test_jacobi_coupling_reproduces_ecos_to_the_digits_it_prints(archive, tmp_path):
    """Ecos passes every value after all FMUs have stepped: our master's --coupling jacobi
    on the same archive gives Ecos's table, every column it shares with ours, to Ecos's
    six decimals, over the whole 200 s mission; the default (ordered) coupling does not."""
    ecos = run_ecos(archive, tmp_path / "ecos", parallel=False)
    for coupling, agrees in (("jacobi", True), ("ordered", False)):
        out = tmp_path / coupling
        assert main(["run", "--system", str(archive), "--coupling", coupling,
                     "--out", str(out)]) == 0
        ours = read_csv(out / "results.csv", lambda h: h)
        shared = [name for name in ours if name in ecos]
        assert len(shared) == len(ours) == 22
        worst = max(float(np.max(np.abs(ours[k] - ecos[k]))) for k in shared)
        print(coupling, "largest deviation from Ecos", worst)
        assert (worst <= 5.0000001e-7) == agrees, worst


def test_libcosim_from_the_registry_runs_the_archive_and_jacobi_ns_reproduces_it(
        archive, tmp_path):
    """libcosim (libcosimpy, in a process of its own: it must exit 0, unloading included)
    flies the archive; our master's --coupling jacobi-ns (libcosim's nanosecond clock and
    its recording) gives its table to the last bit, every column, over the whole 200 s
    mission; --coupling jacobi (Ecos's clock) does not (an encoder count moves at 137 s)."""
    libcosim = run_libcosim(archive, tmp_path / "libcosim")
    for coupling, identical in (("jacobi-ns", True), ("jacobi", False)):
        out = tmp_path / coupling
        assert main(["run", "--system", str(archive), "--coupling", coupling,
                     "--out", str(out)]) == 0
        ours = read_csv(out / "results.csv", lambda h: h)
        assert sorted(ours) == sorted(libcosim) and len(ours) == 22
        assert len(ours["time"]) == len(libcosim["time"]) == 20001
        worst = max(float(np.max(np.abs(ours[k] - libcosim[k]))) for k in ours)
        print(coupling, "largest deviation from libcosim", worst)
        assert (worst == 0.0) == identical, worst


def run_libcosim(archive, tmp_path):
    out = tmp_path / "libcosim.csv"
    done = libcosim_process(archive, out, STOP, 0.01)
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]
    data = read_csv(out, lambda h: h)
    check_flight(data, 0.3, 3.0)
    return data


def run_ecos(archive, tmp_path, parallel):
    tmp_path.mkdir(parents=True, exist_ok=True)
    ecos, why_not = ecos_binary(tmp_path)
    if ecos is None:
        missing(why_not)
    command = [str(ecos), "simulate", "--path", str(archive), "--stopTime", str(STOP),
               "--stepSize", "0.01"] + ([] if parallel else ["--noParallel"])
    done = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True,
                          env=clean_environment(), timeout=600)
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]
    data = read_csv(tmp_path / "heli.csv",
                    lambda h: h.replace("::", ".").replace("[REAL]", "").replace("[INT]", ""))
    check_flight(data, 0.3, 3.0)
    return data


def engine(variable):
    path = os.environ.get(variable)
    if not path:
        pytest.skip(f"set {variable} to the engine's binary to run it (built from its "
                    "public sources)")
    return path


def test_libcosim_runs_the_archive_and_exits_0(archive, tmp_path):
    cosim = engine("HELI_COSIM_COSIM")
    done = subprocess.run([cosim, "run", str(archive), "-d", str(STOP), "--output-dir",
                           str(tmp_path)], capture_output=True, text=True,
                          env=clean_environment(), timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    data = {}
    for component in ("plant", "reference", "position_ctrl", "attitude_ctrl"):
        (path,) = tmp_path.glob(f"{component}_*.csv")
        part = read_csv(path, lambda h: "time" if h == "Time" else f"{component}.{h}")
        data.update(part)
    check_flight(data, 0.3, 3.0)


def test_omsimulator_runs_the_archive_unmodified_and_exits_0(archive, tmp_path):
    """As exported: no renaming, no annotation added by hand (it aborted on both)."""
    run_omsimulator(engine("HELI_COSIM_OMSIMULATOR"), archive, tmp_path)


def test_omsimulator_runs_the_fmi3_archive_and_exits_0(archive3, tmp_path):
    run_omsimulator(engine("HELI_COSIM_OMSIMULATOR_FMI3"), archive3, tmp_path)


def run_omsimulator(oms, archive, tmp_path):
    done = subprocess.run([oms, f"--stopTime={STOP:g}", "--resultFile=oms.csv", str(archive)],
                          cwd=tmp_path, capture_output=True, text=True,
                          env=clean_environment(), timeout=600)
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]
    errors = [line for line in done.stdout.lower().splitlines() if line.startswith("error")]
    assert not errors, done.stdout                       # (its summary says "0 errors")
    data = read_csv(tmp_path / "oms.csv",
                    lambda h: h.replace("heli_cosim.helicopter.", ""))
    e = check_flight(data, 0.2, 2.6)
    # no connection delay: the same tracking as our master's (0.157°, 2.42°)
    assert e["travel"]["peak"] > 2.40
