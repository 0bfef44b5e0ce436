"""The stiff link's ringing (issue 20 item 4), outside CI: the hostile trial (k = 1e6,
mu = 2.5, m_red = 5 kg: 447 rad/s, friction 0.5 1/s; the radial stationary motion at
r1 = 7000002 m with d moved 10 cm along y) over 60 s, the separation's largest error over 40
to 60 s (the physical oscillation decayed below the separation's tolerance) against DOP853 at
rtol 1e-13, for Dopri5 and DOP853 at rtol 1e-9 and 1e-11, with the default atol and with the
former default of the separation's velocity, rtol max(|d|, l) sqrt(k/m_red). Then the
accuracy sweep's cell k/m_red = 1e6 1/s^2, mu/m_red = 10 1/s (its start), DOP853 over 300 s:
what rings in the separation's velocity over its last second (4001 times), when the physical
oscillation has decayed by e^-1500, against DOP853 at rtol 1e-14 with steps of at most
half a radian of the link's 1000 rad/s.

    python benches/python/stiff_ringing.py
"""

from __future__ import annotations

import numpy as np

import springsat as ss


def main() -> None:
    p = ss.Params(k=1e6, mu=2.5)
    eq = ss.radial(p, 7_000_002.0)
    start = eq.relative_state().perturbed([0.0] * 4 + [0.1] + [0.0] * 7)
    t = 40.0 + 0.5 * np.arange(41)
    reference = ss.simulate(p, start, (0.0, 60.0), method="dop853", rtol=1e-13, t_eval=t)
    m_red = p.m1 * p.m2 / (p.m1 + p.m2)
    rate = np.sqrt(p.k / m_red)
    d = np.linalg.norm(np.asarray(start)[3:6])
    for rtol in (1e-9, 1e-11):
        tolerance = rtol * (d + p.l)
        for method in ("dopri5", "dop853"):
            for name, atol in (
                ("default", None),
                ("former", {"separation_velocity": rtol * max(d, p.l) * rate}),
            ):
                sol = ss.simulate(
                    p, start, (0.0, 60.0), method=method, rtol=rtol, t_eval=t, atol=atol
                )
                error = np.abs(sol.relative[3:6] - reference.relative[3:6]).max()
                print(
                    f"rtol {rtol:.0e} {method} {name} atol: {sol.naccepted} steps, separation "
                    f"off by {error:.2e} m ({error / tolerance:.1e} of rtol (|d| + l)), "
                    f"stiff at {sol.stiff_at}"
                )


def late_ringing() -> None:
    base = ss.Params()
    m_red = base.m1 * base.m2 / (base.m1 + base.m2)
    p = base.replace(k=1e6 * m_red, mu=10.0 * m_red)
    eq = ss.radial(p, 7_000_002.0)
    d = np.asarray(eq.relative_state())[3:6]
    along = d / np.linalg.norm(d)
    delta = np.zeros(12)
    delta[3:6] = 0.01 * along + 0.1 * np.cross([0.0, 0.0, 1.0], along)
    delta[11] = 1e-4
    start = eq.relative_state().perturbed(delta)
    t = np.linspace(299.0, 300.0, 4001)
    reference = ss.simulate(
        p, start, (0.0, 300.0), method="dop853", rtol=1e-14, max_step=0.5 / 1000.0, t_eval=t
    )
    for rtol in (1e-9, 1e-12):
        sol = ss.simulate(p, start, (0.0, 300.0), method="dop853", rtol=rtol, t_eval=t)
        velocity = np.abs(sol.relative[9:12] - reference.relative[9:12]).max()
        separation = np.abs(sol.relative[3:6] - reference.relative[3:6]).max()
        print(
            f"k/m_red = 1e6, mu/m_red = 10, dop853 rtol {rtol:.0e}: {sol.naccepted} steps; over "
            f"299-300 s the separation's velocity off by {velocity:.2e} m/s, the separation by "
            f"{separation:.2e} m; stiff at {sol.stiff_at}"
        )


if __name__ == "__main__":
    main()
    late_ringing()
