use nalgebra::Vector3;

use super::inertial::cube;
use super::{Coefficients, Model, check_separation, check_separation_step, coupling_coefficient};
use crate::frames;
use crate::ode::OdeSystem;
use crate::params::Params;
use crate::state::{FlatState, State, put_vec3, vec3_at};

/// Paper eq. (20): the motion in axes `O x~ y~ z` turning about `Oz` at the constant rate
/// `omega` (rad/s); state `[r1, r2, v1, v2]` in those axes (m, m/s). The frames coincide at
/// `t = 0` (paper eq. 15).
///
/// The coupling term is `(-1)^i F/m_i` for point `i` (the paper prints `F/m1` for both; see
/// `docs/PHYSICS.md` section 6). The stationary motions are equilibria of this system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotating {
    params: Params,
    coefficients: Coefficients,
    /// Rotation rate of the frame about `Oz`, rad/s.
    pub omega: f64,
}

impl Rotating {
    /// The rotating-frame model with these parameters and rate `omega` (rad/s).
    pub fn new(params: Params, omega: f64) -> Self {
        Self {
            params,
            coefficients: Coefficients::new(&params),
            omega,
        }
    }

    /// Acceleration of one point in the rotating frame, without the coupling term.
    #[inline(always)]
    fn frame_and_gravity(&self, r: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        let w = self.omega;
        let gravity = -(self.coefficients.gm / cube(r.norm())) * r;
        Vector3::new(
            2.0 * w * v.y + w * w * r.x + gravity.x,
            -2.0 * w * v.x + w * w * r.y + gravity.y,
            gravity.z,
        )
    }
}

impl OdeSystem<12> for Rotating {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; 12], dydt: &mut [f64; 12]) {
        let c = &self.coefficients;
        let r1 = vec3_at(y, 0);
        let r2 = vec3_at(y, 3);
        let v1 = vec3_at(y, 6);
        let v2 = vec3_at(y, 9);
        let d = r1 - r2;
        let coupling = coupling_coefficient(c, &d, &(v1 - v2));
        let a1 = self.frame_and_gravity(&r1, &v1) - (coupling * c.inv_m1) * d;
        let a2 = self.frame_and_gravity(&r2, &v2) + (coupling * c.inv_m2) * d;
        put_vec3(dydt, 0, &v1);
        put_vec3(dydt, 3, &v2);
        put_vec3(dydt, 6, &a1);
        put_vec3(dydt, 9, &a2);
    }

    #[inline]
    fn check_state(&self, _t: f64, y: &[f64; 12]) -> Result<(), String> {
        check_separation(&(vec3_at(y, 0) - vec3_at(y, 3)))
    }

    #[inline]
    fn check_step(
        &self,
        _t: f64,
        y: &[f64; 12],
        _t_new: f64,
        y_new: &[f64; 12],
    ) -> Result<(), String> {
        check_separation_step(
            &(vec3_at(y, 0) - vec3_at(y, 3)),
            &(vec3_at(y_new, 0) - vec3_at(y_new, 3)),
        )
    }
}

impl Model for Rotating {
    fn params(&self) -> &Params {
        &self.params
    }

    fn to_inertial(&self, t: f64, y: &FlatState) -> State {
        frames::rotating_to_inertial(&State::from_flat(y), self.omega, t)
    }

    fn state_from_inertial(&self, t: f64, s: &State) -> FlatState {
        frames::inertial_to_rotating(s, self.omega, t).to_flat()
    }

    fn radii(&self, _t: f64, y: &FlatState) -> (f64, f64) {
        (vec3_at(y, 0).norm(), vec3_at(y, 3).norm())
    }

    fn separation_vector(&self, _t: f64, y: &FlatState) -> Vector3<f64> {
        vec3_at(y, 0) - vec3_at(y, 3)
    }
}
