use nalgebra::Vector3;

use super::{Model, check_separation, check_separation_step, dual_jacobian, separation_coupling};
use crate::ode::OdeSystem;
use crate::params::Params;
use crate::physics::force::ForceScalar;
use crate::physics::gravity::encke;
use crate::physics::{AddedForces, Dual, Gravity, Link, Points, Real, Satellite, Vec3};
use crate::state::{FlatState, Matrix12, State, put_vec3, vec3_at};

/// The satellite described by its centre of mass and its separation, in the inertial frame.
///
/// Flat layout `[R, d, V, d']`: centre of mass `R` (m), separation `d = r1 - r2` (m), their
/// velocities `V` and `d'` (m/s). `R` is as large as the orbit; `d` is as small as the
/// satellite and keeps all its digits, which absolute positions cannot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativeState {
    /// Centre of mass `(m1 r1 + m2 r2)/(m1 + m2)`, m.
    pub com: Vector3<f64>,
    /// Separation vector `d = r1 - r2`, m (its length is the distance A1A2).
    pub separation_vector: Vector3<f64>,
    /// Velocity of the centre of mass, m/s.
    pub com_velocity: Vector3<f64>,
    /// Rate of the separation `d' = v1 - v2`, m/s.
    pub separation_velocity: Vector3<f64>,
}

impl RelativeState {
    /// The state stored in the flat layout `[R, d, V, d']`.
    pub fn from_flat(y: &FlatState) -> Self {
        Self {
            com: vec3_at(y, 0),
            separation_vector: vec3_at(y, 3),
            com_velocity: vec3_at(y, 6),
            separation_velocity: vec3_at(y, 9),
        }
    }

    /// This state in the flat layout `[R, d, V, d']`.
    pub fn to_flat(&self) -> FlatState {
        let mut y = [0.0; 12];
        put_vec3(&mut y, 0, &self.com);
        put_vec3(&mut y, 3, &self.separation_vector);
        put_vec3(&mut y, 6, &self.com_velocity);
        put_vec3(&mut y, 9, &self.separation_velocity);
        y
    }

    /// The relative state of positions and velocities of both points. The separation is
    /// `r1 - r2` as rounded from the absolute positions: build a [`RelativeState`] directly
    /// where the separation is known better than that.
    pub fn from_state(params: &Params, s: &State) -> Self {
        let total = params.total_mass();
        let mut com = (params.m1 * s.r1 + params.m2 * s.r2) / total;
        let mut com_velocity = (params.m1 * s.v1 + params.m2 * s.v2) / total;
        if !(com.iter().chain(com_velocity.iter()).all(|v| v.is_finite())) {
            // A mass times a position overflowed (masses near 1e308): the same weighted
            // means by the mass fractions, which cannot.
            let (fraction1, fraction2) = mass_fractions(params);
            com = fraction1 * s.r1 + fraction2 * s.r2;
            com_velocity = fraction1 * s.v1 + fraction2 * s.v2;
        }
        Self {
            com,
            separation_vector: s.r1 - s.r2,
            com_velocity,
            separation_velocity: s.v1 - s.v2,
        }
    }

    /// Positions and velocities of both points: `r1 = R + (m2/M) d`, `r2 = R - (m1/M) d`.
    pub fn to_state(&self, params: &Params) -> State {
        let (fraction1, fraction2) = mass_fractions(params);
        State {
            r1: self.com + fraction2 * self.separation_vector,
            r2: self.com - fraction1 * self.separation_vector,
            v1: self.com_velocity + fraction2 * self.separation_velocity,
            v2: self.com_velocity - fraction1 * self.separation_velocity,
        }
    }

    /// Energy (J) as in [`super::energy`], with the kinetic energy split into the centre of
    /// mass's `M|V|^2/2` and the relative motion's `m_red |d'|^2/2`, so that the relative
    /// motion's share is not lost against the orbit's.
    pub fn energy(&self, params: &Params) -> f64 {
        let p = params;
        let s = self.to_state(p);
        let kinetic = 0.5
            * (p.total_mass() * self.com_velocity.norm_squared()
                + p.reduced_mass() * self.separation_velocity.norm_squared());
        let satellite = Satellite::new(p);
        let points = [
            (p.m1, Vec3::from_vector(&s.r1)),
            (p.m2, Vec3::from_vector(&s.r2)),
        ];
        let gravity = satellite.gravity.potential_energy(&points);
        let extension = self.separation_vector.norm() - p.l;
        kinetic + gravity + satellite.link.potential_energy(extension)
    }

