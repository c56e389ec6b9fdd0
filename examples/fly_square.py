"""Fly the paper's square mission with and without RCITA through ``heli_cosim.simulate``,
print the steady-state travel errors and save a plot of both travel errors.

RCITA (the robust compensating input of the travel channel) is what removes the travel
error the disturbances and the model uncertainty leave; this is the paper's Fig. 8 claim
in a dozen lines of the Python API. Run: ``python examples/fly_square.py [--out DIR]``.
"""
import argparse
import os
from pathlib import Path

import numpy as np

import heli_cosim


def fly(stop_time=None):
    """Both runs, by label."""
    return {label: heli_cosim.simulate("square", rcita=rcita, stop_time=stop_time)
            for label, rcita in (("with RCITA", True), ("without RCITA", False))}


def travel_error_deg(result):
    return np.degrees(result["plant.travel"] - result["reference.travel_ref"])


def save_plot(runs, path):
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4))
    for label, result in runs.items():
        ax.plot(result.time, travel_error_deg(result), lw=0.9, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("travel error [°]")
    ax.set_title("Square mission: travel error with and without RCITA")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main():
    options = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    options.add_argument("--out", default=".", help="folder of the plot (default: here)")
    options.add_argument("--stop-time", type=float, help="seconds (default: the mission's 200)")
    args = options.parse_args()
    runs = fly(args.stop_time)
    for label, result in runs.items():
        travel = result.summary["errors_deg"]["travel"]
        print(f"{label}: steady travel error max {travel['steady_max']:.4f} deg, "
              f"rms {travel['steady_rms']:.4f} deg")
    Path(args.out).mkdir(parents=True, exist_ok=True)
    print(f"plot: {save_plot(runs, Path(args.out) / 'square_travel_errors.png')}")


if __name__ == "__main__":
    main()
