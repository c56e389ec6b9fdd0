"""Benchmark: how well a paced run (``--real-time``) keeps the wall clock, and the goals of
the real-time mode. For our native FMUs and our Python FMUs it flies the mission paced at
the factor, five ways: the Python loop's pacing (as every paced run was before the
compiled loop paced; forced here), the compiled loop (an absolute-deadline sleep in C),
the compiled loop isolated (``--rt-priority``, optionally ``--cpu``), isolated with the
last ``--spin-us`` of each wait spun (a late wake-up absorbed), and isolated with 90 %
of each period spun (the CPU hardly ever idles, so a virtual machine's vCPU is not
descheduled by its host between two periods; a time the CPU was taken from the loop is
seen as a gap in its spin), each writing its output folder as ``heli-cosim run`` does, and
prints the lateness of the periods' starts (summary["real_time"]) side by side, with the late periods that a
gap in the spin alone made late (summary["real_time"]["machine_stalls"]). Then it checks
the goals on the isolated runs: native, no period late by more than 1 ms and the 99.9th
percentile under 0.3 ms; Python, none late by more than 2 ms. Last, a thread isolated as
the loop spins as long as a run lasts and counts the gaps the machine leaves it
(``realtime.probe``): a floor no loop can beat here. Run by hand (the default is 200 s a
run: over 30 minutes for all ways).

``--long 200,1800`` instead flies the HIL options (``heli-cosim run --native --real-time
--rt-priority 80 --cpu N --spin-us 500``, a process of its own) for each of those
durations (1800: 30 minutes, 180 000 periods), as a test rig is signed off: the machine
probed right before and right after each run (``--probe-seconds``), and the run's late
periods split by cause into its own and the machine's
(summary["real_time"]["late_periods"], lateness.py), with the time its hand-overs to
Python took over its first and its last tenth (a cost that grew with the run would show
there). Goals, at every duration: none of the run's own periods late by more than 1 ms,
the 99.9th percentile under 0.05 ms; the machine's late periods are counted and named.

    python benchmarks/bench_realtime.py [--stop-time 200] [--factor 1] [--rt-priority 80]
                                        [--cpu N] [--spin-us 500] [--fmus native,python]
                                        [--ways "isolated,isolated+long spin"] [--no-machine]
    python benchmarks/bench_realtime.py --long 200,1800 --cpu 1 [--probe-seconds 60]
"""
import argparse
import contextlib
import json
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import heli_cosim
from heli_cosim.master import stepper

WAYS = ("python loop", "compiled", "isolated", "isolated+spin", "isolated+long spin")
GOALS = {"native": {"max": 1.0, "p99.9": 0.3}, "python": {"max": 2.0}}     # ms
LONG_GOALS = {"own max": 1.0, "p99.9": 0.05}          # ms, the --long runs (HIL options)


@contextlib.contextmanager
def python_loop():
    """The Python loop for every run, as paced runs took it before."""
    applicable = stepper.applicable
    stepper.applicable = lambda master: False
    try:
        yield
    finally:
        stepper.applicable = applicable


def paced(fmus, args, way, stop_time=None):
    """One paced run of the mission: its summary's real_time figures."""
    options = dict(stop_time=stop_time or args.stop_time, real_time=args.factor,
                   native=fmus == "native")
    if way.startswith("isolated"):
        options.update(rt_priority=args.rt_priority, cpu=args.cpu)
    if way == "isolated+spin":
        options.update(spin=args.spin_us * 1e-6)
    if way == "isolated+long spin":     # 90 % of the period spun: the CPU hardly idles
        options.update(spin=0.9 * 0.01 / args.factor)
    with tempfile.TemporaryDirectory() as out, warnings.catch_warnings():
        warnings.simplefilter("ignore")          # the figures below say it all
        with python_loop() if way == "python loop" else contextlib.nullcontext():
            result = heli_cosim.simulate(args.mission, output_dir=out, **options)
    return result.summary["real_time"]


