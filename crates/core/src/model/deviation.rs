use nalgebra::Vector3;

use super::relative::{centre_of_mass_scales, tidal_difference_and_base};
use super::{Coefficients, RelativeState, check_separation_step};
use crate::equilibria::Equilibrium;
use crate::ode::{OdeSystem, Tolerance};
use crate::params::Params;
use crate::state::{FlatState, State, put_vec3, vec3_at};

/// The centre of mass and the separation's deviation from a reference motion: the separation
/// `d = d_ref(t) + delta`, where `d_ref` has length `l + x0` and turns rigidly about `Oz` at
/// `omega` (for example a radial stationary motion). State `[R, delta, V, delta']`, inertial
/// frame.
///
/// Why: in [`super::Relative`] every stage of a step rounds `d` to an ulp of `|d|`, and a
/// stiff spring turns that rounding into a force error `k ulp(|d|) / m_red` that kicks its
/// oscillation on every step. Here the state holds only the deviation, which starts at zero
/// on the reference, and the spring's extension is computed from it as
/// `x = x0 + (2 d_ref . delta + |delta|^2) / (|d| + l + x0)` without ever passing through a
/// rounded `|d|`. Measured from the radial stationary motion over 10 orbits (Dop853, rtol
/// 1e-13, [`Deviation::tolerances`]): the separation within 1 to 3 ulps for k = 1e-2 to 1e4,
/// against 113 to 2388 ulps for `Relative`; the extension within a few ulps of `|d|`
/// (absolute), which is 4e-13 of it at k = 1e-2 and 3e-8 at k = 1e4. Costs a sine and a cosine
/// per evaluation more than `Relative`. Not yet offered by [`crate::simulate()`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deviation {
    params: Params,
    coefficients: Coefficients,
    omega: f64,
    /// The reference's direction at `t = 0` (unit vector).
    direction: Vector3<f64>,
    /// The reference's extension `x0` (m): its length is `l + x0`.
    extension: f64,
}

impl Deviation {
    /// The model whose reference separation points along `direction` at `t = 0`, has the
    /// extension `extension` (m, so its length is `l + extension`) and turns about `Oz` at
    /// `omega` (rad/s).
    pub fn new(params: Params, omega: f64, direction: Vector3<f64>, extension: f64) -> Self {
        Self {
            params,
            coefficients: Coefficients::new(&params),
            omega,
            direction: direction.normalize(),
            extension,
        }
    }

    /// The model whose reference is the stationary motion `eq` (its separation, full-precision
    /// extension and rate): started at `eq`, the deviation is exactly zero.
    pub fn around(params: Params, eq: &Equilibrium) -> Self {
        Self::new(params, eq.omega, eq.separation_vector, eq.extension)
    }

    /// The state `[R, 0, V, 0]` of the stationary motion `eq` at `t = 0` for this model.
    pub fn start_at(&self, eq: &Equilibrium) -> FlatState {
        let relative = eq.relative_state();
        let mut y = [0.0; 12];
        put_vec3(&mut y, 0, &relative.com);
        put_vec3(&mut y, 6, &relative.com_velocity);
        y
    }

    /// The reference separation (m) and its rate (m/s) at time `t` (s).
    pub fn reference(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (sin, cos) = (self.omega * t).sin_cos();
        let u = self.direction;
        let turned = Vector3::new(cos * u.x - sin * u.y, sin * u.x + cos * u.y, u.z);
        let d_ref = (self.params.l + self.extension) * turned;
        let rate = Vector3::new(-self.omega * d_ref.y, self.omega * d_ref.x, 0.0);
        (d_ref, rate)
    }

    /// The spring's extension `|d| - l` (m) at time `t` (s), to its own relative precision.
    pub fn extension(&self, t: f64, y: &FlatState) -> f64 {
        let (d_ref, _) = self.reference(t);
        let delta = vec3_at(y, 3);
        self.extension_of(&d_ref, &delta)
    }

    #[inline]
    fn extension_of(&self, d_ref: &Vector3<f64>, delta: &Vector3<f64>) -> f64 {
        let length = self.params.l + self.extension;
        let rho = (d_ref + delta).norm();
        self.extension + (2.0 * d_ref.dot(delta) + delta.norm_squared()) / (rho + length)
    }
}