    /// Angular momentum about the planet's centre, `M R x V + m_red d x d'`, kg m^2/s.
    pub fn angular_momentum(&self, params: &Params) -> Vector3<f64> {
        params.total_mass() * self.com.cross(&self.com_velocity)
            + params.reduced_mass() * self.separation_vector.cross(&self.separation_velocity)
    }
}

/// `(m1/M, m2/M)`.
#[inline(always)]
fn mass_fractions(params: &Params) -> (f64, f64) {
    let total = params.total_mass();
    (params.m1 / total, params.m2 / total)
}

/// The difference `(a + d)/|a + d|^3 - a/|a|^3` (1/m^2) computed without cancellation when
/// `|d| << |a|` (Encke's method): with `q = (2 a.d + |d|^2)/|a|^2`, so that
/// `|a + d|^2 = |a|^2 (1 + q)`, it equals `(d - a q (3 + 3q + q^2)/(1 + (1 + q)^(3/2))) / |a + d|^3`.
/// The point-mass planet's [`crate::physics::Gravity::difference`] per unit `GM`.
pub fn tidal_difference(a: &Vector3<f64>, d: &Vector3<f64>) -> Vector3<f64> {
    encke(&Vec3::from_vector(a), &Vec3::from_vector(d))
        .0
        .to_vector()
}

/// The equations of motion in centre-of-mass and separation variables (inertial frame); state
/// `[R, d, V, d']` of [`RelativeState`].
///
/// `R'' = -GM r2/|r2|^3 - (m1/M) GM T` and `d'' = -GM T - F d / m_red`, where `T` is the
/// [`tidal_difference`] of the two points' gravity (`a = r2`) and `F` the spring and friction
/// coefficient of paper eq. (19). Every term of `d''` is computed from `d` itself, never from
/// the difference of two large positions, so the separation and its extension keep full
/// relative precision. The default formulation for simulations.
#[derive(Debug, Clone, PartialEq)]
pub struct Relative {
    params: Params,
    satellite: Satellite<f64>,
    forces: AddedForces,
}

impl Relative {
    /// The relative-motion model with these parameters.
    pub fn new(params: Params) -> Self {
        Self {
            params,
            satellite: Satellite::new(&params),
            forces: AddedForces::none(),
        }
    }

    /// This model with the forces `forces` added to its own.
    #[must_use]
    pub fn with_forces(mut self, forces: AddedForces) -> Self {
        self.forces = forces;
        self
    }
}

impl OdeSystem<12> for Relative {
    #[inline(always)]
    fn rhs(&self, t: f64, y: &[f64; 12], dydt: &mut [f64; 12]) {
        relative_rhs(&self.satellite, &self.forces, t, y, dydt);
    }

    #[inline]
    fn check_state(&self, _t: f64, y: &[f64; 12]) -> Result<(), String> {
        check_separation(&vec3_at(y, 3))
    }

    #[inline]
    fn check_step(
        &self,
        _t: f64,
        y: &[f64; 12],
        _t_new: f64,
        y_new: &[f64; 12],
    ) -> Result<(), String> {
        check_separation_step(&vec3_at(y, 3), &vec3_at(y_new, 3))
    }
}

impl Model for Relative {
    fn params(&self) -> &Params {
        &self.params
    }

    fn satellite(&self) -> &Satellite<f64> {
        &self.satellite
    }

    fn forces(&self) -> &AddedForces {
        &self.forces
    }

    fn jacobian(&self, t: f64, y: &FlatState) -> Matrix12 {
        let satellite = self.satellite.map(Dual::constant);
        dual_jacobian(y, |y, out| {
            relative_rhs(&satellite, &self.forces, Dual::constant(t), y, out)
        })
    }

    fn to_inertial(&self, _t: f64, y: &FlatState) -> State {
        RelativeState::from_flat(y).to_state(&self.params)
    }

    fn state_from_inertial(&self, _t: f64, s: &State) -> FlatState {
        RelativeState::from_state(&self.params, s).to_flat()
    }

    #[inline]
    fn radii(&self, _t: f64, y: &FlatState) -> (f64, f64) {
        // Positions only: the impact event asks for these on every step.
        let m = &self.satellite.masses;
        let com = vec3_at(y, 0);
        let d = vec3_at(y, 3);
        (
            (com + m.fraction2 * d).norm(),
            (com - m.fraction1 * d).norm(),
        )
    }