def line(fmus, way, f):
    late = f["lateness_ms"]
    stalls = f.get("machine_stalls")
    seen = (f"{stalls['periods_late_by_stall']:5d} {stalls['largest_ms']:8.3f}"
            if stalls else f"{'':5s} {'':8s}")
    return (f"{fmus:7s} {way:18s} {f['loop']:9s} {late['p50']:7.3f} {late['p99']:7.3f} "
            f"{late['p99.9']:7.3f} {late['max']:7.3f}  {f['periods_late']:6d}  "
            f"{f['overrun_count']:4d}  {f['achieved_factor']:.5f} {seen}")


def machine(args, seconds=None):
    """The machine's own gaps: a thread isolated as the loop is, spinning for as long as a
    run lasts (realtime.probe)."""
    from heli_cosim.realtime.isolation import probe, probe_text
    found = probe(seconds or args.stop_time / args.factor, args.rt_priority, args.cpu)
    if found is None:
        return "  machine: no compiled stepper (no C compiler)"
    return "  machine: " + probe_text(found).replace("\n", "\n  ")


def goals_met(fmus, f):
    """Lines saying whether an isolated run met its goals."""
    out = []
    for key, limit in GOALS[fmus].items():
        value = f["lateness_ms"][key]
        out.append(f"  goal {fmus} {key} lateness < {limit:g} ms: {value:.3f} ms "
                   f"{'met' if value < limit else 'NOT met'}")
    return out


def load():
    """The machine's load average over the last minute (the figures depend on it)."""
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def causes_text(f):
    """The lines of a run's late periods by cause, own and the machine's, with times."""
    out = []
    for side in ("own", "machine"):
        part = f["late_periods"][side]
        counts = ", ".join(f"{c} {n}" for c, n in part["by_cause"].items() if n) or "none"
        when = ", ".join(f"{e['time_s']:g} s {e['lateness_ms']:.2f} ms {e['cause']}"
                         + (" (carried)" if e["carried"] else "")
                         for e in part["listed"][:8])
        whose = "the run's own" if side == "own" else "the machine's"
        out.append(f"    {whose}: {part['count']} late, largest {part['max_ms']:.3f} ms "
                   f"({counts})" + (f"; at {when}" if when else ""))
    h = f["handover_ms"]
    if h:
        out.append(f"    hand-overs to Python: {h['count']}, p50 {h['p50']:.3f} ms, max "
                   f"{h['max']:.3f} ms; first tenth p50 {h['first_tenth']['p50']:.3f} / max "
                   f"{h['first_tenth']['max']:.3f}, last tenth p50 "
                   f"{h['last_tenth']['p50']:.3f} / max {h['last_tenth']['max']:.3f} ms; "
                   f"longest wait for the GIL {h['gil_max'] or 0:.3f} ms")
    return out


def command_run(args, seconds):
    """``heli-cosim run`` with the HIL options of docs/realtime.md, in a process of its
    own as on a rig (results.csv streamed, nothing kept in memory): its real_time."""
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "heli_cosim.cli.main", "run", "--mission",
                   args.mission, "--native", "--stop-time", f"{seconds:g}", "--real-time",
                   f"{args.factor:g}", "--rt-priority", str(args.rt_priority),
                   "--spin-us", f"{args.spin_us:g}", "--out", out]
        if args.cpu is not None:
            command += ["--cpu", str(args.cpu)]
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            raise SystemExit(f"{' '.join(command)}: exit {done.returncode}: {done.stderr}")
        return json.loads((Path(out) / "summary.json").read_text())["real_time"]