impl OdeSystem<12> for Deviation {
    fn rhs(&self, t: f64, y: &[f64; 12], dydt: &mut [f64; 12]) {
        let c = &self.coefficients;
        let com = vec3_at(y, 0);
        let delta = vec3_at(y, 3);
        let com_velocity = vec3_at(y, 6);
        let delta_dot = vec3_at(y, 9);
        let (d_ref, d_ref_dot) = self.reference(t);
        let d = d_ref + delta;
        let d_dot = d_ref_dot + delta_dot;
        let rho2 = d.norm_squared();
        let rho = rho2.sqrt();
        let x = self.extension_of(&d_ref, &delta);
        let coupling = (c.k * x * rho + c.mu * d_dot.dot(&d)) / rho2;
        let r2 = com - c.f1 * d;
        let (tidal, inv_r2_cubed) = tidal_difference_and_base(&r2, &d);
        let com_accel = -c.gm * (inv_r2_cubed * r2 + c.f1 * tidal);
        let d_accel = -c.gm * tidal - (coupling * c.inv_reduced) * d;
        // d_ref'' = -omega^2 (d_ref.x, d_ref.y, 0): the reference's own acceleration.
        let w2 = self.omega * self.omega;
        let delta_accel = d_accel + Vector3::new(w2 * d_ref.x, w2 * d_ref.y, 0.0);
        put_vec3(dydt, 0, &com_velocity);
        put_vec3(dydt, 3, &delta_dot);
        put_vec3(dydt, 6, &com_accel);
        put_vec3(dydt, 9, &delta_accel);
    }

    fn check_step(
        &self,
        t: f64,
        y: &[f64; 12],
        t_new: f64,
        y_new: &[f64; 12],
    ) -> Result<(), String> {
        let separation = |t: f64, y: &[f64; 12]| self.reference(t).0 + vec3_at(y, 3);
        check_separation_step(&separation(t, y), &separation(t_new, y_new))
    }
}

impl Deviation {
    /// The physical parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Centre of mass and separation (inertial frame) at time `t` (s); the separation is
    /// rounded to an ulp of its length here, use [`Deviation::extension`] for the extension.
    pub fn relative_state(&self, t: f64, y: &FlatState) -> RelativeState {
        let (d_ref, d_ref_dot) = self.reference(t);
        RelativeState {
            com: vec3_at(y, 0),
            separation: d_ref + vec3_at(y, 3),
            com_velocity: vec3_at(y, 6),
            separation_velocity: d_ref_dot + vec3_at(y, 9),
        }
    }

    /// The model's state at time `t` (s) for the inertial state `s`.
    pub fn state_from_inertial(&self, t: f64, s: &State) -> FlatState {
        let relative = RelativeState::from_state(&self.params, s);
        let (d_ref, d_ref_dot) = self.reference(t);
        RelativeState {
            separation: relative.separation - d_ref,
            separation_velocity: relative.separation_velocity - d_ref_dot,
            ..relative
        }
        .to_flat()
    }

    /// Absolute tolerances for relative tolerance `rtol`: `rtol` times the orbit's radius and
    /// speed for the centre of mass, and for the deviation a 64th of an ulp of the reference's
    /// length (times the fastest internal rate for its rate). The deviation has no scale of
    /// its own (it is zero on the reference); controlling it below the separation's rounding
    /// is what keeps the separation to a few ulps (measured: with a whole ulp instead of a
    /// 64th, up to 19 ulps over 10 orbits at k = 1e6).
    pub fn tolerances(&self, rtol: f64, y: &FlatState) -> Tolerance<12> {
        let (orbit, speed, internal_rate) = centre_of_mass_scales(&self.params, y);
        let size = self.params.l + self.extension.abs();
        let deviation = f64::EPSILON * size / 64.0;
        Tolerance::PerComponent(std::array::from_fn(|i| {
            [
                rtol * orbit,
                deviation,
                rtol * speed,
                deviation * internal_rate,
            ][i / 3]
        }))
    }
}
