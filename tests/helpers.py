"""Driving one built FMU through fmpy, as an importing tool would."""
import contextlib

import numpy as np

from heli_cosim.orchestration.component import Component

STEP = 0.01


@contextlib.contextmanager
def open_block(fmus, block, name=None, **parameters):
    """An initialised instance of a block's FMU, loaded through fmpy; freed afterwards."""
    with Component(name or block, fmus[block]) as c:
        c.instantiate()
        for key, value in parameters.items():
            c.set(key, value)
        c.setup(0.0, None)
        c.exit_initialization()
        yield c


def run(c, stop, inputs=lambda t: {}, outputs=None, step=STEP):
    """Step a component to ``stop`` with inputs(t) set at each communication point.
    Returns (times, {output: values}) sampled at every point, t = 0 included."""
    outputs = outputs or c.names("output")
    times, values = [], {name: [] for name in outputs}
    n = int(round(stop / step))
    for k in range(n + 1):
        t = k * step
        for key, value in inputs(t).items():
            c.set(key, value)
        times.append(t)
        for name in outputs:
            values[name].append(c.get(name))
        if k < n:
            c.do_step(t, step)
    return np.array(times), {name: np.array(v) for name, v in values.items()}


def phasor(t, signal, omega):
    """Complex amplitude of the sinusoid of frequency omega in signal (least squares,
    with a constant term), so that signal ~ Re(X exp(j omega t)) + c."""
    basis = np.column_stack([np.cos(omega * t), -np.sin(omega * t), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(basis, signal, rcond=None)
    return a + 1j * b
