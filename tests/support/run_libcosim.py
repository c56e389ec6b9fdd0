"""Our archive in libcosim from the package registry (libcosimpy, whose wheel bundles
libcosimc; it needs Debian's libatomic1 beside glibc and libstdc++), as a user's script
drives it: every Real output of every component recorded from t = 0 to the stop time.

    python run_libcosim.py ARCHIVE OUT.csv STOP STEP

libcosimpy's time-series observer keeps 10 000 samples unless told more, and its
time_series_real_samples drops one (it takes step number 0 for an empty slot): the
samples are read with the C call itself.
"""
import csv
import sys
from ctypes import c_double, c_int, c_int64, c_size_t, c_uint32
from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy._internal import libcosimc

archive, out, stop, step = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
log_output_level(CosimLogLevel.WARNING)
execution = CosimExecution.from_ssp_file(archive, step_size=round(step * 1e9))
outputs = [(s.index, s.name.decode(), v.name.decode(), v.reference)
           for s in execution.slave_infos() for v in execution.slave_variables(s.index)
           if v.causality == CosimVariableCausality.OUTPUT.value
           and v.type == CosimVariableType.REAL.value]
n = round(stop / step) + 1
observer = CosimObserver.create_time_series(buffer_size=n + 10)   # default keeps 10000
assert execution.add_observer(observer)
for s, _, _, r in outputs:
    assert observer.start_time_series(s, r, CosimVariableType.REAL)
assert execution.simulate_until(round(stop * 1e9)), "simulate_until failed"
# the C call itself: the wrapper's time_series_real_samples drops a sample (it counts the
# step numbers that are 0, step 0's included, as empty)
samples = libcosimc().cosim_observer_slave_get_real_samples
samples.restype = c_int64
columns, times = [], None
for s, _, _, r in outputs:
    values, steps, points = (c_double * n)(), (c_int64 * n)(), (c_int64 * n)()
    got = samples(observer.ptr(), c_int(s), c_uint32(r), c_int64(0), c_size_t(n),
                  values, steps, points)
    assert got == n, (got, n)
    assert times is None or list(points) == times
    times = list(points)
    columns.append(list(values))
with open(out, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["time"] + [f"{c}.{v}" for _, c, v, _ in outputs])
    for k, ns in enumerate(times):
        w.writerow([repr(ns / 1e9)] + [repr(col[k]) for col in columns])
