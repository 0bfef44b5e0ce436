"""Stiffness: a run whose steps sit at the method's stability limit says so (Solution.stiff,
stiff_at and a sentence in its message; per run in ensembles), goes on to its end with its
status unchanged, and keeps the flag through pickling and ensembles' Solutions."""

from __future__ import annotations

import pathlib
import pickle

import numpy as np
import pytest

import springsat as ss

#: The hostile trial's link (k = 1e6, mu = 2.5, m_red = 5 kg: 447 rad/s, friction 0.5 1/s)
#: at rest on its radial stationary motion: Dopri5's steps grow to the stability limit of the
#: link's oscillation (h w = 1.0) within a second or two (crates/core/tests/accuracy.rs).
STIFF = ss.Params(k=1e6, mu=2.5)


def _at_rest() -> ss.Equilibrium:
    return ss.radial(STIFF, 7_000_002.0)


#: Soft spring, strong friction (k/m_red = 1e-2 1/s^2, mu/m_red = 10 1/s): an overdamped
#: decay at -10 1/s, whose stability limit is on the negative real axis.
FRICTION = ss.Params(k=5e-2, mu=50.0)


# The cases of crates/core/tests/accuracy.rs (a_stiff_link_at_its_stability_limit_is_found_stiff),
# each with why it is or is not stiff: the stiff spring at rest, where Dopri5's steps grow to
# the limit of its 447 rad/s oscillation (h w = 1.0); DOP853's limit (5.96) is reached with
# less friction and a looser tolerance (mu = 0.25 at rtol 1e-6); Dopri5 on the strong friction
# reaches its limit on the real axis; DOP853 there takes steps of at most 3 m_red/mu
# (DOP853_FRICTION_STEP), below its limit, and is not stiff, nor is auto (DOP853 with friction).
@pytest.mark.parametrize(
    ("p", "method", "rtol", "span", "stretch", "stiff"),
    [
        (STIFF, "dopri5", 1e-9, 20.0, 0.0, True),
        (STIFF.replace(mu=0.25), "dop853", 1e-6, 20.0, 0.0, True),
        (FRICTION, "dopri5", 1e-9, 3000.0, 1e-3, True),
        (FRICTION, "dop853", 1e-9, 3000.0, 1e-3, False),
        (FRICTION, "auto", 1e-9, 3000.0, 1e-3, False),
    ],
    ids=[
        "stiff-spring-dopri5",
        "lightly-damped-dop853",
        "friction-dopri5",
        "friction-dop853",
        "friction-auto",
    ],
)
def test_a_run_at_its_stability_limit_says_it_is_stiff_and_goes_on(
    p: ss.Params, method: str, rtol: float, span: float, stretch: float, stiff: bool
) -> None:
    start = ss.radial(p, 7_000_002.0).relative_state()
    if stretch:
        start = start.perturbed([0.0, 0.0, 0.0, stretch, 0.0, 0.0] + [0.0] * 6)
    sol = ss.simulate(p, start, (0.0, span), method=method, rtol=rtol, t_eval=[span])
    assert sol.status == 0 and sol.success
    assert sol.t_final == span
    assert sol.stiff is stiff
    if not stiff:
        assert sol.stiff_at is None
        assert sol.message == "reached the end of the integration span"
        return
    assert sol.stiff_at is not None and 0.0 < sol.stiff_at < span
    assert sol.message.startswith(
        "reached the end of the integration span; the problem became stiff at t = "
    )
    # The time named, to every digit.
    assert float(sol.message.split("stiff at t = ")[1].split(" ")[0]) == sol.stiff_at
    copy = pickle.loads(pickle.dumps(sol))
    assert copy.stiff is True and copy.stiff_at == sol.stiff_at
    assert copy.message == sol.message


# As crates/core/tests/accuracy.rs (a_motion_that_is_not_stiff_is_not_found_so): the links of
# the benchmark problem, soft (k = 1e-3) and stiffer (k = 0.07, 110 times the orbital rate),
# moved off their radial motion, over four orbits, resolved by accuracy.
@pytest.mark.parametrize("k", [1e-3, 0.07])
@pytest.mark.parametrize(("method", "rtol"), [("dopri5", 1e-10), ("dop853", 1e-13)])
def test_a_run_that_is_not_stiff_says_nothing(k: float, method: str, rtol: float) -> None:
    p = ss.Params(k=k, mu=0.01)
    eq = ss.radial(p, 7_000_002.0)
    start = eq.relative_state().perturbed([0.0] * 3 + [0.01, 0.1, 0.0] + [0.0] * 6)
    span = (0.0, 4 * 2 * np.pi / eq.omega)
    sol = ss.simulate(p, start, span, method=method, rtol=rtol, t_eval=[span[1]])
    # Tested every 100 steps (crates/core/src/ode/stiffness.rs), 20 times at least.
    assert sol.naccepted > 2000
    assert sol.stiff is False and sol.stiff_at is None
    assert sol.message == "reached the end of the integration span"


def test_each_run_of_an_ensemble_says_whether_it_is_stiff() -> None:
    soft = ss.Params(k=1e-3, mu=0.01)
    runs = [STIFF, soft]
    starts = [_at_rest(), ss.radial(soft, 7_000_002.0)]
    ens = ss.simulate_many(runs, starts, (0.0, 20.0), method="dopri5", t_eval=[20.0])
    assert ens.stiff.tolist() == [True, False]
    assert 0.0 < ens.stiff_at[0] < 20.0 and np.isnan(ens.stiff_at[1])
    assert "became stiff at t =" in ens.message[0]
    assert "stiff" not in ens.message[1]
    first = ens[0]
    alone = ss.simulate(STIFF, _at_rest(), (0.0, 20.0), method="dopri5", t_eval=[20.0])
    assert first.stiff is True and first.stiff_at == alone.stiff_at
    assert first.message == alone.message
    assert ens[1].stiff is False and ens[1].stiff_at is None


def test_a_store_keeps_each_runs_stiffness(tmp_path: pathlib.Path) -> None:
    # One chunk per run, so that the stiff run and the other are stored apart and read back
    # together; a second call reads the finished store instead of computing.
    soft = ss.Params(k=1e-3, mu=0.01)
    runs = [STIFF, soft]
    starts = [_at_rest(), ss.radial(soft, 7_000_002.0)]
    options = dict(method="dopri5", t_eval=[20.0], chunk_size=1)
    once = ss.simulate_many(runs, starts, (0.0, 20.0), **options)
    path = tmp_path / "stiff.zarr"
    written = ss.simulate_many(runs, starts, (0.0, 20.0), store=path, **options)
    read = ss.simulate_many(runs, starts, (0.0, 20.0), store=path, **options)
    for ens in (written, read):
        np.testing.assert_array_equal(ens.stiff_at, once.stiff_at)
        assert ens.stiff.tolist() == [True, False]
        assert ens.message == once.message
        assert ens[0].stiff_at == once.stiff_at[0]
