//! The planet's gravity: the field at one point, the difference of the field between two
//! nearby points without cancellation (what the separation's acceleration needs), and what
//! the stationary motions and the stability analysis ask of it (its symmetry, its pull on a
//! motion that turns rigidly about `Oz`).
//!
//! [`Central`] is the point-mass planet of the paper. A gravity model answers in units of its
//! own `GM`: [`Gravity::pull_and_difference`] gives the pull `-g(r)/GM` (`r/|r|^3` for the
//! point mass), so that a formulation multiplies by `-GM` once, after it has combined the
//! points' pulls with their mass fractions.

use super::scalar::Real;
use super::vector::Vec3;

/// The symmetries of a gravity field, which decide what the angular momentum conserves and
/// which neutral modes the stability analysis removes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Symmetry {
    /// Invariant under every rotation about the planet's centre (a point mass): every
    /// component of the angular momentum is conserved.
    Spherical,
    /// Invariant under rotations about `Oz` only (an oblate planet): the angular momentum's
    /// `z` component is conserved.
    Axial,
}

/// A model of the planet's gravity, over the scalar `S`.
///
/// Every method is a function of positions only (m) and returns accelerations per unit `GM`
/// (1/m^2), except [`Gravity::acceleration`] (m/s^2).
pub trait Gravity<S: Real> {
    /// The gravitational parameter `GM`, m^3/s^2.
    fn gm(&self) -> S;

    /// The field's acceleration `g(r)` at `r`, m/s^2: for the absolute formulations.
    fn acceleration(&self, r: &Vec3<S>) -> Vec3<S>;

    /// `-g(a)/GM` and the difference `-(g(a + d) - g(a))/GM`, computed without cancellation
    /// when `|d| << |a|` (1/m^2): what the relative formulations need of a pair of points
    /// `a` and `a + d`.
    fn pull_and_difference(&self, a: &Vec3<S>, d: &Vec3<S>) -> (Vec3<S>, Vec3<S>);

    /// The difference `-(g(a + d) - g(a))/GM` alone (1/m^2), as in
    /// [`Gravity::pull_and_difference`].
    fn difference(&self, a: &Vec3<S>, d: &Vec3<S>) -> Vec3<S> {
        self.pull_and_difference(a, d).1
    }

    /// The rates `(c_xy, c_z)` (1/s^2) with which the field at `r` pulls towards `Oz` and
    /// towards the plane `z = 0`: `g(r) = -(c_xy x, c_xy y, c_z z)`, the same at every
    /// rotation of `r` about `Oz` for a field with at least [`Symmetry::Axial`].
    fn axial_rates(&self, r: &Vec3<S>) -> (S, S);

    /// The square of the rate (1/s^2) of a circular orbit of radius `r` (m) in the equatorial
    /// plane: the field's pull there over `r`.
    fn circular_rate2(&self, r: S) -> S;

    /// The radius (m) of the circular equatorial orbit whose rate squared is `rate2` (1/s^2):
    /// the inverse of [`Gravity::circular_rate2`].
    fn circular_radius(&self, rate2: S) -> S;

    /// The field's pull (m/s^2, towards the centre) at the distance `r` (m) in the
    /// equatorial plane.
    fn equatorial_pull(&self, r: S) -> S;

    /// `circular_rate2(r_outer - s) - circular_rate2(r_outer)` (1/s^2) for two points `s`
    /// (m) apart on one radius of the equatorial plane, without cancellation: the tidal
    /// stretch per metre that a radial link balances.
    fn equatorial_rate2_difference(&self, r_outer: S, s: S) -> S;

    /// `(d circular_rate2 / dr)(r) / over` (1/(s^2 m) over `over`'s unit) at `r` (m).
    fn circular_rate2_slope_over(&self, r: S, over: S) -> S;

    /// The square of the rate (1/s^2) at which two masses `m1` and `m2` (kg) at `r1` and
    /// `r2` (m) on one radius of the equatorial plane turn when the field alone holds their
    /// centre of mass on its circle: `(m1 g(r1) + m2 g(r2)) / (m1 r1 + m2 r2)` with `g` the
    /// [`Gravity::equatorial_pull`] (paper eq. 13 for the point mass).
    fn radial_pair_rate2(&self, m1: S, r1: S, m2: S, r2: S) -> S {
        (m1 * self.equatorial_pull(r1) + m2 * self.equatorial_pull(r2)) / (m1 * r1 + m2 * r2)
    }

    /// The potential energy of masses `m_i` (kg) at `r_i` (m), J.
    fn potential_energy(&self, points: &[(S, Vec3<S>)]) -> S;

    /// The field's symmetry.
    fn symmetry(&self) -> Symmetry;
}