    #[inline]
    fn lowest_radius_squared(&self, _t: f64, y: &FlatState) -> f64 {
        let m = &self.satellite.masses;
        let com = vec3_at(y, 0);
        let d = vec3_at(y, 3);
        (com + m.fraction2 * d)
            .norm_squared()
            .min((com - m.fraction1 * d).norm_squared())
    }

    fn separation_vector(&self, _t: f64, y: &FlatState) -> Vector3<f64> {
        vec3_at(y, 3)
    }

    fn relative_state(&self, _t: f64, y: &FlatState) -> RelativeState {
        RelativeState::from_flat(y)
    }
}

/// Adds the added forces' accelerations of the centre of mass and of the separation to
/// `dydt`, at the relative state `[R, d, V, d']` with the mass fractions `m1/M`, `m2/M`
/// (inertial frame): out of the right-hand side's line, which stays lean without them.
#[cold]
#[inline(never)]
pub(crate) fn add_relative<S: ForceScalar>(
    [fraction1, fraction2]: [S; 2],
    forces: &AddedForces,
    t: S,
    [com, d, com_velocity, d_dot]: [Vec3<S>; 4],
    dydt: &mut [S; 12],
) {
    let (f1, f2) = (fraction1, fraction2);
    let points = Points {
        positions: [com + d.scale(f2), com - d.scale(f1)],
        velocities: [
            com_velocity + d_dot.scale(f2),
            com_velocity - d_dot.scale(f1),
        ],
        separation: d,
        separation_velocity: d_dot,
    };
    let [a1, a2] = forces.accelerations(t, &points);
    (Vec3::at(dydt, 6) + (a1.scale(f1) + a2.scale(f2))).put(dydt, 6);
    (Vec3::at(dydt, 9) + (a1 - a2)).put(dydt, 9);
}

