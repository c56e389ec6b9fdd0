"""MissionReference FMU against docs/model.md §5: the square wave through 1/(3 s + 1)^2 equals the
analytic response for any communication step; hover is zero."""
import math

import numpy as np
import pytest

from support.helpers import open_block, run

AMPLITUDE, PERIOD, TAU = 20 * math.pi / 180, 100.0, 3.0


def analytic(t):
    """Superposed step responses of 1/(tau s + 1)^2 at the square wave's edges."""
    r = np.zeros_like(t)
    r_dot = np.zeros_like(t)
    for k, edge in enumerate(np.arange(0.0, t[-1] + PERIOD, PERIOD / 2)):
        sign = 1.0 if k % 2 == 0 else -1.0
        x = np.clip(t - edge, 0.0, None) / TAU
        r += sign * np.where(t >= edge, 1 - (1 + x) * np.exp(-x), 0.0)
        r_dot += sign * np.where(t >= edge, x / TAU * np.exp(-x), 0.0)
    return AMPLITUDE * r, AMPLITUDE * r_dot


@pytest.mark.parametrize("step", [0.01, 0.03])
def test_square_wave_is_the_analytic_filter_response(fmus, step):
    """0.03 s puts edges inside a step: the reference splits the step at the edge."""
    with open_block(fmus, "reference", name=f"ref{step}") as c:
        t, y = run(c, 200.01 if step == 0.03 else 200.0, step=step)
    r, r_dot = analytic(t)
    dev = max(np.max(np.abs(y[f"{axis}_ref"] - r)) for axis in ("elevation", "travel"))
    dev_dot = max(np.max(np.abs(y[f"{axis}_ref_dot"] - r_dot)) for axis in ("elevation", "travel"))
    print(f"step {step}: largest deviation {dev:.1e} rad, {dev_dot:.1e} rad/s")
    assert np.max(r) > 0.9 * AMPLITUDE
    assert dev < 1e-12 and dev_dot < 1e-12


def test_hover_is_zero(fmus):
    with open_block(fmus, "reference", mission=0) as c:
        _, y = run(c, 50.0)
    assert all(np.all(v == 0.0) for v in y.values())


def test_amplitudes_are_per_axis(fmus):
    with open_block(fmus, "reference", amplitude_e=0.1, amplitude_t=-0.2) as c:
        _, y = run(c, 10.0)
    assert np.allclose(y["travel_ref"], -2 * y["elevation_ref"], rtol=0, atol=1e-15)