def long_runs(args):
    """--long: the HIL options for each duration, the machine probed before and after."""
    print(f"the {args.mission} mission at x{args.factor:g}, native FMUs, --rt-priority "
          f"{args.rt_priority}" + (f" --cpu {args.cpu}" if args.cpu is not None else "")
          + f" --spin-us {args.spin_us:g}; probes of {args.probe_seconds:g} s before and "
          "after each run", flush=True)
    for seconds in (float(d) for d in args.long.split(",")):
        print(f"load {load():.2f}, before:\n  " + machine(args, args.probe_seconds)
              .replace("\n", "\n  "), flush=True)
        f = command_run(args, seconds)
        late = f["lateness_ms"]
        own = f["late_periods"]["own"]
        print(f"{seconds:g} s ({f['steps']} periods), load {load():.2f}: lateness p50 "
              f"{late['p50']:.4f}, p99 {late['p99']:.4f}, p99.9 {late['p99.9']:.4f}, max "
              f"{late['max']:.3f} ms; {f['periods_late']} late (> "
              f"{f['deadline_threshold_ms']:g} ms), {f['overrun_count']} overruns; the "
              f"host took {f['isolation'].get('steal_ms')} ms from the loop's CPU (steal)")
        print("\n".join(causes_text(f)))
        for name, value in (("own max", own["max_ms"]), ("p99.9", late["p99.9"])):
            limit = LONG_GOALS[name]
            print(f"  goal {name} < {limit:g} ms: {value:.4f} ms "
                  f"{'met' if value < limit else 'NOT met'}")
        print(f"load {load():.2f}, after:\n  " + machine(args, args.probe_seconds)
              .replace("\n", "\n  "), flush=True)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--stop-time", type=float, default=200.0)
    p.add_argument("--mission", default="square")
    p.add_argument("--factor", type=float, default=1.0)
    p.add_argument("--rt-priority", type=int, default=80)
    p.add_argument("--cpu", type=int, default=None)
    p.add_argument("--spin-us", type=float, default=500.0)
    p.add_argument("--fmus", default="native,python")
    p.add_argument("--ways", default=",".join(WAYS), help="of " + ", ".join(WAYS))
    p.add_argument("--machine", action=argparse.BooleanOptionalAction, default=True,
                   help="also spin a thread isolated as the loop for as long as a run "
                        "(realtime.probe): the gaps the machine itself leaves")
    p.add_argument("--long", default=None, metavar="SECONDS,...",
                   help="the HIL options (native, isolated+spin) for each of these "
                        "durations, the machine probed before and after each")
    p.add_argument("--probe-seconds", type=float, default=60.0,
                   help="--long: how long each probe spins")
    args = p.parse_args()
    if args.long:
        heli_cosim.simulate("hover", stop_time=0.1, native=True)
        return long_runs(args)
    kinds = args.fmus.split(",")
    for fmus in kinds:                       # builds and warms up the FMUs
        heli_cosim.simulate("hover", stop_time=0.1, native=fmus == "native")
    print(f"{args.stop_time:g} s of the {args.mission} mission at x{args.factor:g}, 10 ms "
          f"steps; isolated: --rt-priority {args.rt_priority}"
          + (f" --cpu {args.cpu}" if args.cpu is not None else "")
          + f"; spin: --spin-us {args.spin_us:g}")
    print("lateness of the periods' starts [ms]; late: by more than 10 % of the period")
    print("stalled: of the late periods, those a gap in the loop's spin made late (the "
          "machine's); gap: the longest gap in a spin")
    print("FMUs    pacing             loop         p50     p99   p99.9     max    late  over  "
          "achieved stalled  gap")
    verdicts = []
    for fmus in kinds:
        for way in args.ways.split(","):
            figures = paced(fmus, args, way)
            print(line(fmus, way, figures), flush=True)
            if way.startswith("isolated"):
                isolation = figures["isolation"]
                if isolation["rt_priority"] is None:
                    verdicts.append(f"  ({fmus}: SCHED_FIFO was refused: the goals "
                                    "assume it)")
                verdicts += [f"{v} ({way})" for v in goals_met(fmus, figures)]
    print("\n".join(verdicts))
    if args.machine:
        print(machine(args), flush=True)


if __name__ == "__main__":
    main()