/// The point-mass planet: `g(r) = -GM r/|r|^3`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Central<S> {
    /// `GM`, m^3/s^2.
    pub gm: S,
}

impl<S: Real> Central<S> {
    /// The field of the gravitational parameter `gm` (m^3/s^2).
    pub fn new(gm: S) -> Self {
        Self { gm }
    }
}

/// `(a + d)/|a + d|^3 - a/|a|^3` and `1/|a|^3` (1/m^2, 1/m^3) without cancellation when
/// `|d| << |a|` (Encke's method): with `q = (2 a.d + |d|^2)/|a|^2`, so that
/// `|a + d|^2 = |a|^2 (1 + q)`, the difference is
/// `(d - a q (3 + 3q + q^2)/(1 + (1 + q)^(3/2))) / |a + d|^3`.
#[inline(always)]
pub(crate) fn encke<S: Real>(a: &Vec3<S>, d: &Vec3<S>) -> (Vec3<S>, S) {
    let a2 = a.norm_squared();
    let a_norm = a2.sqrt();
    let inv_a2 = a2.recip();
    let inv_a3 = inv_a2 / a_norm;
    let q = (a.dot(d) * 2.0 + d.norm_squared()) * inv_a2;
    let one_plus_q = q + 1.0;
    // (1 + q)^(3/2) = |a + d|^3 / |a|^3; one division gives both of its reciprocals below.
    let power = one_plus_q * one_plus_q.sqrt();
    let inv_both = (power * (power + 1.0)).recip();
    let growth = q * ((q * (q + 3.0)) + 3.0) * power * inv_both;
    let inv_r1_cubed = inv_a3 * (power + 1.0) * inv_both;
    ((*d - a.scale(growth)).scale(inv_r1_cubed), inv_a3)
}

impl<S: Real> Gravity<S> for Central<S> {
    #[inline(always)]
    fn gm(&self) -> S {
        self.gm
    }

    #[inline(always)]
    fn acceleration(&self, r: &Vec3<S>) -> Vec3<S> {
        let n = r.norm();
        r.scale(-(self.gm / (n * n * n)))
    }

    #[inline(always)]
    fn pull_and_difference(&self, a: &Vec3<S>, d: &Vec3<S>) -> (Vec3<S>, Vec3<S>) {
        let (difference, inv_a3) = encke(a, d);
        (a.scale(inv_a3), difference)
    }

    #[inline(always)]
    fn difference(&self, a: &Vec3<S>, d: &Vec3<S>) -> Vec3<S> {
        encke(a, d).0
    }

    #[inline(always)]
    fn axial_rates(&self, r: &Vec3<S>) -> (S, S) {
        let n = r.norm();
        let rate = self.gm / (n * n * n);
        (rate, rate)
    }

    #[inline(always)]
    fn circular_rate2(&self, r: S) -> S {
        self.gm / (r * r * r)
    }

    #[inline(always)]
    fn circular_radius(&self, rate2: S) -> S {
        (self.gm / rate2).cbrt()
    }

    #[inline(always)]
    fn equatorial_pull(&self, r: S) -> S {
        self.gm / (r * r)
    }

    /// `GM (1/r2^3 - 1/r1^3)` as `GM s (r1^2 + r1 r2 + r2^2)/(r1^3 r2^3)` (`r1 = r_outer`,
    /// `r2 = r1 - s`), which has no cancellation.
    #[inline(always)]
    fn equatorial_rate2_difference(&self, r_outer: S, s: S) -> S {
        let (r1, r2) = (r_outer, r_outer - s);
        self.gm * s * (r1 * r1 + r1 * r2 + r2 * r2) / (r1 * r1 * r1 * r2 * r2 * r2)
    }

    /// `-3 GM / (r^4 over)`, one division.
    #[inline(always)]
    fn circular_rate2_slope_over(&self, r: S, over: S) -> S {
        let r2 = r * r;
        -((self.gm * 3.0) / (r2 * r2 * over))
    }

    /// Paper eq. (13): `GM (m1 r2^2 + m2 r1^2) / (r1^2 r2^2 (m1 r1 + m2 r2))`.
    #[inline(always)]
    fn radial_pair_rate2(&self, m1: S, r1: S, m2: S, r2: S) -> S {
        self.gm * (m1 * r2 * r2 + m2 * r1 * r1) / (r1 * r1 * r2 * r2 * (m1 * r1 + m2 * r2))
    }

    fn potential_energy(&self, points: &[(S, Vec3<S>)]) -> S {
        let mut sum = S::constant(0.0);
        for (i, (m, r)) in points.iter().enumerate() {
            let term = *m / r.norm();
            sum = if i == 0 { term } else { sum + term };
        }
        -(self.gm * sum)
    }

    fn symmetry(&self) -> Symmetry {
        Symmetry::Spherical
    }
}
