"""The real-time mode's isolation of the loop (``--real-time`` with ``--rt-priority``,
``--cpu``): what a HIL engineer would otherwise set up by hand around the process.

Inside ``isolated(...)`` the calling thread (the loop's: the compiled loop runs in it,
through ctypes) is SCHED_FIFO at the priority asked (the CPUs' idle states held shallow
with it: /dev/cpu_dma_latency at 0), pinned to the CPU asked, the process's memory locked
(mlockall: no page fault in the loop) and Python's garbage collector frozen and off (no
collection pause inside a period). Each of these can be
refused by the system (EPERM without CAP_SYS_NICE or CAP_IPC_LOCK, a container's
cgroup): that is one warning line in the report, and the run goes on. Everything is
restored on the way out.

SCHED_RESET_ON_FORK keeps the priority from the threads and processes started in the
loop (the CSV writer thread): ``background`` moves it off the loop's CPU and lowers its
nice value; it only uses the standard library (recorders.py calls
it). Linux only; elsewhere each step is reported as not available.
"""
import contextlib
import ctypes
import ctypes.util
import gc
import os
import struct
from pathlib import Path

from ..errors import UsageError

MCL_CURRENT, MCL_FUTURE = 1, 2       # <sys/mman.h> on Linux
CPU_DMA_LATENCY = "/dev/cpu_dma_latency"   # PM QoS: the CPUs' wake-up latency, while open
BACKGROUND_NICE = 10                 # the CSV writer's and the figure's nice value
_ACTIVE = {}                         # while isolated: the loop's "cpu" (None: not pinned)


def checked(priority=None, cpu=None, paced=None):
    """The checked --rt-priority and --cpu (UsageError naming the bad one); ``paced``:
    the run's pacing factor (None: not paced, where neither may be given)."""
    if paced is None and (priority is not None or cpu is not None):
        raise UsageError(f"{'--rt-priority' if priority is not None else '--cpu'} needs "
                         "--real-time (it isolates a paced run's loop)")
    if priority is not None:
        top = os.sched_get_priority_max(os.SCHED_FIFO) if hasattr(os, "SCHED_FIFO") else 99
        if not (isinstance(priority, int) and 1 <= priority <= top):
            raise UsageError(f"--rt-priority must be an integer from 1 to {top}, "
                             f"got {priority}")
    if cpu is not None:
        allowed = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
        if not (isinstance(cpu, int) and cpu in allowed):
            raise UsageError(f"--cpu {cpu}: not a CPU this process may run on "
                             f"({', '.join(map(str, allowed)) or 'none known'})")
    return priority, cpu


def checked_spin(spin, paced=None):
    """The checked --spin-us as seconds (None: 0); a UsageError for a bad one."""
    if spin is None:
        return 0.0
    if paced is None:
        raise UsageError("--spin-us needs --real-time (it is part of a paced run's wait)")
    if not (isinstance(spin, (int, float)) and 0 <= spin < 1):
        raise UsageError(f"--spin-us must be from 0 to 1e6 us, got {spin * 1e6:g}")
    return float(spin)


def background(pid=0):
    """Keep a helper (a process id, or 0: the calling thread) away from the loop while
    one is isolated: off its CPU, at a higher nice value. No-op otherwise (False: no
    loop isolated yet, so that a helper started before the loop may ask again once it
    runs); best effort."""
    if not _ACTIVE:
        return False
    with contextlib.suppress(OSError, AttributeError):
        cpu = _ACTIVE.get("cpu")
        if cpu is not None:
            others = set(_ACTIVE["cpus"]) - {cpu}
            if others:
                os.sched_setaffinity(pid, others)
        os.setpriority(os.PRIO_PROCESS, pid, BACKGROUND_NICE)
    return True


def background_process(process, pacer):
    """The figure's process (a Popen, or None), started before a paced loop: off the loop's
    CPU (``pacer.isolation``'s cpu) and at a higher nice value. Best effort."""
    if process is None:
        return
    with contextlib.suppress(OSError, AttributeError):
        cpu = pacer.isolation.get("cpu")
        others = set(os.sched_getaffinity(0)) - {cpu}
        if cpu is not None and others:
            os.sched_setaffinity(process.pid, others)
        os.setpriority(os.PRIO_PROCESS, process.pid, BACKGROUND_NICE)


