"""Stiffness: a run whose steps sit at the method's stability limit says so (Solution.stiff,
stiff_at and a sentence in its message; per run in ensembles), goes on to its end with its
status unchanged, and keeps the flag through pickling and ensembles' Solutions."""

from __future__ import annotations

import pickle

import numpy as np

import springsat as ss

#: The hostile trial's link (k = 1e6, mu = 2.5, m_red = 5 kg: 447 rad/s, friction 0.5 1/s)
#: at rest on its radial stationary motion: Dopri5's steps grow to the stability limit of the
#: link's oscillation (h w = 1.0) within a second or two (crates/core/tests/accuracy.rs).
STIFF = ss.Params(k=1e6, mu=2.5)


def _at_rest() -> ss.Equilibrium:
    return ss.radial(STIFF, 7_000_002.0)


def test_a_run_at_its_stability_limit_says_it_is_stiff_and_goes_on() -> None:
    span = (0.0, 20.0)
    sol = ss.simulate(STIFF, _at_rest(), span, method="dopri5", t_eval=[20.0])
    assert sol.status == 0 and sol.success
    assert sol.t_final == 20.0
    assert sol.stiff is True
    assert sol.stiff_at is not None and 0.0 < sol.stiff_at < 20.0
    assert sol.message.startswith(
        "reached the end of the integration span; the problem became stiff at t = "
    )
    # The time named, to every digit.
    assert float(sol.message.split("stiff at t = ")[1].split(" ")[0]) == sol.stiff_at
    copy = pickle.loads(pickle.dumps(sol))
    assert copy.stiff is True and copy.stiff_at == sol.stiff_at
    assert copy.message == sol.message


def test_a_run_that_is_not_stiff_says_nothing() -> None:
    # The paper's example, resolved by accuracy: tested 30 times (every 100 steps), never stiff.
    p = ss.Params(k=1e-3, mu=0.01)
    eq = ss.radial(p, 7_000_002.0)
    span = (0.0, 4 * 2 * np.pi / eq.omega)
    sol = ss.simulate(p, eq, span, method="dopri5", rtol=1e-10, t_eval=[span[1]])
    assert sol.naccepted > 3000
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
