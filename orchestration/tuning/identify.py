"""The nominal gains bN_e, bN_p, bN_t of a plant, estimated from an experiment flown through
it (docs/tuning.md, "Identifying the nominal gains").

The experiment is the closed loop the spec describes (its plant, its controllers, its
values set) flying a brisk square wave: both references step by 10 degrees every 10 s
through 1/(0.5 s + 1)^2, for 60 s. Only what every plant of the connector contract has is
used: the voltages it receives (the outputs that feed its ``Vf``, ``Vb``, i.e. the
attitude controller's applied, clipped values) and its encoder readings ``elevation``,
``pitch``, ``travel``.

The estimator is least squares on eq. (1) of the paper seen through one band-pass kernel
(a modulating function): for a kernel w that vanishes with its first derivatives at the
ends of its support, integration by parts gives

    (w * y'')(t) = (w'' * y)(t),   (w * y')(t) = (w' * y)(t),

so the filtered second derivative of a measured angle is a convolution of the angle itself
with w'' -- nothing is differentiated numerically, and the encoder's quantisation (a
bounded, broadband error) is averaged over the kernel's width. The same w filters every
regressor, so the filtered equation holds exactly, whatever the kernel. The kernel is a
difference of two smooth bumps (widths T and 3 T, equal areas): its zero DC gain removes
the disturbances' bias and attenuates their slow sinusoids, which the controllers fight
and which would otherwise correlate with the input and bias the gains (closed-loop
identification's classic error). Measured on our plant, bN_e: a plain low-pass bump (with
a constant regressor) -2.6 % on this experiment and -12 % on a gentler one (reference
filter tau 1 s), the band-pass kernel -0.7 % and -2.4 %.
"""
import dataclasses
import math

import numpy as np

from ..errors import HeliCosimError, UsageError
from ..helicopter.runner import run
from ..helicopter.structure import SYSTEM_STRUCTURE
from ..running import texts
from ..system.ssd import read_structure
from ..system.system import connections_of

PLANT = "plant"
INPUTS = ("Vf", "Vb")
ANGLES = ("elevation", "pitch", "travel")

# the experiment: the square mission made brisk by the reference's own parameters
MISSION = "square"
STOP_TIME = 60.0                                     # s
REFERENCE = {"period": 20.0, "tau": 0.5,
             "amplitude_e": math.radians(10.0), "amplitude_t": math.radians(10.0)}

# the kernels' inner half-widths (s) per axis, the outer one RATIO times wider: pitch is
# fast (its restoring term alone makes ~2.5 rad/s), travel slow with a fine encoder
WIDTHS = {"elevation": 1.0, "pitch": 0.6, "travel": 1.5}
RATIO = 3.0
FAIR_R2 = 0.9        # below this, an axis's fit is told (warn): its gain is doubtful


@dataclasses.dataclass(frozen=True)
class Identification:
    """The nominal gains estimated from one experiment: the gains, per axis the fit's R²
    (of the filtered equation) and its residual rms (rad/s², filtered), and the experiment
    flown (mission, stop time, the reference's values set)."""
    b_e_nom: float
    b_p_nom: float
    b_t_nom: float
    r2: dict
    residual: dict
    mission: str = MISSION
    stop_time: float = STOP_TIME
    reference: dict = dataclasses.field(default_factory=lambda: dict(REFERENCE))

    def parameters(self):
        """The gains as the controllers' values to set: {component: {variable: value}}."""
        return {"attitude_ctrl": {"b_e_nom": self.b_e_nom, "b_p_nom": self.b_p_nom},
                "position_ctrl": {"b_t_nom": self.b_t_nom}}

    def experiment(self):
        """The experiment in words."""
        ref = self.reference
        return (f"{self.mission} mission for {self.stop_time:g} s, period {ref['period']:g} s, "
                f"reference filter tau {ref['tau']:g} s, amplitudes "
                f"{math.degrees(ref['amplitude_e']):g} deg (elevation), "
                f"{math.degrees(ref['amplitude_t']):g} deg (travel)")


def identify(spec, warn=None):
    """Fly the identification experiment through ``spec``'s system (a FlightSpec: its
    plant, replacements and values set; the mission, stop time and the reference's
    square wave are the experiment's; nothing is written) and estimate the nominal gains
    by least squares; returns an Identification. A system whose plant lacks the
    connectors, or a run that fails, raises a HeliCosimError naming it; ``warn(text)`` is
    told of a poor fit and of the run's own warnings."""
    feeds = _feeds(spec)
    values = {**_values(spec.parameters),
              **{f"reference.{name}": value for name, value in REFERENCE.items()}}
    flight = dataclasses.replace(spec, mission=MISSION, stop_time=STOP_TIME,
                                 parameters=values, output_dir=None, record_every=1)
    done = run(flight, warn=warn, keep_rows=True, label="identification experiment")
    result = done.result
    if not result.completed or result.ended is not None:    # (an FMU ending it early too)
        why = result.error or (str(result.ended) if result.ended else "stopped")
        raise HeliCosimError(f"identification: the experiment ended at t = "
                             f"{result.last_time:g} s of {STOP_TIME:g} s: {why}")
    columns = {name: np.asarray(values, float) for name, values in done.rows.arrays().items()}
    needed = [feeds["Vf"], feeds["Vb"]] + [f"{PLANT}.{angle}" for angle in ANGLES]
    missing = [name for name in needed if name not in columns]
    if missing:
        raise UsageError(f"identification: the run recorded no {', '.join(missing)}: the "
                         f"plant's angles and the outputs feeding its {', '.join(INPUTS)} "
                         "are needed")
    fits = estimate(columns["time"], columns[feeds["Vf"]], columns[feeds["Vb"]],
                    *(columns[f"{PLANT}.{angle}"] for angle in ANGLES))
    for axis, fit in fits.items():
        if not (math.isfinite(fit["gain"]) and fit["gain"] > 0):
            raise HeliCosimError(f"identification: the {axis} gain came out {fit['gain']:g} "
                                 f"(R² {fit['r2']:.3f}); the experiment did not excite that "
                                 "axis well enough to set it in a controller")
        if warn and fit["r2"] < FAIR_R2:
            warn(f"identification: the {axis} fit is poor (R² {fit['r2']:.3f}); its gain "
                 f"{fit['gain']:.4g} is doubtful")
    return Identification(fits["elevation"]["gain"], fits["pitch"]["gain"],
                          fits["travel"]["gain"],
                          {axis: fit["r2"] for axis, fit in fits.items()},
                          {axis: fit["residual"] for axis, fit in fits.items()})


