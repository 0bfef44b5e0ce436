"""formulation="deviation": the motion as its deviation from a stationary motion.

Checked against exact truths (a stationary motion stays put: its separation is constant), a
second formulation (formulation="relative", itself checked against scipy in test_simulate.py)
and the stability module's linear frequencies (an independent eigenvalue computation).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import springsat as ss
from problems import R1


def ulp(x: float) -> float:
    return float(np.spacing(abs(x)))


@pytest.mark.parametrize("k", [1e-4, 1.0, 1e4])
def test_a_stationary_motion_keeps_its_separation_to_a_few_ulps(k: float) -> None:
    p = ss.Params(k=k)
    eq = ss.radial(p, R1)
    span = 10 * 2 * math.pi / eq.omega
    t_eval = np.linspace(0.0, span, 101)
    t_eval[-1] = span
    kwargs = dict(method="dop853", rtol=1e-13, t_eval=t_eval, max_steps=10_000_000)
    dev = ss.simulate(
        p, eq.relative_state(), (0.0, span), formulation="deviation", reference=eq, **kwargs
    )
    rel = ss.simulate(p, eq.relative_state(), (0.0, span), formulation="relative", **kwargs)
    assert dev.success and rel.success
    unit = ulp(eq.separation)
    dev_drift = np.abs(dev.separation - eq.separation).max()
    rel_drift = np.abs(rel.separation - eq.separation).max()
    extension_error = np.abs(dev.extension - eq.extension).max()
    # The Rust tests (crates/core/tests/deviation.rs) measure 1 ulp for the deviation, 5 for
    # the softest spring (3 to 9 with the tolerance: rounding noise, to which it answers
    # most), 69-7557 for the relative formulation; their bounds are these.
    few = (10 if k < 1e-2 else 4) * unit
    assert dev_drift <= few, f"{dev_drift / unit:.1f} ulps"
    assert rel_drift > 10 * max(dev_drift, unit), f"{rel_drift / unit:.1f} ulps"
    # The extension from the deviation itself: no worse than the separation, and for the
    # stiff spring (extension 3.5e-9 m) within an ulp of |d|, where |d| - l is rounded to it.
    assert extension_error <= few
    if k >= 1.0:
        assert extension_error <= unit
    # The centre of mass stays within an ulp of the orbit's radius.
    com = dev.relative[0:3]
    angle = eq.omega * dev.t
    turned = np.stack(
        [
            np.cos(angle) * eq.com[0] - np.sin(angle) * eq.com[1],
            np.sin(angle) * eq.com[0] + np.cos(angle) * eq.com[1],
            np.full_like(angle, eq.com[2]),
        ]
    )
    assert np.linalg.norm(com - turned, axis=0).max() <= 4 * ulp(np.linalg.norm(eq.com))


def test_a_perturbed_motion_is_the_relative_formulations_motion() -> None:
    p = ss.Params(k=0.07, mu=0.01)
    eq = ss.radial(p, R1)
    delta = np.zeros(12)
    delta[3:6] = [0.01, -0.005, 0.002]
    delta[9:12] = [-0.001, 0.0005, 0.0003]
    perturbed = eq.relative_state().perturbed(delta)
    span = 2 * math.pi / eq.omega
    t_eval = np.linspace(0.0, span, 51)
    t_eval[-1] = span
    rtol = 1e-12
    dev = ss.simulate(
        p,
        perturbed,
        (0.0, span),
        formulation="deviation",
        reference=eq,
        rtol=rtol,
        method="dop853",
        t_eval=t_eval,
    )
    rel = ss.simulate(p, perturbed, (0.0, span), rtol=rtol, method="dop853", t_eval=t_eval)
    assert dev.success and rel.success
    # The relative run keeps d to rtol (|d| + l) per step over ~3000 steps: 1e3 times that
    # bounds its error; the deviation run's is far smaller.
    gap = np.abs(dev.relative[3:6] - rel.relative[3:6]).max()
    assert gap < 1e3 * rtol * 4.0, gap
    # The motion is far from the reference: the separation moved by centimetres.
    assert np.abs(dev.separation - eq.separation).max() > 1e-3


def test_pitch_and_roll_librations_oscillate_at_the_stability_modules_frequencies() -> None:
    # A small pitch rate, then a small roll rate, on the radial motion (no friction): the
    # measured periods of the pitch and of the roll are those of the linear modes that the
    # stability module computes from the Jacobian (an independent eigenvalue computation).
    # One mode at a time: excited together, the pitch's rate modulates the roll's tidal
    # stiffness and shifts its frequency by the square of that modulation (measured 6.6e-6
    # for a pitch of 2.7e-4 rad).
    p = ss.Params(k=0.07)
    eq = ss.radial(p, R1)
    frequencies = np.abs(ss.stability(p, eq).eigenvalues.imag)
    span = 6 * 2 * math.pi / eq.omega
    t_eval = np.linspace(0.0, span, 20001)
    t_eval[-1] = span

    def measured(component: int, angle: str) -> float:
        delta = np.zeros(12)
        delta[component] = 1e-6  # the separation's rate, m/s
        sol = ss.simulate(
            p,
            eq.relative_state().perturbed(delta),
            (0.0, span),
            formulation="deviation",
            reference=eq,
            rtol=1e-10,
            method="dop853",
            t_eval=t_eval,
        )
        assert sol.success
        a = getattr(sol, angle)
        s = np.sign(a)
        i = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
        # Linear interpolation across a zero of a sinusoid sampled 1.75 s apart: its error is
        # third order in w dt ~ 4e-3, some 1e-8 of a period.
        t = sol.t[i] - a[i] * (sol.t[i + 1] - sol.t[i]) / (a[i + 1] - a[i])
        return 2 * math.pi / float(np.diff(t).mean())

    for component, angle, expected in [(10, "pitch", math.sqrt(3)), (11, "roll", 2.0)]:
        frequency = measured(component, angle)
        nearest = frequencies[np.argmin(np.abs(frequencies - frequency))]
        # The amplitude (2.7e-4 rad) shifts the frequency by its square, about 1e-7.
        assert abs(frequency / nearest - 1) < 1e-6, (angle, frequency / eq.omega)
        # And the mode is the one the theory names: sqrt(3) w (less 2/kappa) and 2 w.
        assert abs(frequency / eq.omega - expected) < 0.01 * expected, (angle, frequency)


def test_deviation_errors_name_the_reference() -> None:
    p = ss.Params(k=0.07)
    eq = ss.radial(p, R1)
    with pytest.raises(ss.InvalidSettingError, match="reference"):
        ss.simulate(p, eq.relative_state(), (0.0, 10.0), formulation="deviation")
    with pytest.raises(ss.InvalidSettingError, match="reference"):
        ss.simulate(p, eq.relative_state(), (0.0, 10.0), reference=eq)
    with pytest.raises(TypeError, match="reference"):
        ss.simulate(p, eq.relative_state(), (0.0, 10.0), formulation="deviation", reference=1.0)  # type: ignore[arg-type]
