"""AttitudeController FMU against docs/model.md §3: the control law of both channels, the robust
compensator of each channel against eq. (12), direct feedthrough, clipping, no wind-up."""
import math

import numpy as np
import pytest

from support.helpers import STEP, continuous_compensator_response, open_block, phasor, run
from support.helpers import sampled_compensator_response

BN = {"e": 0.0858, "p": 0.581}
K1 = {"e": 2.79, "p": 34.9}
K2 = {"e": 2.38, "p": 31.9}
F = {"e": 25.0, "p": 25.0}
G = {"e": 5.0, "p": 5.0}
ZERO = {"elevation": 0.0, "pitch": 0.0, "elevation_ref": 0.0, "elevation_ref_dot": 0.0,
        "pitch_ref": 0.0, "pitch_ref_dot": 0.0}


def test_first_sample_is_the_nominal_law_with_direct_feedthrough(fmus):
    """At the first sample the rate estimates and uRC are zero: V = (ue +- up)/2 with
    ui = -ki1 ei1 / bN_i (eq. 12); a changed input shows in Vf, Vb without a step."""
    with open_block(fmus, "attitude_ctrl") as c:
        for elevation, pitch, pitch_ref in ((0.01, -0.02, 0.0), (0.02, 0.01, 0.005)):
            c.set("elevation", elevation)
            c.set("pitch", pitch)
            c.set("pitch_ref", pitch_ref)
            ue = -K1["e"] * elevation / BN["e"]
            up = -K1["p"] * (pitch - pitch_ref) / BN["p"]
            assert c.get("Vf") == pytest.approx((ue + up) / 2, rel=1e-12)
            assert c.get("Vb") == pytest.approx((ue - up) / 2, rel=1e-12)
            assert c.get("u_rc_e") == 0.0 and c.get("u_rc_p") == 0.0


def test_rate_term_after_a_step(fmus):
    """The second sample adds -ki2 (backward-Euler rate) / bN and the compensator's output."""
    with open_block(fmus, "attitude_ctrl") as c:
        c.set("elevation", 0.0)
        c.do_step(0.0, STEP)
        c.set("elevation", 0.001)
        rate = 0.001 / (0.02 + STEP)
        ue = -(K1["e"] * 0.001 + K2["e"] * rate) / BN["e"] + c.get("u_rc_e")
        assert c.get("Vf") + c.get("Vb") == pytest.approx(ue, rel=1e-12)
        assert c.get("u_rc_e") != 0.0


@pytest.mark.parametrize("channel,angle", [("e", "elevation"), ("p", "pitch")])
@pytest.mark.parametrize("omega", [0.2, 1.0, 5.0])
def test_compensator_matches_eq12(fmus, channel, angle, omega):
    """uRC_i(s) = -F_i(s) q^_i(s) / bN_i with q^_i = s^2 e_i1 - bN_i u_i (eq. 12, realised
    like eq. 10), u_i the applied input (ue = Vf + Vb, up = Vf - Vb), for a sinusoidal
    angle error in steady state: amplitude and phase against the analytic value of the
    compensator sampled at 10 ms, and against continuous-time eq. (12) within the
    zero-order hold's effect."""
    amplitude = 0.005
    with open_block(fmus, "attitude_ctrl", name=f"att{channel}{omega}") as c:
        t, y = run(c, 5.0 + 4 * math.pi / omega,
                   lambda t: {**ZERO, angle: amplitude * math.sin(omega * t)})
    assert np.max(np.abs(y["Vf"])) < 16.55, "this test needs the linear range"
    steady = t >= 5.0
    sign = 1 if channel == "e" else -1
    e1 = phasor(t[steady], amplitude * np.sin(omega * t[steady]), omega)
    u = phasor(t[steady], y["Vf"][steady] + sign * y["Vb"][steady], omega)
    u_rc = phasor(t[steady], y[f"u_rc_{channel}"][steady], omega)
    f, g, bn = F[channel], G[channel], BN[channel]
    sampled = sampled_compensator_response(f, g, bn, omega, e1, u)
    error = abs(u_rc - sampled) / abs(sampled)
    phase = abs(np.angle(u_rc / sampled))
    continuous = continuous_compensator_response(f, g, bn, omega, e1, u)
    error_c = abs(u_rc - continuous) / abs(continuous)
    # The hold delays e1 by about h/2 inside the compensator while its direct term
    # f g e1 / bN uses the sample itself: that bounds the deviation from eq. (12).
    bound = omega * STEP * f * g * abs(e1) / bn / abs(continuous)
    print(f"{channel} omega {omega}: vs sampled {error:.1e} ({phase:.1e} rad), "
          f"vs continuous {error_c:.1e} (hold bound {bound:.1e})")
    assert error < 1e-6 and phase < 1e-6
    assert error_c < bound + 1e-3


def test_clipping_and_no_windup(fmus):
    """A large elevation error saturates both motors at v_max; the compensator, driven by
    the applied input, settles at uRC = applied ue instead of growing while clipped."""
    with open_block(fmus, "attitude_ctrl") as c:
        t, y = run(c, 20.0, lambda t: {**ZERO, "elevation": -0.5})
    v_max = 16.55
    assert np.all(y["Vf"][t > 0.5] == v_max) and np.all(y["Vb"][t > 0.5] == v_max)
    u_rc = y["u_rc_e"]
    assert abs(u_rc[-1] - 2 * v_max) < 1e-3 * v_max, "uRC tends to the applied ue"
    assert np.max(u_rc) <= 2 * v_max * (1 + 1e-9), "no overshoot beyond what was applied"
    with open_block(fmus, "attitude_ctrl", name="clip_low", v_min=-5.0, v_max=5.0) as c:
        _, y = run(c, 2.0, lambda t: {**ZERO, "elevation": 0.5})
    assert np.min(y["Vf"]) == -5.0 and np.max(y["Vf"]) <= 5.0


def test_recovers_from_saturation_in_closed_loop_with_the_plant(fmus):
    """Against the plant, a 30 deg elevation step saturates the motors for a while; with the
    anti-wind-up the error then settles without a large overshoot."""
    with open_block(fmus, "attitude_ctrl", v_min=-3.0, v_max=3.0) as ctrl, open_block(fmus, "plant") as plant:
        errors, clipped = [], 0
        for k in range(int(30.0 / STEP)):
            t = k * STEP
            ref = math.radians(30.0)
            ctrl.set("elevation", plant.get("elevation"))
            ctrl.set("pitch", plant.get("pitch"))
            ctrl.set("elevation_ref", ref)
            vf, vb = ctrl.get("Vf"), ctrl.get("Vb")
            clipped += vf == 3.0 or vb == 3.0
            plant.set("Vf", vf)
            plant.set("Vb", vb)
            errors.append(plant.get("elevation_true") - ref)
            ctrl.do_step(t, STEP)
            plant.do_step(t, STEP)
    errors = np.degrees(errors)
    assert clipped > 10, "the step should saturate the motors"
    assert np.max(errors) < 3.0, "overshoot after saturation"
    assert np.max(np.abs(errors[-500:])) < 0.2
