"""HelicopterPlant FMU against docs/model.md §1: eq. (1), equilibrium and damping, stops, encoders,
amplifier limit. Each test loads the built .fmu through fmpy."""
import math

import numpy as np
from scipy.integrate import solve_ivp

from support.helpers import open_block, run

DEG = math.pi / 180
# docs/model.md §1 defaults, written out here independently of the model code
A1E, A2E, A3E = 0.09438, -0.05, -0.14
A1P, A2P, A3P = 0.53452, -0.023, -6.2
BT, A2T, VOP = 0.09075, -0.006, 14.9
IDEAL = dict(counts_e=0, counts_p=0, counts_t=0)
QUIET = dict(d_e_bias=0.0, d_e_amp=0.0, d_p_bias=0.0, d_p_amp=0.0, d_t_bias=0.0, d_t_amp=0.0)


def eq1(t, x, vf, vb):
    """Paper eq. (1) with the docs/model.md §1 disturbances."""
    de = -0.02 + 0.01 * math.sin(0.5 * t)
    dp = 0.05 + 0.05 * math.sin(0.8 * t)
    dt = -0.006 + 0.0005 * math.sin(0.05 * t)
    xi, dxi, p, dp_, psi, dpsi = x
    return [dxi, A1E * (vf + vb) * math.cos(p) + A2E * dxi + A3E * math.sin(xi) + de,
            dp_, A1P * (vf - vb) + A2P * dp_ + A3P * math.sin(p) + dp,
            dpsi, (BT / VOP) * (vf + vb) * math.sin(p) + BT * math.sin(p) + A2T * dpsi + dt]


def voltages(t):
    return {"Vf": 0.3 + 0.2 * math.sin(0.7 * t), "Vb": 0.2 + 0.15 * math.cos(0.4 * t)}


def test_matches_independent_integration_of_eq1(fmus):
    """RK4 at 10 ms against solve_ivp (DOP853, rtol 1e-12) with the same held inputs."""
    stop = 10.0
    with open_block(fmus, "plant", **IDEAL) as c:
        t, y = run(c, stop, voltages)
    x = np.zeros(6)
    ref = [x.copy()]
    for k in range(len(t) - 1):
        u = voltages(t[k])
        sol = solve_ivp(eq1, (t[k], t[k + 1]), x, args=(u["Vf"], u["Vb"]), method="DOP853",
                        rtol=1e-12, atol=1e-14)
        x = sol.y[:, -1]
        ref.append(x.copy())
    ref = np.array(ref)
    names = ["elevation_true", "elevation_rate", "pitch_true", "pitch_rate", "travel_true",
             "travel_rate"]
    deviation = {n: np.max(np.abs(y[n] - ref[:, i])) for i, n in enumerate(names)}
    print("largest deviation from solve_ivp:", deviation)
    assert max(abs(ref[-1, [0, 2, 4]])) > 0.1, "the profile should move the helicopter"
    for name in ("elevation_true", "pitch_true", "travel_true"):
        assert deviation[name] < 1e-8, name
    for name in ("elevation_rate", "pitch_rate", "travel_rate"):
        assert deviation[name] < 1e-7, name


def test_substeps_converge(fmus):
    """More RK4 substeps change the result by far less than the 1-substep error bound."""
    runs = {}
    for n in (1, 10):
        with open_block(fmus, "plant", name=f"plant{n}", substeps=n, **IDEAL) as c:
            runs[n] = run(c, 5.0, voltages, ["pitch_true"])[1]["pitch_true"]
    assert 0 < np.max(np.abs(runs[1] - runs[10])) < 1e-8


def test_equilibrium_is_held(fmus):
    """At the elevation where a1e u + a3e sin(xi) = 0 (no disturbance), at rest, it stays."""
    u = 1.0                                    # Vf + Vb
    xi_eq = math.asin(-A1E * u / A3E)
    with open_block(fmus, "plant", elevation_0=xi_eq, **IDEAL, **QUIET) as c:
        _, y = run(c, 20.0, lambda t: {"Vf": u / 2, "Vb": u / 2})
    assert np.max(np.abs(y["elevation_true"] - xi_eq)) < 1e-12
    assert np.max(np.abs(y["pitch_true"])) == 0.0
    assert np.max(np.abs(y["travel_true"])) == 0.0