/// The relative equations over any scalar: the derivative `dydt` of the state
/// `y = [R, d, V, d']` (inertial frame) of `satellite`.
#[inline(always)]
pub(crate) fn relative_rhs<S: ForceScalar>(
    satellite: &Satellite<S>,
    forces: &AddedForces,
    t: S,
    y: &[S; 12],
    dydt: &mut [S; 12],
) {
    let m = &satellite.masses;
    let gm = satellite.gravity.gm();
    let com = Vec3::at(y, 0);
    let d = Vec3::at(y, 3);
    let com_velocity = Vec3::at(y, 6);
    let d_dot = Vec3::at(y, 9);
    let r2 = com - d.scale(m.fraction1);
    let (pull2, difference) = satellite.gravity.pull_and_difference(&r2, &d);
    let coupling = separation_coupling(satellite, &d, &d_dot);
    let com_accel = (pull2 + difference.scale(m.fraction1)).scale(-gm);
    let d_accel = difference.scale(-gm) - d.scale(coupling * m.inv_reduced);
    com_velocity.put(dydt, 0);
    d_dot.put(dydt, 3);
    com_accel.put(dydt, 6);
    d_accel.put(dydt, 9);
    if !forces.is_empty() {
        let state = [
            Vec3::at(y, 0),
            Vec3::at(y, 3),
            Vec3::at(y, 6),
            Vec3::at(y, 9),
        ];
        add_relative([m.fraction1, m.fraction2], forces, t, state, dydt);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Double-double numbers (an unevaluated sum `hi + lo`, about 106 bits): enough to
    /// evaluate the tidal difference directly, cancellation and all, as an independent truth.
    #[derive(Clone, Copy, Debug)]
    struct Dd {
        hi: f64,
        lo: f64,
    }

    impl Dd {
        fn from(x: f64) -> Self {
            Dd { hi: x, lo: 0.0 }
        }
        fn two_sum(a: f64, b: f64) -> Self {
            let s = a + b;
            let bb = s - a;
            Dd {
                hi: s,
                lo: (a - (s - bb)) + (b - bb),
            }
        }
        fn normalize(hi: f64, lo: f64) -> Self {
            let s = hi + lo;
            Dd {
                hi: s,
                lo: lo - (s - hi),
            }
        }
        fn add(self, o: Dd) -> Dd {
            let s = Dd::two_sum(self.hi, o.hi);
            Dd::normalize(s.hi, s.lo + self.lo + o.lo)
        }
        fn neg(self) -> Dd {
            Dd {
                hi: -self.hi,
                lo: -self.lo,
            }
        }
        fn mul(self, o: Dd) -> Dd {
            let p = self.hi * o.hi;
            let err = self.hi.mul_add(o.hi, -p);
            Dd::normalize(p, err + self.hi * o.lo + self.lo * o.hi)
        }
        fn div(self, o: Dd) -> Dd {
            // One Newton correction of the double quotient.
            let q = self.hi / o.hi;
            let r = self.add(o.mul(Dd::from(q)).neg());
            Dd::from(q).add(Dd::from(r.hi / o.hi))
        }
        fn sqrt(self) -> Dd {
            let s = self.hi.sqrt();
            let r = self.add(Dd::from(s).mul(Dd::from(s)).neg());
            Dd::from(s).add(Dd::from(r.hi / (2.0 * s)))
        }
    }

    fn dd_gravity_difference(a: &Vector3<f64>, d: &Vector3<f64>) -> [f64; 3] {
        // r1 = a + d exactly in double-double, then r1/|r1|^3 - a/|a|^3 at ~1e-32.
        let r1: Vec<Dd> = (0..3).map(|i| Dd::two_sum(a[i], d[i])).collect();
        let av: Vec<Dd> = (0..3).map(|i| Dd::from(a[i])).collect();
        let cube_norm = |v: &[Dd]| {
            let n2 = v[0].mul(v[0]).add(v[1].mul(v[1])).add(v[2].mul(v[2]));
            n2.mul(n2.sqrt())
        };
        let (c1, ca) = (cube_norm(&r1), cube_norm(&av));
        let mut out = [0.0; 3];
        for i in 0..3 {
            out[i] = r1[i].div(c1).add(av[i].div(ca).neg()).hi;
        }
        out
    }

    #[test]
    fn tidal_difference_matches_a_double_double_evaluation_across_scales() {
        let a = Vector3::new(6.1e6, -3.2e6, 1.7e5);
        let directions = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.3, -0.8, 0.52),
            a.normalize(),
            Vector3::new(3.2, 6.1, 0.0).normalize(), // perpendicular to a in the plane
        ];
        let mut worst_encke = 0.0_f64;
        let mut worst_naive_at_1e_12 = 0.0_f64;
        for exponent in -12..=-1 {
            let scale = 10f64.powi(exponent) * a.norm();
            for u in &directions {
                let d = u * scale;
                let exact = Vector3::from(dd_gravity_difference(&a, &d));
                let encke = tidal_difference(&a, &d);
                let r1 = a + d;
                let naive = r1 / r1.norm().powi(3) - a / a.norm().powi(3);
                let error = (encke - exact).norm() / exact.norm();
                worst_encke = worst_encke.max(error);
                if exponent == -12 {
                    worst_naive_at_1e_12 =
                        worst_naive_at_1e_12.max((naive - exact).norm() / exact.norm());
                }
            }
        }
        // About twenty roundings, each of relative size 1.1e-16 (measured worst: 7e-16).
        assert!(worst_encke < 5e-15, "Encke relative error {worst_encke:e}");
        // The naive difference of two gravities loses ~12 digits at |d|/|a| = 1e-12.
        assert!(
            worst_naive_at_1e_12 > 1e-6,
            "naive relative error {worst_naive_at_1e_12:e}"
        );
    }

    #[test]
    fn relative_state_round_trips_and_keeps_the_separation() {
        let p = Params {
            m1: 3.0,
            m2: 7.0,
            ..Params::default()
        };
        let rel = RelativeState {
            com: Vector3::new(7.0e6, 10.0, -5.0),
            separation_vector: Vector3::new(2.000_000_000_123, 1e-9, 0.0),
            com_velocity: Vector3::new(0.0, 7546.05, 0.0),
            separation_velocity: Vector3::new(1e-7, 2e-3, 0.0),
        };
        let y = rel.to_flat();
        assert_eq!(RelativeState::from_flat(&y), rel);
        let s = rel.to_state(&p);
        let com = (p.m1 * s.r1 + p.m2 * s.r2) / p.total_mass();
        assert!((com - rel.com).norm() < 2e-9);
        // Through absolute positions the separation keeps only ~1e-9 m.
        assert!((s.separation_vector() - rel.separation_vector).norm() < 2e-9);
        // The model reads the separation straight from the state.
        assert_eq!(
            Relative::new(p).separation_vector(0.0, &y),
            rel.separation_vector
        );
    }
}
