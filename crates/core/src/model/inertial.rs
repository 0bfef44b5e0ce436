use nalgebra::Vector3;

use super::{Model, check_separation, check_separation_step, dual_jacobian, separation_coupling};
use crate::ode::OdeSystem;
use crate::params::Params;
use crate::physics::force::ForceScalar;
use crate::physics::{AddedForces, Dual, Gravity, Points, Real, Satellite, Vec3};
use crate::state::{FlatState, Matrix12, State, vec3_at};

/// Paper eq. (4) in the inertial frame `Oxyz`; state `[r1, r2, v1, v2]` (m, m/s).
///
/// Positions are absolute: at 7000 km a double resolves about 1e-9 m of each, which bounds
/// how well the separation `r1 - r2` is known. [`super::Relative`] does not have that limit.
#[derive(Debug, Clone, PartialEq)]
pub struct Inertial {
    params: Params,
    satellite: Satellite<f64>,
    forces: AddedForces,
}

impl Inertial {
    /// The inertial-frame model with these parameters.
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

impl OdeSystem<12> for Inertial {
    #[inline(always)]
    fn rhs(&self, t: f64, y: &[f64; 12], dydt: &mut [f64; 12]) {
        inertial_rhs(&self.satellite, &self.forces, t, y, dydt);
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

    fn satellite(&self) -> &Satellite<f64> {
        &self.satellite
    }

    fn forces(&self) -> &AddedForces {
        &self.forces
    }

    fn jacobian(&self, t: f64, y: &FlatState) -> Matrix12 {
        let satellite = self.satellite.map(Dual::constant);
        dual_jacobian(y, |y, out| {
            inertial_rhs(&satellite, &self.forces, Dual::constant(t), y, out)
        })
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

/// Adds the added forces' accelerations of `A1` and `A2` to `dydt` at the state `y`
/// (inertial frame): out of the right-hand side's line, which stays lean without them.
#[cold]
#[inline(never)]
fn add_inertial<S: ForceScalar>(forces: &AddedForces, t: S, y: &[S; 12], dydt: &mut [S; 12]) {
    let (r1, r2) = (Vec3::at(y, 0), Vec3::at(y, 3));
    let (v1, v2) = (Vec3::at(y, 6), Vec3::at(y, 9));
    let points = Points {
        positions: [r1, r2],
        velocities: [v1, v2],
        separation: r1 - r2,
        separation_velocity: v1 - v2,
    };
    let [added1, added2] = forces.accelerations(t, &points);
    (Vec3::at(dydt, 6) + added1).put(dydt, 6);
    (Vec3::at(dydt, 9) + added2).put(dydt, 9);
}

/// Paper eq. (4) over any scalar: the derivative `dydt` of the state `y = [r1, r2, v1, v2]`
/// (inertial frame) of `satellite`.
#[inline(always)]
pub(crate) fn inertial_rhs<S: ForceScalar>(
    satellite: &Satellite<S>,
    forces: &AddedForces,
    t: S,
    y: &[S; 12],
    dydt: &mut [S; 12],
) {
    let (m, gravity) = (&satellite.masses, &satellite.gravity);
    let r1 = Vec3::at(y, 0);
    let r2 = Vec3::at(y, 3);
    let v1 = Vec3::at(y, 6);
    let v2 = Vec3::at(y, 9);
    let d = r1 - r2;
    let coupling = separation_coupling(satellite, &d, &(v1 - v2));
    let a1 = gravity.acceleration(&r1) - d.scale(coupling * m.inv_m1);
    let a2 = gravity.acceleration(&r2) + d.scale(coupling * m.inv_m2);
    v1.put(dydt, 0);
    v2.put(dydt, 3);
    a1.put(dydt, 6);
    a2.put(dydt, 9);
    if !forces.is_empty() {
        add_inertial(forces, t, y, dydt);
    }
}
