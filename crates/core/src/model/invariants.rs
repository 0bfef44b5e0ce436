use nalgebra::Vector3;

use crate::params::Params;
use crate::physics::{Gravity, Link, Satellite, Vec3};
use crate::state::State;

/// Total energy `E = m1|v1|^2/2 + m2|v2|^2/2 - GM m1/|r1| - GM m2/|r2| + k (rho - l)^2/2` of an
/// inertial state, J. Conserved for `mu = 0`; `dE/dt = -`[`dissipation_rate`] otherwise.
pub fn energy(params: &Params, s: &State) -> f64 {
    let p = params;
    let satellite = Satellite::new(p);
    let kinetic = 0.5 * (p.m1 * s.v1.norm_squared() + p.m2 * s.v2.norm_squared());
    let points = [
        (p.m1, Vec3::from_vector(&s.r1)),
        (p.m2, Vec3::from_vector(&s.r2)),
    ];
    let gravity = satellite.gravity.potential_energy(&points);
    let extension = s.separation_vector().norm() - p.l;
    kinetic + gravity + satellite.link.potential_energy(extension)
}

/// Angular momentum `L = m1 r1 x v1 + m2 r2 x v2` of an inertial state about the planet's
/// centre, kg m^2/s. Conserved for every `mu`.
pub fn angular_momentum(params: &Params, s: &State) -> Vector3<f64> {
    params.m1 * s.r1.cross(&s.v1) + params.m2 * s.r2.cross(&s.v2)
}

/// Jacobi integral `C = E - omega L_z` of an inertial state for the frame rotating at `omega`
/// (rad/s), J. Conserved for `mu = 0`.
pub fn jacobi_integral(params: &Params, s: &State, omega: f64) -> f64 {
    energy(params, s) - omega * angular_momentum(params, s).z
}

/// Power dissipated by the friction, `mu (e . d')^2`, W (J/s), where `e` is the unit vector
/// along `d = r1 - r2`: the rate at which [`energy`] falls. Zero at zero separation, where the
/// direction is undefined and the model is singular.
pub fn dissipation_rate(params: &Params, s: &State) -> f64 {
    let d = s.separation_vector();
    let rho2 = d.norm_squared();
    if rho2 == 0.0 {
        return 0.0;
    }
    let projection = d.dot(&s.relative_velocity());
    Satellite::new(params).link.dissipation(projection, rho2)
}
