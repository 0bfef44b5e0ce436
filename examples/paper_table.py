"""The paper's table and the three stationary motions, with their linear stability.

For each stiffness k of Kovalev and Sudakov's table, the radial stationary motion (S3) with
A1 at r1 = 7000002 m: A2's radius r2 and the separation r1 - r2, beside the rows the paper
prints (rounded to the millimetre). Then the three families on the paper's example (k = 0.001
kg/s^2), each with its stability verdict. Writes paper_table.png: the separation and the
spring's extension against k.

Run: ``python examples/paper_table.py`` (``SPRINGSAT_EXAMPLE_SIZE=small`` for the quick run
the tests use: six stiffnesses instead of forty).
"""

import os

import matplotlib
import numpy as np
from matplotlib.figure import Figure

import springsat as ss

matplotlib.use("Agg")
SMALL = os.environ.get("SPRINGSAT_EXAMPLE_SIZE") == "small"

R1 = 7_000_002.0  # A1's distance from the planet's centre, m
# The paper's table (k in kg/s^2: r2 and r1 - r2 in m, rounded to the millimetre).
PAPER = {0.0001: (6999999.578, 2.422), 0.001: (6999999.965, 2.035), 0.07: (7000000.000, 2.000)}

p = ss.Params()  # the paper's example: GM = 3.986005e14 m^3/s^2, m1 = m2 = 10 kg, l = 2 m
print(f"radial stationary motion at r1 = {R1:.0f} m")
print(f"{'k (kg/s^2)':>11} {'r2 (m)':>16} {'r1 - r2 (m)':>12} {'paper r2':>12} {'paper r1-r2':>11}")
for k, (paper_r2, paper_separation) in PAPER.items():
    eq = ss.radial(p.replace(k=k), r1=R1)
    print(
        f"{k:11.4f} {eq.r2:16.6f} {eq.separation:12.6f} {paper_r2:12.3f} {paper_separation:11.3f}"
    )

print("\nthe three stationary motions at k = 0.001 kg/s^2")
s3 = ss.radial(p, r1=R1)  # S3, along the radius
s1 = ss.along_track(p, r=7.0e6)  # S1, both points on the circle r = 7000 km
s2 = ss.orbit_normal(p, omega=s3.omega)  # S2, one point above the other, at S3's rate
for eq in (s1, s2, s3):
    st = ss.stability(p, eq)
    print(
        f"{eq.family:>12}: omega {eq.omega:.9e} rad/s, separation {eq.separation:.9f} m,"
        f" {st.verdict}, growth rate {st.growth_rate:.3e} 1/s"
    )

threshold = ss.radial_threshold(p, r1=R1)
print(f"\nthe radial family exists at r1 = {R1:.0f} m for k > {threshold.k:.6e} kg/s^2")

# The separation and the extension from the paper's least stiffness on (nearer the
# threshold the separation grows without bound: two roots of the quartic meet there).
ks = np.geomspace(1e-4, 10.0, 6 if SMALL else 40)
motions = [ss.radial(p.replace(k=k), r1=R1) for k in ks]
fig = Figure(figsize=(8.0, 6.0), layout="constrained")
top, bottom = fig.subplots(2, 1, sharex=True)
top.semilogx(ks, [eq.separation for eq in motions], "-", label="springsat")
top.semilogx(list(PAPER), [row[1] for row in PAPER.values()], "o", label="the paper's table")
top.set_ylabel("separation r1 - r2 (m)")
top.legend()
bottom.loglog(ks, [eq.extension for eq in motions], "-")
bottom.set_xlabel("stiffness k (kg/s$^2$)")
bottom.set_ylabel("extension r1 - r2 - l (m)")
top.set_title(f"radial stationary motion, r1 = {R1:.0f} m")
fig.savefig("paper_table.png", dpi=100)
print("wrote paper_table.png")