def _values(given):
    """A spec's values set as {"C.V": value} (a dict, or --set texts)."""
    return dict(given) if isinstance(given, dict) else texts.parameters(given)


def _feeds(spec):
    """{input: the column feeding it} for the plant's Vf and Vb, from the system's
    connections (our loop's SSD, or the archive's)."""
    if spec.system is None:
        structure = read_structure(SYSTEM_STRUCTURE)
    else:
        structure = read_structure(spec.system, spec.ssd)
    feeds = {c.input: f"{c.source}.{c.output}" for c in connections_of(structure)
             if c.target == PLANT and c.input in INPUTS}
    missing = [name for name in INPUTS if name not in feeds]
    if missing:
        raise UsageError(f"identification: nothing feeds {PLANT}.{' or '.join(missing)}: "
                         f"the experiment needs a component '{PLANT}' with inputs "
                         f"{', '.join(INPUTS)}")
    return feeds


def kernels(width, step, shift=0.0):
    """The band-pass kernel (w, w', w'') sampled at the step, times the step (a quadrature
    weight): the bump (1 - (t/T)²)⁴ of half-width T minus the one of half-width RATIO·T
    scaled to the same area; ``shift``: the samples' offset in time (s)."""
    outer = RATIO * width
    n = int(math.ceil(outer / step))
    t = np.arange(-n, n + 1) * step + shift

    def bump(half):
        x = np.clip(t / half, -1.0, 1.0)
        s = 1.0 - x * x
        return (s ** 4, -8.0 * x * s ** 3 / half,
                (-8.0 * s ** 3 + 48.0 * x * x * s ** 2) / half ** 2)

    inner, wide = bump(width), bump(outer)
    scale = 1.0 / RATIO                 # the bumps' areas are in the ratio of their widths
    return tuple((a - scale * b) * step for a, b in zip(inner, wide))


def estimate(time, vf, vb, elevation, pitch, travel):
    """Least-squares fits of eq. (1) through the band-pass kernels, from the voltages the
    plant received (each held over the step after its time) and its angle readings; per
    axis {"gain", "r2", "residual", "coefficients"}: the elevation's a1e, the pitch's a1p
    and the travel's bt (the sin p coefficient, a1t (Vf + Vb) sin p a regressor of its
    own); the disturbances' bias, a constant regressor, is what the kernels filter out."""
    time = np.asarray(time, float)
    if len(time) < 3:
        raise HeliCosimError("identification: the experiment recorded fewer than 3 points")
    step = float(np.median(np.diff(time)))
    span = 2 * RATIO * max(WIDTHS.values())
    if time[-1] - time[0] < 2 * span:
        raise HeliCosimError(f"identification: the experiment lasted {time[-1] - time[0]:g}"
                             f" s; the estimator needs {2 * span:g} s at least")
    u_e, u_p = vf + vb, vf - vb
    regressions = {
        "elevation": (elevation, [(u_e * np.cos(pitch), "held"), (elevation, "rate"),
                                  (np.sin(elevation), "level")]),
        "pitch": (pitch, [(u_p, "held"), (pitch, "rate"), (np.sin(pitch), "level")]),
        "travel": (travel, [(np.sin(pitch), "level"), (u_e * np.sin(pitch), "held"),
                            (travel, "rate")]),
    }
    return {axis: _fit(angle, columns, WIDTHS[axis], step)
            for axis, (angle, columns) in regressions.items()}


def _fit(angle, columns, width, step):
    """The least-squares fit of one axis: w'' * angle on the filtered regressors (the
    kernel's zero DC gain filters the disturbances' bias, the constant regressor, to
    zero: it needs no column); the gain is the first regressor's coefficient."""
    w, w1, w2 = kernels(width, step)
    held, _, _ = kernels(width, step, shift=-step / 2)  # an input acts over [t_k, t_k + h]
    kernel = {"held": held, "rate": w1, "level": w}

    def filtered(x, k):
        return np.convolve(x, k, mode="valid")

    y = filtered(angle, w2)
    x = np.column_stack([filtered(col, kernel[kind]) for col, kind in columns])
    theta, *_ = np.linalg.lstsq(x, y, rcond=None)
    r = y - x @ theta
    total = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(r ** 2)) / total if total > 0 else float("nan")
    return {"gain": float(theta[0]), "r2": r2, "residual": float(np.sqrt(np.mean(r ** 2))),
            "coefficients": [float(c) for c in theta]}
