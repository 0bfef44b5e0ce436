"""A stability map of the radial stationary motion over the stiffness and the orbit's radius.

For each stiffness k (kg/s^2) and each radius r1 of A1 (m), with friction mu = 1e-3 kg/s, the
radial stationary motion (where it exists: k above the family's threshold at that radius) and
its linear stability, mode by mode: the pitch libration's damping (its amplitude's e-folding
time, in orbits), the roll's (exactly neutral: the damper along the line exerts no torque on
it), or the growth rate of an unstable motion. Writes stability_map.png.

Run: ``python examples/stability_map.py`` (``SPRINGSAT_EXAMPLE_SIZE=small``: a 6 x 4 grid
instead of 60 x 40).
"""

import os

import matplotlib
import numpy as np

import springsat as ss
from springsat import plot

matplotlib.use("Agg")
SMALL = os.environ.get("SPRINGSAT_EXAMPLE_SIZE") == "small"
n_k, n_r = (6, 4) if SMALL else (60, 40)

p = ss.Params(mu=1e-3)
k = np.geomspace(3e-6, 1e-1, n_k)[:, None]  # stiffness, kg/s^2, along the first axis
r1 = np.linspace(6.6e6, 4.2e7, n_r)  # A1's radius, m, along the second axis
m = ss.stability_map(p, "radial", k=k, at=r1)

print(f"{m.exists.size} cells: {m.exists.sum()} with a radial motion, {m.stable.sum()} stable")
for j in (0, n_r - 1):
    column = m.exists[:, j]
    first = k[column.argmax(), 0] if column.any() else float("nan")
    print(f"r1 = {r1[j]:.4e} m: the least k of the grid with a radial motion {first:.4e} kg/s^2")
damped = m.pitch_rate_status == "determined"
orbits = m.omega[damped] / (2 * np.pi * m.pitch_decay_rate[damped])
print(f"pitch damping time {orbits.min():.3g} .. {orbits.max():.3g} orbits in {damped.sum()} cells")
print(f"pitch damping below its rounding bound in {(m.pitch_rate_status == 'undetermined').sum()}")
print(f"roll exactly neutral in {(m.roll_rate_status == 'exactly_neutral').sum()} cells")

fig = plot.stability_map(m, title="radial stationary motion, mu = 1e-3 kg/s")
fig.savefig("stability_map.png", dpi=100)
print("wrote stability_map.png")