def test_pitch_damping_and_frequency(fmus):
    """Released at 2 deg, pitch oscillates at sqrt(-a3p - a2p^2/4) and decays as exp(a2p t/2)."""
    with open_block(fmus, "plant", pitch_0=2 * DEG, **IDEAL, **QUIET) as c:
        t, y = run(c, 30.0, outputs=["pitch_true"])
    p = y["pitch_true"]
    peaks = [k for k in range(1, len(p) - 1) if p[k - 1] < p[k] >= p[k + 1] and p[k] > 0]
    periods = np.diff(t[peaks])
    omega_d = math.sqrt(-A3P - A2P ** 2 / 4)
    assert abs(np.mean(periods) - 2 * math.pi / omega_d) < 0.01
    decay = p[peaks[-1]] / p[peaks[0]]
    expected = math.exp(A2P / 2 * (t[peaks[-1]] - t[peaks[0]]))
    assert abs(decay / expected - 1) < 0.01


def test_mechanical_stops(fmus):
    """Driven up hard, elevation stops at +45 deg with zero rate, and leaves it when reversed."""
    with open_block(fmus, "plant", **IDEAL, **QUIET) as c:
        t, y = run(c, 20.0, lambda t: {"Vf": 10.0 if t < 10 else -10.0,
                                       "Vb": 10.0 if t < 10 else -10.0})
    xi, rate = y["elevation_true"], y["elevation_rate"]
    at_stop = (t > 5) & (t < 10)
    assert np.all(xi[at_stop] == 45 * DEG)
    assert np.all(rate[at_stop] == 0.0)
    assert np.max(xi) == 45 * DEG
    assert xi[-1] < 45 * DEG - 1 * DEG, "it leaves the stop when the thrust reverses"
    # pitch stop, by a large voltage difference
    with open_block(fmus, "plant", name="pitchstop", **IDEAL, **QUIET) as c:
        _, y = run(c, 5.0, lambda t: {"Vf": 8.0, "Vb": -8.0})
    assert np.max(y["pitch_true"]) == 85 * DEG
    assert y["pitch_rate"][-1] == 0.0


def test_encoder_quantisation(fmus):
    """Readings are the true angle rounded to the nearest count of 2 pi / counts."""
    with open_block(fmus, "plant", **QUIET) as c:
        _, y = run(c, 8.0, lambda t: {"Vf": 0.6, "Vb": 0.1})
    for axis, counts in (("elevation", 4096), ("pitch", 4096), ("travel", 8192)):
        q = 2 * math.pi / counts
        reading, true = y[axis], y[f"{axis}_true"]
        assert np.max(np.abs(reading - true)) <= q / 2 + 1e-15
        assert np.allclose(reading / q, np.round(reading / q), rtol=0, atol=1e-9)
        steps = np.abs(np.diff(reading))
        steps = steps[steps > 0]
        assert len(steps) > 3, f"{axis} should cross several counts"
        assert abs(steps.min() - q) < 1e-15, axis


def test_amplifier_limit(fmus):
    """Each motor's absolute voltage Vop/2 + Vi is limited to 24 V: 100 V acts as 16.55 V."""
    results = {}
    for name, vf in (("over", 100.0), ("limit", 24 - VOP / 2), ("below", 15.0)):
        with open_block(fmus, "plant", name=name, **IDEAL, **QUIET) as c:
            results[name] = run(c, 2.0, lambda t: {"Vf": vf, "Vb": 0.0})[1]["pitch_true"]
    assert np.array_equal(results["over"], results["limit"])
    assert not np.array_equal(results["below"], results["limit"])
    with open_block(fmus, "plant", name="low", **IDEAL, **QUIET) as c:
        low = run(c, 2.0, lambda t: {"Vf": -100.0, "Vb": 0.0})[1]["pitch_true"]
    with open_block(fmus, "plant", name="lowlimit", **IDEAL, **QUIET) as c:
        low_limit = run(c, 2.0, lambda t: {"Vf": -24 - VOP / 2, "Vb": 0.0})[1]["pitch_true"]
    assert np.array_equal(low, low_limit)


def test_outputs_valid_after_initialisation(fmus):
    with open_block(fmus, "plant", elevation_0=-0.1, pitch_0=0.2, travel_0=1.0, **IDEAL) as c:
        assert c.get("elevation") == -0.1
        assert c.get("pitch") == 0.2
        assert c.get("travel") == 1.0
        assert c.get("travel_rate") == 0.0