def steal_ms(cpu=None):
    """The time a virtual machine's host has taken from the CPU ``cpu`` (None: from all
    of them) since boot, ms (/proc/stat's steal, in ticks of 1/100 s); None where
    unknown. Read before and after the loop (``steal_ms`` in the isolation's report):
    the machine's share of a run's late periods, in the host's own count."""
    name = "cpu" if cpu is None else f"cpu{cpu}"
    try:
        for line in Path("/proc/stat").read_text().splitlines():
            fields = line.split()
            if fields[0] == name and len(fields) > 8:
                return int(fields[8]) * 1000 // os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError):
        return None
    return None


def _libc():
    return ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)


class Isolation:
    """What ``isolated`` did: ``report`` (for summary.json) and ``warnings`` (lines)."""

    def __init__(self, priority, cpu, lock_memory):
        self.priority, self.cpu, self.lock_memory = priority, cpu, lock_memory
        self.warnings = []
        self._stolen = None
        self.report = {"rt_priority": None, "cpu": None, "memory_locked": False,
                       "gc_frozen": False, "cpu_dma_latency_us": None, "steal_ms": None}
        self._undo = contextlib.ExitStack()

    def _warn(self, what, error):
        text = os.strerror(error) if isinstance(error, int) else str(error)
        self.warnings.append(f"{what} ({text}); the run goes on without it")

    def _schedule(self):
        try:
            old = os.sched_getscheduler(0), os.sched_getparam(0)
            flags = os.SCHED_FIFO | getattr(os, "SCHED_RESET_ON_FORK", 0)
            os.sched_setscheduler(0, flags, os.sched_param(self.priority))
        except (OSError, AttributeError) as error:
            self._warn(f"--rt-priority {self.priority}: SCHED_FIFO not allowed",
                       getattr(error, "errno", None) or error)
            return
        self.report["rt_priority"] = self.priority
        self._undo.callback(os.sched_setscheduler, 0, old[0], old[1])

    def _pin(self):
        try:
            old = os.sched_getaffinity(0)
            os.sched_setaffinity(0, {self.cpu})
        except (OSError, AttributeError) as error:
            self._warn(f"--cpu {self.cpu}: could not pin the loop", error)
            return
        self.report["cpu"] = self.cpu
        self._undo.callback(os.sched_setaffinity, 0, old)

    def _lock(self):
        try:
            libc = _libc()
            failed = libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0
        except (OSError, AttributeError) as error:
            self._warn("memory not locked (mlockall)", error)
            return
        if failed:
            self._warn("memory not locked (mlockall)", ctypes.get_errno())
            return
        self.report["memory_locked"] = True
        self._undo.callback(libc.munlockall)

    def _hold_idle_states(self):
        """Ask the kernel for CPU wake-ups within 0 us while the loop runs (PM QoS,
        /dev/cpu_dma_latency, held as long as the file is open), as cyclictest does:
        a CPU in a deep idle state can take 100 us and more to wake for the next period.
        Without a cpuidle driver (a VM's plain HLT) it changes nothing."""
        try:
            fd = os.open(CPU_DMA_LATENCY, os.O_WRONLY)
        except OSError as error:
            self._warn(f"CPU idle states not held shallow ({CPU_DMA_LATENCY})", error.errno)
            return
        try:
            os.write(fd, struct.pack("i", 0))
        except OSError as error:
            os.close(fd)
            self._warn(f"CPU idle states not held shallow ({CPU_DMA_LATENCY})", error.errno)
            return
        self.report["cpu_dma_latency_us"] = 0
        self._undo.callback(os.close, fd)

    def __enter__(self):
        if self.lock_memory:
            self._lock()
        enabled = gc.isenabled()
        gc.collect()
        gc.freeze()
        gc.disable()
        self.report["gc_frozen"] = True
        self._undo.callback(lambda: (gc.unfreeze(), enabled and gc.enable()))
        cpus = self._cpus()
        if self.cpu is not None:
            self._pin()
        if self.priority is not None:
            self._schedule()
            self._hold_idle_states()
        _ACTIVE.update(cpu=self.report["cpu"], cpus=cpus)
        self._undo.callback(_ACTIVE.clear)
        self._stolen = steal_ms(self.report["cpu"])
        return self

    @staticmethod
    def _cpus():
        """The CPUs the process may use (before the loop is pinned)."""
        try:
            return sorted(os.sched_getaffinity(0))
        except (OSError, AttributeError):
            return list(range(os.cpu_count() or 1))

    def __exit__(self, *exc):
        self._undo.close()
        stolen = steal_ms(self.report["cpu"])
        if stolen is not None and self._stolen is not None:
            self.report["steal_ms"] = stolen - self._stolen


