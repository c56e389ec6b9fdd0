"""What a run shows: tracking errors and saturation (summary), and the paper's figures."""
import math

import numpy as np

DEG = 180.0 / math.pi
MISSIONS = {"hover": {"code": 0, "stop_time": 50.0}, "square": {"code": 1, "stop_time": 200.0}}


# what the summary and the figure read: the paper's loop under our component names
LOOP_COLUMNS = ("plant.elevation", "plant.pitch", "plant.travel", "reference.elevation_ref",
                "reference.travel_ref", "position_ctrl.pitch_ref")


def analysable(data):
    """Whether a run's results have the loop's columns (a user's system may not)."""
    return len(data.get("time", ())) > 0 and all(c in data for c in LOOP_COLUMNS)


def steady_mask(t, mission):
    """Where the tracking is in steady state: hover t >= 30 s (SPEC §6); square: the last
    20 s of each 50 s half-period, when the filtered reference has settled."""
    if mission == "hover":
        return t >= 30.0
    return np.mod(t, 50.0) >= 30.0


def errors(data):
    """Tracking errors in degrees, on the encoder readings (as the paper measured them)."""
    return {
        "elevation": (data["plant.elevation"] - data["reference.elevation_ref"]) * DEG,
        "travel": (data["plant.travel"] - data["reference.travel_ref"]) * DEG,
        "pitch": (data["plant.pitch"] - data["position_ctrl.pitch_ref"]) * DEG,
    }


def summary(data, mission, v_limits=None):
    t = data["time"]
    e = errors(data)
    steady = steady_mask(t, mission)
    out = {"mission": mission, "stop_time": float(t[-1]) if len(t) else 0.0, "errors_deg": {}}
    for axis, err in e.items():
        out["errors_deg"][axis] = {
            "peak": float(np.max(np.abs(err))) if len(err) else None,
            "steady_max": float(np.max(np.abs(err[steady]))) if steady.any() else None,
            "steady_rms": float(np.sqrt(np.mean(err[steady] ** 2))) if steady.any() else None,
        }
    out["pitch_deg"] = {"max": float(np.max(data["plant.pitch"]) * DEG),
                        "min": float(np.min(data["plant.pitch"]) * DEG)}
    if v_limits and len(t) > 1:
        lo, hi = v_limits
        vf, vb = data["attitude_ctrl.Vf"], data["attitude_ctrl.Vb"]
        clipped = (vf >= hi) | (vf <= lo) | (vb >= hi) | (vb <= lo)
        out["saturation_time_s"] = float(np.sum(clipped) * (t[1] - t[0]))
    else:
        out["saturation_time_s"] = None
    return out


def format_summary(s):
    lines = [f"mission {s['mission']}, {s['stop_time']:g} s"]
    for axis, v in s["errors_deg"].items():
        fmt = lambda x: "n/a" if x is None else f"{x:.4f}"  # noqa: E731
        lines.append(f"  {axis:9s} error [deg]: peak {fmt(v['peak'])}, steady max "
                     f"{fmt(v['steady_max'])}, steady rms {fmt(v['steady_rms'])}")
    lines.append(f"  pitch [deg]: {s['pitch_deg']['min']:.2f} .. {s['pitch_deg']['max']:.2f}")
    sat = s["saturation_time_s"]
    lines.append(f"  motor saturation: {'n/a' if sat is None else f'{sat:.2f} s'}")
    return "\n".join(lines)


def plot_responses(data, path, title):
    """The three angles against their references, as in the paper's Figs. 4-7."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = data["time"]
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    panels = [("Elevation", "reference.elevation_ref", "plant.elevation"),
              ("Travel", "reference.travel_ref", "plant.travel"),
              ("Pitch", "position_ctrl.pitch_ref", "plant.pitch")]
    for ax, (label, ref, angle) in zip(axes, panels):
        ax.plot(t, data[ref] * DEG, "r--", label="Reference signal")
        ax.plot(t, data[angle] * DEG, "b-", lw=0.9, label=f"{label} angle")
        ax.set_ylabel(f"{label} angle (deg)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("Time (s)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_comparison(runs, path):
    """Tracking errors of elevation and travel with and without RCITA (the paper's Fig. 8)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for label, data in runs.items():
        e = errors(data)
        for ax, axis in zip(axes, ("elevation", "travel")):
            ax.plot(data["time"], e[axis], lw=0.9, label=label)
    for ax, axis in zip(axes, ("Elevation", "Travel")):
        ax.set_ylabel(f"{axis} error (deg)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("Time (s)")
    fig.suptitle("Tracking errors with and without RCITA")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
