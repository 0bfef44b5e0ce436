"""The reliability rules (docs/DESIGN.md) through Python, on the inputs most likely to break them.

No hang (pytest-timeout turns one into a failure), no abort, no verdict on an equilibrium of
other parameters, no message that blames the wrong thing, no overflowing derived parameter,
no degenerate result.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import springsat as ss
from problems import R1

P = ss.Params()


@pytest.mark.timeout(60)
def test_stability_of_an_overflowing_spring_is_an_error_not_a_hang() -> None:
    p = ss.Params(k=1e308)
    for eq in (ss.radial(p, R1), ss.along_track(p, 7e6)):
        with pytest.raises(ss.InvalidParameterError, match="`k`"):
            ss.stability(p, eq)


def test_a_too_large_output_is_refused_naming_max_steps() -> None:
    eq = ss.radial(ss.Params(k=1e12), R1)
    with pytest.raises(ss.InvalidSettingError, match="max_steps") as info:
        ss.simulate(ss.Params(k=1e12), eq.relative_state(), (0.0, 1e6), max_steps=10**12)
    assert "max_output_points" in str(info.value)


def test_the_physical_root_of_a_stiff_spring_is_radials() -> None:
    for k in (1e9, 1e10, 1e11, 1e12, 1e13):
        p = ss.Params(k=k)
        eq = ss.radial(p, R1)
        physical = [r for r in ss.radial_roots(p, R1) if r.kind == "physical"]
        assert any(r.extension == pytest.approx(eq.extension, rel=1e-15) for r in physical), (
            k,
            physical,
        )


def test_stability_refuses_an_equilibrium_of_other_parameters() -> None:
    with pytest.raises(ss.InvalidStateError, match="`eq`"):
        ss.stability(P.replace(k=10.0), ss.radial(P, R1))


def test_zero_atol_with_zero_components_finishes() -> None:
    eq = ss.radial(P, R1)
    period = 2 * math.pi / eq.omega
    sol = ss.simulate(P, eq.relative_state(), (0.0, 0.1 * period), atol=0.0, rtol=1e-10)
    assert sol.success, sol.message
    assert np.isfinite(sol.y).all()


def test_an_overflowing_default_atol_names_the_state() -> None:
    p = P.replace(planet_radius=0.0)
    start = ss.RelativeState(np.array([0, 0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0], dtype=float))
    with pytest.raises(ss.SpringsatError) as info:
        ss.simulate(p, start, (0.0, 10.0))
    message = str(info.value)
    assert "`com`" in message and "setting `atol`" not in message, message


def test_an_unstable_fixed_step_is_reported_as_such() -> None:
    p = ss.Params(k=1e12)
    eq = ss.radial(p, R1)
    sol = ss.simulate(p, eq.relative_state(), (0.0, 1.0), method="rk4", dt=1e-4)
    assert not sol.success
    assert "unstable" in sol.message and "collapsed" not in sol.message, sol.message


def test_derived_parameters_do_not_overflow() -> None:
    assert ss.Params(m1=1e160, m2=1e160).reduced_mass == 5e159
    with pytest.raises(ss.InvalidParameterError, match="total mass"):
        ss.Params(m1=1e308, m2=1e308)


def test_degenerate_stationary_motions_are_errors() -> None:
    with pytest.raises(ss.NoEquilibriumError):
        ss.along_track(P, 1e308)
    w = ss.radial(P, R1).omega
    with pytest.raises(ss.NoEquilibriumError):
        ss.orbit_normal(P.replace(k=5e-324), w)


def test_messages_print_floats_in_their_shortest_form() -> None:
    with pytest.raises(ss.SpringsatError) as info:
        ss.radial(P.replace(l=1e308), R1)
    assert len(str(info.value)) < 200, str(info.value)


@pytest.mark.timeout(120)
def test_a_large_output_under_a_memory_limit_is_an_error_not_an_abort() -> None:
    # 5 million output times under a 1.5 GB address-space limit, in a child process (the
    # limit must not reach this one): an error, never an abort (SIGABRT, "memory allocation
    # of N bytes failed").
    code = (
        "import resource, numpy as np, springsat as ss\n"
        "resource.setrlimit(resource.RLIMIT_AS, (1_500_000_000, 1_500_000_000))\n"
        "p = ss.Params(); eq = ss.radial(p, 7000002.0)\n"
        "try:\n"
        "    s = ss.simulate(p, eq.relative_state(), (0, 1000.0),\n"
        "                    t_eval=np.linspace(0, 1000, 5_000_000), max_steps=10**7)\n"
        "    print('finished', s.success)\n"
        "except MemoryError as e:\n"
        "    print('MemoryError', e)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=100)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.startswith(("MemoryError", "finished")), run.stdout


def test_max_output_points_bounds_t_eval_and_can_be_raised() -> None:
    eq = ss.radial(P, R1)
    t_eval = np.linspace(0.0, 10.0, 101)
    with pytest.raises(ss.InvalidSettingError, match="`t_eval`") as info:
        ss.simulate(P, eq.relative_state(), (0.0, 10.0), t_eval=t_eval, max_output_points=100)
    assert "max_output_points = 100" in str(info.value), info.value
    sol = ss.simulate(P, eq.relative_state(), (0.0, 10.0), t_eval=t_eval, max_output_points=101)
    assert sol.success and sol.t.shape == (101,)
    # The chunk runner reads it through the same options; its grid is every run's, so the
    # whole chunk is refused, before anything is allocated; then allowed.
    with pytest.raises(ss.InvalidSettingError, match=r"`t_eval`.*max_output_points = 100"):
        ss._springsat._simulate_chunk(
            [P], [eq.relative_state()], (0.0, 10.0), t_eval=t_eval, max_output_points=100
        )
    allowed = ss._springsat._simulate_chunk(
        [P], [eq.relative_state()], (0.0, 10.0), t_eval=t_eval, max_output_points=101
    )
    assert allowed["status"].tolist() == [0] and allowed["length"].tolist() == [101]


@pytest.mark.parametrize(
    ("value", "error"),
    [(True, TypeError), (2.0, TypeError), (2**70, ss.InvalidSettingError)],
)
def test_max_output_points_is_read_like_max_steps(value: object, error: type) -> None:
    eq = ss.radial(P, R1)
    with pytest.raises(error, match="max_output_points"):
        ss.simulate(P, eq.relative_state(), (0.0, 1.0), max_output_points=value)


#: The hostile trial's limit of address space for each case (6 GB), in a child process.
LIMIT = (
    "import resource\n"
    "resource.setrlimit(resource.RLIMIT_AS, (6_000_000_000, 6_000_000_000))\n"
    "import numpy as np, springsat as ss\n"
    "p = ss.Params(); eq = ss.radial(p, 7000002.0)\n"
)


def run_limited(code: str) -> str:
    """Runs `code` after LIMIT in a child process; its output (an abort fails the test)."""
    run = subprocess.run(
        [sys.executable, "-c", LIMIT + code], capture_output=True, text=True, timeout=100
    )
    assert run.returncode == 0, (run.returncode, run.stderr[-2000:])
    return run.stdout


@pytest.mark.timeout(120)
@pytest.mark.parametrize(
    ("call", "expected"),
    [
        # The reproducers: one run, and two, of 11 million output times each.
        (
            "ss.simulate_many(p, [eq], (0, 100), t_eval=np.linspace(0, 100, 11_000_000))",
            "InvalidSettingError invalid setting `t_eval`: has 11000000 times",
        ),
        (
            "ss.simulate_many(p, [eq] * 2, (0, 100), t_eval=np.linspace(0, 100, 11_000_000))",
            "InvalidSettingError invalid setting `t_eval`: has 11000000 times",
        ),
        # Each run within max_output_points, all of them above the total limit.
        (
            "ss.simulate_many(p, [eq] * 3, (0, 100), t_eval=np.linspace(0, 100, 4_000_000))",
            "InvalidSettingError invalid setting `t_eval`: 3 runs of 4000000 output times",
        ),
        # The total limit raised beyond what 6 GB hold: a MemoryError, not an abort.
        (
            "ss.simulate_many(p, [eq] * 30, (0, 100), t_eval=np.linspace(0, 100, 4_000_000),"
            " max_total_output_points=10**9)",
            "MemoryError out of memory: the ensemble's results",
        ),
        pytest.param(
            "ss.simulate(p, eq, (0, 1.0), dense_output=True).sol(np.zeros(100_000_000))",
            "MemoryError out of memory: the states at the times `t`",
            marks=pytest.mark.slow,  # copies 0.8 GB of times: a few seconds
        ),
        # 4 GB of times, whose copy does not fit beside them.
        (
            "ss.simulate(p, eq, (0, 1.0), dense_output=True).sol.separation(np.zeros(500_000_000))",
            "MemoryError out of memory: a copy of an array argument",
        ),
    ],
)
def test_outputs_too_large_are_errors_before_allocating_not_aborts(
    call: str, expected: str
) -> None:
    code = (
        "try:\n"
        f"    {call}\n"
        "    print('finished')\n"
        "except (ss.SpringsatError, MemoryError) as e:\n"
        "    print(type(e).__name__, e)\n"
    )
    out = run_limited(code)
    assert out.startswith(expected), out
