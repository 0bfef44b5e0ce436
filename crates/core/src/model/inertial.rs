use nalgebra::Vector3;

use super::{Coefficients, Model, check_separation, check_separation_step, coupling_coefficient};
use crate::ode::OdeSystem;
use crate::params::Params;
use crate::state::{FlatState, State, put_vec3, vec3_at};

/// Paper eq. (4) in the inertial frame `Oxyz`; state `[r1, r2, v1, v2]` (m, m/s).
///
/// Positions are absolute: at 7000 km a double resolves about 1e-9 m of each, which bounds
/// how well the separation `r1 - r2` is known. [`super::Relative`] does not have that limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    params: Params,
    coefficients: Coefficients,
}

impl Inertial {
    /// The inertial-frame model with these parameters.
    pub fn new(params: Params) -> Self {
        Self {
            params,
            coefficients: Coefficients::new(&params),
        }
    }
}

impl OdeSystem<12> for Inertial {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; 12], dydt: &mut [f64; 12]) {
        let c = &self.coefficients;
        let r1 = vec3_at(y, 0);
        let r2 = vec3_at(y, 3);
        let v1 = vec3_at(y, 6);
        let v2 = vec3_at(y, 9);
        let d = r1 - r2;
        let coupling = coupling_coefficient(c, &d, &(v1 - v2));
        let a1 = -(c.gm / cube(r1.norm())) * r1 - (coupling * c.inv_m1) * d;
        let a2 = -(c.gm / cube(r2.norm())) * r2 + (coupling * c.inv_m2) * d;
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

impl Model for Inertial {
    fn params(&self) -> &Params {
        &self.params
    }

    fn to_inertial(&self, _t: f64, y: &FlatState) -> State {
        State::from_flat(y)
    }

    fn state_from_inertial(&self, _t: f64, s: &State) -> FlatState {
        s.to_flat()
    }

    fn radii(&self, _t: f64, y: &FlatState) -> (f64, f64) {
        (vec3_at(y, 0).norm(), vec3_at(y, 3).norm())
    }

    #[inline]
    fn lowest_radius_squared(&self, _t: f64, y: &FlatState) -> f64 {
        vec3_at(y, 0)
            .norm_squared()
            .min(vec3_at(y, 3).norm_squared())
    }

    fn separation_vector(&self, _t: f64, y: &FlatState) -> Vector3<f64> {
        vec3_at(y, 0) - vec3_at(y, 3)
    }
}

#[inline(always)]
pub(super) fn cube(x: f64) -> f64 {
    x * x * x
}
