"""The bound-versus-g check of Lemma 1 (``heli-cosim sweep``, ``heli_cosim.sweep``): the
ultimate tracking error against the compensator gain g.

Lemma 1 bounds the robust compensator's residual by delta <= lambda / g: with the filter
bandwidth f kept proportional to g (``--couple f=5g``, the defaults' ratio), raising g
should shrink the ultimate error of that channel as 1/g, until something the lemma does
not model takes over (the encoder count, the 10 ms sampling, actuator limits). The sweep
runs one mission per value, reads the channel's steady-state maximum error and fits the
slope of log(error) against log(g).
"""
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import UsageError, did_you_mean
from ..helicopter.spec import FlightSpec
from .flight import Cluster, fly_cases, manifest_of, prepared
from .journal import Journal
from .montecarlo import table_columns
from .worker import Case

# swept parameter -> the tracking error it acts on
CHANNELS = {"attitude_ctrl.g_e": "elevation", "attitude_ctrl.g_p": "pitch",
            "position_ctrl.g_t": "travel"}


def parse_values(text):
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"--values '{text}': expected numbers separated by commas") from None
    if len(values) < 2 or any(not (math.isfinite(v) and v > 0) for v in values):
        raise UsageError(f"--values '{text}': at least two positive values are needed")
    return values


def parse_couple(text, parameter):
    """'f=5g' (or 'f_e=5g', 'f=5*g'): a parameter of the same component set to factor * g.
    A short name takes the swept parameter's suffix (g_e -> f_e)."""
    component, _, swept = parameter.partition(".")
    match = re.fullmatch(r"\s*([A-Za-z_]\w*)\s*=\s*([0-9.eE+-]+)?\s*\*?\s*([A-Za-z_]\w*)\s*",
                         text)
    if not match or match.group(3) not in (swept.split("_")[0], swept):
        raise UsageError(f"--couple '{text}': expected NAME=FACTOR{swept.split('_')[0]}, "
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
    """Least-squares slope of log(error) on log(g) over the finite, positive points; NaN
    where there are fewer than two (sweep.json has null)."""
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


@dataclass
class Sweep:
    """A finished (or interrupted) sweep: ``rows`` in value order (sweep.csv), ``report``
    sweep.json's dict (values, channel, ultimate errors, fitted slope)."""
    rows: list
    report: dict


def sweep(out, parameter, values, couple=(), spec=None, cluster=None, resume=False):
    """Fly ``spec`` (a FlightSpec) (default: the hover mission) once per value of ``parameter`` (one of
    CHANNELS; ``values`` numbers or the command's "1,2,5" text, ``couple`` "f=5g" texts
    setting other parameters in proportion) on ``cluster``; writes sweep.csv, sweep.png
    and sweep.json into ``out`` (sweep.csv row by row: ``resume`` goes on with the sweep
    ``out`` holds, flying only its missing values)."""
    spec, cluster = spec or FlightSpec(mission="hover"), cluster or Cluster()
    if parameter not in CHANNELS:
        raise UsageError(f"--parameter {parameter}: the sweep knows {', '.join(CHANNELS)}"
                         f"{did_you_mean(parameter, CHANNELS)}")
    values = parse_values(values if isinstance(values, str) else
                          ",".join(str(v) for v in values))
    couples = [parse_couple(text, parameter) for text in couple]
    runs_of, fmus = prepared(spec, cluster)
    channel = CHANNELS[parameter]
    cases = sweep_cases(parameter, values, couples)
    out = Path(out)
    manifest = {"kind": "sweep", "parameter": parameter, "values": values,
                "couple": [list(c) for c in couples], **manifest_of(spec, cluster)}
    journal = Journal(out / "sweep.csv", table_columns([cases[0].row()]), manifest, resume)
    before = journal.done()
    timing = fly_cases([c for c in cases if c.run not in before], runs_of, fmus, cluster,
                       on_result=lambda result: journal.add(result[0]))
    journal.finish()
    rows = sorted(journal.typed_rows(), key=lambda r: r["run"])
    journal.close()
    done = {r["run"]: r for r in rows}             # (all of them unless interrupted)
    errors = [done[i].get(f"{channel}_steady_max_deg") if i in done else None
              for i in range(len(values))]
    slope = fitted_slope(values, errors)
    plot_sweep(values, errors, parameter, channel, slope, out / "sweep.png")
    errors = [None if e is None or e != e else e for e in errors]       # NaN: none
    report = {"parameter": parameter, "values": values, "couple": couples,
              "channel": channel, "ultimate_error_deg": errors,
              "slope": slope if math.isfinite(slope) else None, **timing,
              "runs_resumed": len(before)}
    (out / "sweep.json").write_text(json.dumps(report, indent=2))
    return Sweep(rows, report)
