"""Benchmark: what ``heli-cosim tune`` gets and what it costs, on the 200 s square mission with
native FMUs. Prints figures (and writes them as JSON with --json); asserts nothing.

* paper: from the paper's gains, --spread 0.3, 20 sample plants, 200 evaluations, the
  requirements REQUIRE (verdict ok; the elevation's and pitch's steady errors and the
  saturation time no worse than the paper's gains give on the search's plants): the tuned
  gains' worst steady travel error over 50 fresh plants against the paper's (the
  verification), the requirements and verdicts there;
* detuned: from every k at a third of the paper's and f_t, g_t halved: the worst case
  reached against the paper's gains' on the same 50 fresh plants;
* off-rig: our plant with its input gains halved and its damping doubled, where the paper's
  gains miss verdict==ok and travel_steady_max_deg<=0.5, with --identify;
* tpe: the paper case again with optuna's TPE instead of CMA-ES (the optimizers compared);
* speed: the paper case without verification, its wall time against a plain ``montecarlo``
  of as many runs (both commands whole: Dask's start, the FMUs built).

    python benchmarks/bench_tune.py [--evaluations 200] [--plants 20] [--workers 2]
                                    [--cases paper,detuned,offrig,tpe,speed] [--json FILE]
"""
import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PAPER_K = {"attitude_ctrl.k_e1": 2.79, "attitude_ctrl.k_e2": 2.38, "attitude_ctrl.k_p1": 34.9,
           "attitude_ctrl.k_p2": 31.9, "position_ctrl.k_t1": 0.496, "position_ctrl.k_t2": 0.33}
DETUNED = {**{k: v / 3 for k, v in PAPER_K.items()}, "position_ctrl.f_t": 0.5,
           "position_ctrl.g_t": 0.1}
# what the paper's gains meet on the search's plants, kept while the travel error is tuned:
# the tuning must not buy its travel error with the other channels or with saturation
REQUIRE = ["--require", "verdict==ok", "--require", "elevation_steady_max_deg<=0.2",
           "--require", "pitch_steady_max_deg<=1", "--require", "saturation_time_s<=1"]
OFF_RIG = {"plant.a1_e": 0.0472, "plant.a1_p": 0.267, "plant.b_t": 0.0454,
           "plant.a2_e": -0.1, "plant.a2_p": -0.046, "plant.a2_t": -0.012}


def heli_cosim(*args):
    began = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "heli_cosim.cli", *map(str, args)],
                          capture_output=True, text=True)
    wall = time.perf_counter() - began
    if done.returncode not in (0, 1):
        raise SystemExit(f"heli-cosim {' '.join(map(str, args))}: exit {done.returncode}\n"
                         f"{done.stderr}")
    return done, wall


def sets(values):
    return [a for k, v in values.items() for a in ("--set", f"{k}={v:.6g}")]


def tune(out, args, *more):
    done, wall = heli_cosim("tune", "--native", "--workers", args.workers, "--plants",
                            args.plants, "--evaluations", args.evaluations, "--out", out,
                            *more)
    report = json.loads((Path(out) / "tuning.json").read_text())
    v = report["verification"] or {}
    print(done.stdout)
    return {"wall_s": wall, "runs": report["runs"], "exit": done.returncode,
            "start_worst": report["start"]["objective"], "best_worst": report["best"]["objective"],
            "best_feasible": report["best"]["feasible"],
            "verify_start_worst": v.get("start", {}).get("worst"),
            "verify_tuned_worst": v.get("tuned", {}).get("worst"),
            "verify_tuned_feasible": v.get("tuned", {}).get("feasible"),
            "verify_tuned_ok": v.get("tuned", {}).get("verdict_ok"),
            "verify_start_ok": v.get("start", {}).get("verdict_ok"),
            "verify_plants": v.get("plants"), "worst_ratio": v.get("worst_ratio"),
            "curve": [c["objective"] if c["feasible"] else None for c in report["candidates"]],
            "nominal": report["nominal"]}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--evaluations", type=int, default=200)
    p.add_argument("--plants", type=int, default=20)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--cases", default="paper,detuned,offrig,tpe,speed")
    p.add_argument("--json")
    args = p.parse_args()
    cases = args.cases.split(",")
    found = {}
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        if "paper" in cases:
            found["paper"] = tune(folder / "paper", args, *REQUIRE)
        if "detuned" in cases:
            found["detuned"] = tune(folder / "detuned", args, *sets(DETUNED), *REQUIRE)
            paper = found.get("paper", {}).get("verify_start_worst")
            if paper:
                found["detuned"]["against_paper"] = found["detuned"]["verify_tuned_worst"] / paper
        if "offrig" in cases:
            found["offrig"] = tune(folder / "offrig", args, *sets(OFF_RIG), "--identify",
                                   "--require", "verdict==ok",
                                   "--require", "travel_steady_max_deg<=0.5")
        if "tpe" in cases:
            found["tpe"] = tune(folder / "tpe", args, "--optimizer", "tpe", *REQUIRE)
        if "speed" in cases:
            searched = tune(folder / "speed", args, "--verify", "0", *REQUIRE)
            _, wall = heli_cosim("montecarlo", "--native", "--workers", args.workers,
                                 "--runs", searched["runs"], "--out", folder / "mc")
            found["speed"] = {"tune_wall_s": searched["wall_s"], "runs": searched["runs"],
                              "montecarlo_wall_s": wall, "ratio": searched["wall_s"] / wall}
    for name, figures in found.items():
        print(f"== {name}")
        for key, value in figures.items():
            if key != "curve":
                print(f"  {key}: {value}")
    if args.json:
        Path(args.json).write_text(json.dumps(found, indent=2))


if __name__ == "__main__":
    main()
