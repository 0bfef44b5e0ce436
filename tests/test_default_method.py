"""The default method is "auto": a run without ``method=`` is the run with ``method="auto"``,
bit for bit, and that is the run of the method auto resolves to: rkn12 without friction
outside the rotating frame, dop853 with friction (mu > 0) or in the rotating frame (the
Coriolis force), whatever the other settings; in an ensemble each run resolves its own.
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np
import pytest

import problems
import springsat as ss
from springsat import _springsat as native

UNDAMPED = ss.Params(k=1e-3, mu=0.0)
DAMPED = ss.Params(k=1e-3, mu=0.01)


def start(p: ss.Params) -> tuple[ss.RelativeState, ss.Equilibrium, float]:
    """The tumbling start near the radial motion at R1 (problems.tumbling)."""
    return problems.tumbling(p)


def resolved(p: ss.Params, formulation: str) -> str:
    """Auto's choice: rkn12 needs accelerations that do not depend on the velocities."""
    return "rkn12" if p.mu == 0 and formulation != "rotating" else "dop853"


def assert_bits(a: Any, b: Any) -> None:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    assert np.array_equal(a.view(np.int64), b.view(np.int64))


def assert_same_run(a: ss.Solution, b: ss.Solution) -> None:
    assert (a.status, a.nfev, a.naccepted, a.nrejected) == (
        b.status,
        b.nfev,
        b.naccepted,
        b.nrejected,
    )
    assert_bits(a.t, b.t)
    assert_bits(a.y, b.y)
    assert_bits(a.relative, b.relative)
    assert len(a.t_events) == len(b.t_events)
    for ta, tb in zip(a.t_events, b.t_events):
        assert_bits(ta, tb)
    if a.sol is not None or b.sol is not None:
        assert a.sol is not None and b.sol is not None
        inside = np.linspace(a.t[0], a.t[-1], 37)
        assert_bits(a.sol(inside), b.sol(inside))


def test_the_default_method_is_auto() -> None:
    assert inspect.signature(ss.simulate).parameters["method"].default == "auto"
    # simulate_many's runs take the options of simulate through the chunk runner.
    assert inspect.signature(native._simulate_chunk).parameters["method"].default == "auto"


@pytest.mark.parametrize("p", [UNDAMPED, DAMPED], ids=["mu=0", "mu=0.01"])
@pytest.mark.parametrize("formulation", ["relative", "inertial", "deviation", "rotating"])
def test_a_default_run_is_the_auto_run_and_its_resolved_method_bit_for_bit(
    p: ss.Params, formulation: str
) -> None:
    rel, eq, period = start(p)
    # Every setting but the method: dense output, events beside the impact, step bounds.
    options: dict[str, Any] = {
        "rtol": 1e-10,
        "formulation": formulation,
        "first_step": 5.0,
        "max_step": period / 40,
        "dense_output": True,
        "events": ["impact", "periapsis", "apoapsis"],
    }
    if formulation == "deviation":
        options["reference"] = eq
    if formulation == "rotating":
        options["omega"] = eq.omega
    span = (0.0, 2 * period)
    default = ss.simulate(p, rel, span, **options)
    assert default.status == 0, default.message
    assert sum(len(t) for t in default.t_events) > 0
    assert_same_run(default, ss.simulate(p, rel, span, method="auto", **options))
    method = resolved(p, formulation)
    assert_same_run(default, ss.simulate(p, rel, span, method=method, **options))
    # Not the former default.
    assert default.nfev != ss.simulate(p, rel, span, method="dopri5", **options).nfev


def test_the_default_keeps_the_separation_within_the_tolerances_bound() -> None:
    # The bound test_conventions puts on dopri5, the former default: the separation is
    # controlled to about rtol (|d| + l) = 4e-12 m per step at the default rtol 1e-9, so its
    # error after n steps is at most n times that. Checked against dop853 at rtol 1e-13
    # (some four orders of magnitude more accurate), with and without friction.
    for p in (UNDAMPED, DAMPED):
        rel, _, period = start(p)
        t_eval = np.linspace(0.0, period, 101)
        span = (0.0, period)
        reference = ss.simulate(p, rel, span, method="dop853", rtol=1e-13, t_eval=t_eval)
        sol = ss.simulate(p, rel, span, t_eval=t_eval)
        assert sol.status == 0, sol.message
        d = sol.relative[3:6] - reference.relative[3:6]
        error = float(np.linalg.norm(d, axis=0).max())
        assert error < sol.naccepted * 1e-9 * 4.2, (p.mu, error, sol.naccepted)


def test_dt_alone_is_refused_naming_the_fixed_step_methods() -> None:
    # dt belongs to rk4 and stormer; with the default method it is an error, as with dopri5.
    rel, _, _ = start(UNDAMPED)
    with pytest.raises(ss.InvalidSettingError, match="dt") as info:
        ss.simulate(UNDAMPED, rel, (0.0, 60.0), dt=1.0)
    text = str(info.value)
    assert "auto" in text and "rk4" in text and "stormer" in text and "max_step" in text


@pytest.mark.parametrize("lanes", [1, 4])
def test_each_run_of_an_ensemble_resolves_auto_for_itself(lanes: int) -> None:
    # Runs with and without friction interleaved, so that lanes of 4 hold both (lanes take
    # the runs that resolve to rkn12 and leave the others to run alone).
    rel, _, period = start(UNDAMPED)
    params = [
        UNDAMPED,
        DAMPED,
        ss.Params(k=2e-3, mu=0.0),
        ss.Params(k=1e-3, mu=0.02),
        ss.Params(k=5e-4, mu=0.0),
        ss.Params(k=2e-3, mu=0.01),
    ]
    t_eval = np.linspace(0.0, period, 11)
    span = (0.0, period)
    ens = ss.simulate_many(params, [rel] * len(params), span, t_eval=t_eval, workers=2, lanes=lanes)
    assert ens.options["method"] == "auto"
    for i, p in enumerate(params):
        alone = ss.simulate(p, rel, span, t_eval=t_eval, method=resolved(p, "relative"))
        assert int(ens.length[i]) == len(t_eval)
        assert ens.y is not None and ens.relative is not None
        assert_bits(ens.y[i], alone.y)
        assert_bits(ens.relative[i], alone.relative)
        assert ens[i].nfev == alone.nfev
