"""The bound-versus-g check of Lemma 1 (``heli-cosim sweep``; not named sweep.py, which
would shadow ``heli_cosim.sweep``, the API function): the ultimate tracking error against the
compensator gain g.

Lemma 1 bounds the robust compensator's residual by delta <= lambda / g: with the filter
bandwidth f kept proportional to g (``--couple f=5g``, the defaults' ratio), raising g
should shrink the ultimate error of that channel as 1/g, until something the lemma does
not model takes over (the encoder count, the 10 ms sampling, actuator limits). The sweep
runs one mission per value, reads the channel's steady-state maximum error and fits the
slope of log(error) against log(g).
"""
import math
import os
import re

import numpy as np

from .campaign import Case

# swept parameter -> the tracking error it acts on
CHANNELS = {"attitude_ctrl.g_e": "elevation", "attitude_ctrl.g_p": "pitch",
            "position_ctrl.g_t": "travel"}


def parse_values(text):
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"--values '{text}': expected numbers separated by commas") from None
    if len(values) < 2 or any(not (math.isfinite(v) and v > 0) for v in values):
        raise ValueError(f"--values '{text}': at least two positive values are needed")
    return values


def parse_couple(text, parameter):
    """'f=5g' (or 'f_e=5g', 'f=5*g'): a parameter of the same component set to factor * g.
    A short name takes the swept parameter's suffix (g_e -> f_e)."""
    component, _, swept = parameter.partition(".")
    match = re.fullmatch(r"\s*([A-Za-z_]\w*)\s*=\s*([0-9.eE+-]+)?\s*\*?\s*([A-Za-z_]\w*)\s*",
                         text)
    if not match or match.group(3) not in (swept.split("_")[0], swept):
        raise ValueError(f"--couple '{text}': expected NAME=FACTOR{swept.split('_')[0]}, "
                         f"e.g. f=5{swept.split('_')[0]}")
    name, factor = match.group(1), float(match.group(2) or 1.0)
    suffix = swept[len(swept.split("_")[0]):]
    if "_" not in name and suffix:
        name += suffix
    return f"{component}.{name}", factor


def sweep_cases(parameter, values, couples):
    component, _, variable = parameter.partition(".")
    cases = []
    for i, value in enumerate(values):
        params = {component: {variable: value}}
        for target, factor in couples:
            c, _, v = target.partition(".")
            params.setdefault(c, {})[v] = factor * value
        cases.append(Case(i, params))
    return cases


def fitted_slope(values, errors):
    """Least-squares slope of log(error) on log(g) over the finite, positive points."""
    pts = [(math.log(g), math.log(e)) for g, e in zip(values, errors)
           if e is not None and math.isfinite(e) and e > 0]
    if len(pts) < 2:
        return math.nan
    x, y = np.array(pts).T
    return float(np.polyfit(x, y, 1)[0])


def plot_sweep(values, errors, parameter, channel, slope, path):
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ok = [(g, e) for g, e in zip(values, errors) if e is not None and math.isfinite(e) and e > 0]
    if ok:
        g, e = np.array(ok).T
        ax.loglog(g, e, "o-", label=f"steady max |{channel} error| (slope {slope:.2f})")
        ax.loglog(g, e[0] * g[0] / g, "k--", lw=1, label="λ/g (slope −1, through the first)")
        ax.legend(fontsize=8)
    else:                               # runs too short for a steady window, or all failed
        ax.text(0.5, 0.5, "no steady-state error to plot", ha="center",
                transform=ax.transAxes)
    ax.set_xlabel(parameter)
    ax.set_ylabel(f"ultimate {channel} error [°]")
    ax.grid(True, which="both", alpha=0.3)
    ax.set_title("Lemma 1: ultimate error against the compensator gain")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