def isolated(priority=None, cpu=None, lock_memory=True, warn=None):
    """``with isolated(priority, cpu) as isolation:`` the loop's thread isolated (see the
    module); ``warn(line)`` is told of each step the system refused."""
    isolation = Isolation(priority, cpu, lock_memory)

    @contextlib.contextmanager
    def scope():
        with isolation:
            for line in isolation.warnings:
                if warn:
                    warn(line)
            yield isolation
    return scope()


def probe(seconds, priority=None, cpu=None, period=0.01, window=0.005, threshold=1e-4,
          kept=10000, warn=None):
    """What this machine gives a thread isolated as the loop would be (``priority``,
    ``cpu``), measured by stepper.c's stepper_probe: ``seconds`` of ``period``-long
    periods, each a sleep to its absolute start and ``window`` s of spinning. A dict:
    how late the sleeps woke (percentiles and max, ms: what a loop that sleeps meets),
    the gaps in the spins longer than ``threshold`` (count over 0.1, 0.3 and 1 ms, the
    largest, their sum, the ten largest with when they began: what a loop that spins
    meets); None without the compiled stepper. No paced run here can be released closer
    to its deadlines than these."""
    import numpy as np
    from ..master.stepper import library
    lib = library()
    if lib is None:
        return None
    doubles = ctypes.POINTER(ctypes.c_double)
    n = int(seconds / period + 0.5)
    wake, gaps, at = np.zeros(n), np.zeros(kept), np.zeros(kept)
    with isolated(priority, cpu, warn=warn) as isolation:
        count = lib.stepper_probe(seconds, period, window, threshold,
                                  wake.ctypes.data_as(doubles), gaps.ctypes.data_as(doubles),
                                  at.ctypes.data_as(doubles), kept)
    gaps, at = gaps[:min(count, kept)], at[:min(count, kept)]
    order = np.argsort(gaps)[::-1]
    return {"seconds": seconds, "period_ms": period * 1e3, "window_ms": window * 1e3,
            "wake_ms": {f"p{q:g}": float(np.percentile(wake, q) * 1e3)
                        for q in (50, 99, 99.9, 100)},
            "wakes_over_1ms": int(np.count_nonzero(wake > 1e-3)),
            "threshold_ms": threshold * 1e3, "gaps": int(count),
            "gaps_over_ms": {f"{limit:g}": int(np.count_nonzero(gaps > limit * 1e-3))
                             for limit in (0.1, 0.3, 1.0)},
            "largest_gap_ms": float(gaps.max() * 1e3) if len(gaps) else 0.0,
            "gaps_total_ms": float(gaps.sum() * 1e3),
            "largest": [{"at_s": float(at[i]), "ms": float(gaps[i] * 1e3)}
                        for i in order[:10]],
            "isolation": isolation.report}


def probe_text(found):
    """The lines ``heli-cosim latency`` prints of a probe's figures."""
    iso, wake, over = found["isolation"], found["wake_ms"], found["gaps_over_ms"]
    how = (f"SCHED_FIFO {iso['rt_priority']}" if iso["rt_priority"] is not None
           else "normal priority") + (f", CPU {iso['cpu']}" if iso["cpu"] is not None else "")
    largest = ", ".join(f"{g['ms']:.3f} ms at {g['at_s']:.1f} s" for g in found["largest"][:5])
    return "\n".join([
        f"{found['seconds']:g} s of {found['period_ms']:g} ms periods, a thread at {how}:",
        f"  woke after its sleep late by [ms]: p50 {wake['p50']:.3f}, p99 {wake['p99']:.3f}, "
        f"p99.9 {wake['p99.9']:.3f}, max {wake['p100']:.3f} ({found['wakes_over_1ms']} over "
        "1 ms): what a loop that sleeps meets",
        f"  the CPU taken from it while it spun {found['window_ms']:g} ms a period: "
        f"{found['gaps']} times over {found['threshold_ms']:g} ms, {over['0.3']} over 0.3 ms, "
        f"{over['1']} over 1 ms, {found['gaps_total_ms']:.1f} ms in all; the longest "
        f"{found['largest_gap_ms']:.3f} ms" + (f" ({largest})" if largest else ""),
        "  no paced run here is released closer to its deadlines than this"])
