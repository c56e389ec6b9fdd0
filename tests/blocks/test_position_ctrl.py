"""PositionController FMU against docs/model.md §2: the PD law through the prefilter without RCITA,
the robust compensating input of eq. (7) with RCITA, and state-only outputs."""
import math

import numpy as np
import pytest
from scipy import signal

from support.helpers import STEP, continuous_compensator_response, open_block, phasor, run
from support.helpers import sampled_compensator_response

BN, K1, K2, F, G, TAU_PRE, TAU_RATE = 0.0825, 0.496, 0.330, 1.0, 0.2, 0.01, 0.5


def travel_profile(t):
    return {"travel": 0.05 * math.sin(0.4 * t) + 0.01 * math.sin(2.3 * t),
            "travel_ref": 0.02 * t / (1 + 0.1 * t), "travel_ref_dot": 0.02 / (1 + 0.1 * t) ** 2}


def test_without_rcita_pitch_ref_is_pd_law_through_prefilter(fmus):
    with open_block(fmus, "position_ctrl", rcita=False) as c:
        t, y = run(c, 20.0, travel_profile)
    u = [travel_profile(tk) for tk in t]
    psi = np.array([v["travel"] for v in u])
    e1 = psi - np.array([v["travel_ref"] for v in u])
    rate = np.zeros_like(psi)                      # backward-Euler s/(tau s + 1), docs/model.md §4
    for k in range(1, len(psi)):
        rate[k] = (TAU_RATE * rate[k - 1] + psi[k] - psi[k - 1]) / (TAU_RATE + STEP)
    e2 = rate - np.array([v["travel_ref_dot"] for v in u])
    u_nominal = -(K1 * e1 + K2 * e2) / BN          # eq. (6)
    # 1/(tau s + 1)^2 with output and rate, zero-order hold (scipy, independent of the FMU)
    a = np.array([[-1 / TAU_PRE, 0], [1 / TAU_PRE, -1 / TAU_PRE]])
    b = np.array([[1 / TAU_PRE], [0]])
    cm = np.array([[0, 1], [1 / TAU_PRE, -1 / TAU_PRE]])
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, cm, np.zeros((2, 1))), STEP, "zoh")
    _, expected, _ = signal.dlsim((ad, bd, cd, dd, STEP), u_nominal)
    dev_ref = np.max(np.abs(y["pitch_ref"] - expected[:, 0]))
    dev_rate = np.max(np.abs(y["pitch_ref_dot"] - expected[:, 1]))
    print(f"largest deviation: pitch_ref {dev_ref:.2e} rad, pitch_ref_dot {dev_rate:.2e} rad/s")
    assert np.max(np.abs(expected[:, 0])) > 0.1
    assert dev_ref < 1e-10 and dev_rate < 1e-8
    assert np.all(y["u_rc"] == 0.0)


@pytest.mark.parametrize("omega", [0.1, 0.5, 2.0])
def test_with_rcita_compensator_matches_eq7(fmus, omega):
    """uRC(s) = -F(s) q^(s) / bN with q^ = s^2 e1 - bN u (eqs. 7, 9), F = f g/((s+f)(s+g)),
    for a sinusoidal travel error: amplitude and phase at the frequency, in steady state."""
    amplitude = 0.02
    with open_block(fmus, "position_ctrl", name=f"pos{omega}") as c:
        t, y = run(c, 30.0 + 4 * math.pi / omega,
                   lambda t: {"travel": amplitude * math.sin(omega * t), "travel_ref": 0.0,
                              "travel_ref_dot": 0.0})
    steady = t >= 30.0
    # u_rc and pitch_cmd read at t_k belong to the sample taken at t_k - h
    e1 = phasor(t[steady], amplitude * np.sin(omega * t[steady]), omega)
    u = phasor(t[steady] - STEP, y["pitch_cmd"][steady], omega)
    u_rc = phasor(t[steady] - STEP, y["u_rc"][steady], omega)
    expected = continuous_compensator_response(F, G, BN, omega, e1, u)
    error = abs(u_rc - expected) / abs(expected)
    phase = abs(np.angle(u_rc / expected))
    sampled = sampled_compensator_response(F, G, BN, omega, e1, u)
    error_s = abs(u_rc - sampled) / abs(sampled)
    print(f"omega {omega}: |uRC| {abs(u_rc):.4g} expected {abs(expected):.4g}, "
          f"relative error {error:.2e}, phase error {phase:.2e} rad; vs sampled {error_s:.1e}")
    # the compensator sees its inputs through a zero-order hold: an O(omega h) deviation
    assert error < 2 * omega * STEP + 1e-3
    assert phase < 2 * omega * STEP + 1e-3
    assert error_s < 1e-6


def test_outputs_do_not_move_without_a_step(fmus):
    with open_block(fmus, "position_ctrl") as c:
        run(c, 2.0, travel_profile)
        before = [c.get(n) for n in c.names("output")]
        c.set("travel", 1.0)
        c.set("travel_ref", -1.0)
        c.set("travel_ref_dot", 3.0)
        assert [c.get(n) for n in c.names("output")] == before
        c.do_step(2.01, STEP)
        assert [c.get(n) for n in c.names("output")] != before
