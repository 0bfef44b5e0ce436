use nalgebra::Vector3;

use super::{Model, check_separation, check_separation_step, dual_jacobian, separation_coupling};
use crate::frames;
use crate::ode::OdeSystem;
use crate::params::Params;
use crate::physics::force::ForceScalar;
use crate::physics::{AddedForces, Dual, Gravity, Link, Points, Real, Satellite, Vec3};
use crate::state::{FlatState, Matrix12, State, vec3_at};

/// Paper eq. (20): the motion in axes `O x~ y~ z` turning about `Oz` at the constant rate
/// `omega` (rad/s); state `[r1, r2, v1, v2]` in those axes (m, m/s). The frames coincide at
/// `t = 0` (paper eq. 15).
///
/// The coupling term is `(-1)^i F/m_i` for point `i` (the paper prints `F/m1` for both; see
/// `docs/PHYSICS.md` section 6). The stationary motions are equilibria of this system.
#[derive(Debug, Clone, PartialEq)]
pub struct Rotating {
    params: Params,
    satellite: Satellite<f64>,
    forces: AddedForces,
    /// Rotation rate of the frame about `Oz`, rad/s.
    pub omega: f64,
}

impl Rotating {
    /// The rotating-frame model with these parameters and rate `omega` (rad/s).
    pub fn new(params: Params, omega: f64) -> Self {
        Self {
            params,
            satellite: Satellite::new(&params),
            forces: AddedForces::none(),
            omega,
        }
    }

    /// This model with the forces `forces` added to its own.
    #[must_use]
    pub fn with_forces(mut self, forces: AddedForces) -> Self {
        self.forces = forces;
        self
    }
}

impl OdeSystem<12> for Rotating {
    #[inline(always)]
    fn rhs(&self, t: f64, y: &[f64; 12], dydt: &mut [f64; 12]) {
        rotating_rhs(&self.satellite, &self.forces, self.omega, t, y, dydt);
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

    fn satellite(&self) -> &Satellite<f64> {
        &self.satellite
    }

    fn forces(&self) -> &AddedForces {
        &self.forces
    }

    fn jacobian(&self, t: f64, y: &FlatState) -> Matrix12 {
        let satellite = self.satellite.map(Dual::constant);
        let omega = Dual::constant(self.omega);
        dual_jacobian(y, |y, out| {
            rotating_rhs(&satellite, &self.forces, omega, t, y, out)
        })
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

/// The frame's terms and gravity on a point at `r` moving at `v` in axes turning at `w`
/// about `Oz`: `2 w (v_y, -v_x, 0) + w^2 (x, y, 0) + g(r)`.
#[inline(always)]
fn frame_and_gravity<S: Real>(satellite: &Satellite<S>, w: S, r: &Vec3<S>, v: &Vec3<S>) -> Vec3<S> {
    let gravity = satellite.gravity.acceleration(r);
    let (coriolis, centrifugal) = (w * 2.0, w * w);
    Vec3::new(
        coriolis * v.y() + centrifugal * r.x() + gravity.x(),
        (w * -2.0) * v.x() + centrifugal * r.y() + gravity.y(),
        gravity.z(),
    )
}

/// Adds the added forces' accelerations of `A1` and `A2` (frame components) to `dydt` at
/// the state `y = [r1, r2, v1, v2]` in axes turning at `omega`: out of the right-hand
/// side's line, which stays lean without them.
#[cold]
#[inline(never)]
fn add_rotating<S: ForceScalar>(
    forces: &AddedForces,
    omega: S,
    t: impl TimeOf<S>,
    y: &[S; 12],
    dydt: &mut [S; 12],
) {
    let (r1, r2) = (&Vec3::at(y, 0), &Vec3::at(y, 3));
    let (v1, v2) = (&Vec3::at(y, 6), &Vec3::at(y, 9));
    // The added forces act in the inertial frame: the points turned there at `t`, the
    // accelerations turned back.
    let (cos, sin) = t.turn(omega);
    let to_inertial =
        |v: &Vec3<S>| Vec3::new(cos * v.x() - sin * v.y(), sin * v.x() + cos * v.y(), v.z());
    let to_rotating =
        |v: &Vec3<S>| Vec3::new(cos * v.x() + sin * v.y(), cos * v.y() - sin * v.x(), v.z());
    let z = Vec3::new(S::constant(0.0), S::constant(0.0), S::constant(1.0));
    let inertial_velocity = |r: &Vec3<S>, v: &Vec3<S>| to_inertial(&(*v + z.cross(r).scale(omega)));
    let (w1, w2) = (inertial_velocity(r1, v1), inertial_velocity(r2, v2));
    let points = Points {
        positions: [to_inertial(r1), to_inertial(r2)],
        velocities: [w1, w2],
        separation: to_inertial(&(*r1 - *r2)),
        separation_velocity: w1 - w2,
    };
    let [added1, added2] = forces.accelerations(t.time(), &points);
    (Vec3::at(dydt, 6) + to_rotating(&added1)).put(dydt, 6);
    (Vec3::at(dydt, 9) + to_rotating(&added2)).put(dydt, 9);
}

/// Paper eq. (20) over any scalar: the derivative `dydt` of the state `y = [r1, r2, v1, v2]`
/// in axes turning at `omega` (rad/s) about `Oz`, of `satellite`.
#[inline(always)]
pub(crate) fn rotating_rhs<S: ForceScalar>(
    satellite: &Satellite<S>,
    forces: &AddedForces,
    omega: S,
    t: impl TimeOf<S>,
    y: &[S; 12],
    dydt: &mut [S; 12],
) {
    let m = &satellite.masses;
    let r1 = Vec3::at(y, 0);
    let r2 = Vec3::at(y, 3);
    let v1 = Vec3::at(y, 6);
    let v2 = Vec3::at(y, 9);
    let d = r1 - r2;
    let coupling = separation_coupling(satellite, &d, &(v1 - v2));
    let a1 = frame_and_gravity(satellite, omega, &r1, &v1) - d.scale(coupling * m.inv_m1);
    let a2 = frame_and_gravity(satellite, omega, &r2, &v2) + d.scale(coupling * m.inv_m2);
    v1.put(dydt, 0);
    v2.put(dydt, 3);
    a1.put(dydt, 6);
    a2.put(dydt, 9);
    if !forces.is_empty() {
        add_rotating(forces, omega, t, y, dydt);
    }
}

/// The accelerations of the centre of mass and of the separation in axes turning at `w`
/// (rad/s) about `Oz`, over any scalar, for the motion in centre-of-mass and separation
/// variables ([`RotatingRelative::at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RotatingRelative<S> {
    /// The centre of mass's acceleration, m/s^2 (frame components).
    pub(crate) com: Vec3<S>,
    /// The separation's acceleration from the frame's terms and the tidal gravity, m/s^2
    /// (frame components).
    pub(crate) separation: Vec3<S>,
    /// The separation's acceleration from the link, m/s^2, in the components the link's
    /// separation was given in.
    pub(crate) link: Vec3<S>,
    /// The tidal gravity's part of [`RotatingRelative::separation`], m/s^2.
    pub(crate) tidal: Vec3<S>,
}

/// The frame's terms `2 w (v_y, -v_x, 0) + w^2 (x, y, 0)` on a point at `r` moving at `v`
/// in axes turning at `w` about `Oz`.
#[inline(always)]
fn frame_terms<S: Real>(w: S, r: &Vec3<S>, v: &Vec3<S>) -> Vec3<S> {
    let (coriolis, centrifugal) = (w * 2.0, w * w);
    Vec3::new(
        coriolis * v.y() + centrifugal * r.x(),
        (w * -2.0) * v.x() + centrifugal * r.y(),
        S::constant(0.0),
    )
}

impl<S: Real> RotatingRelative<S> {
    /// The equations (20) in centre-of-mass and separation variables: the centre of mass
    /// `com` moving at `com_velocity` and the separation `d` moving at `d_dot` (frame
    /// components, m and m/s), with the link's force computed from the separation `d_link`
    /// and its rate `d_link_dot` in any orthonormal components (its own axes, so that a stiff
    /// link's stiffness sits in one entry of a linearisation) and the extension `extension`
    /// (m) passed in, computed without cancellation by the caller.
    #[allow(clippy::too_many_arguments)] // the motion's variables, each in its own frame
    #[inline(always)]
    pub(crate) fn at(
        satellite: &Satellite<S>,
        w: S,
        com: &Vec3<S>,
        com_velocity: &Vec3<S>,
        d: &Vec3<S>,
        d_dot: &Vec3<S>,
        d_link: &Vec3<S>,
        d_link_dot: &Vec3<S>,
        extension: S,
    ) -> Self {
        let (m, gravity, link) = (&satellite.masses, &satellite.gravity, &satellite.link);
        let gm = gravity.gm();
        let r2 = *com - d.scale(m.fraction1);
        let (pull2, difference) = gravity.pull_and_difference(&r2, d);
        let com_accel =
            frame_terms(w, com, com_velocity) + (pull2 + difference.scale(m.fraction1)).scale(-gm);
        let rho2 = d_link.norm_squared();
        let rho = rho2.sqrt();
        let coupling = link.coefficient(extension, rho, rho2, d_link_dot.dot(d_link));
        let tidal = difference.scale(-gm);
        Self {
            com: com_accel,
            separation: frame_terms(w, d, d_dot) + tidal,
            link: -d_link.scale(coupling * m.inv_reduced),
            tidal,
        }
    }
}

/// The time of a rotating formulation's evaluation, for the added forces that act in the
/// inertial frame: the turn `(cos w t, sin w t)` of the frame, computed on `f64` per run (the
/// scalar operations have no sine), and the time itself as the scalar.
pub(crate) trait TimeOf<S> {
    /// `(cos w t, sin w t)`.
    fn turn(&self, omega: S) -> (S, S);
    /// The time, s.
    fn time(&self) -> S;
}

impl TimeOf<f64> for f64 {
    #[inline(always)]
    fn turn(&self, omega: f64) -> (f64, f64) {
        let (sin, cos) = (omega * self).sin_cos();
        (cos, sin)
    }

    #[inline(always)]
    fn time(&self) -> f64 {
        *self
    }
}

impl TimeOf<Dual<f64, 12>> for f64 {
    #[inline(always)]
    fn turn(&self, omega: Dual<f64, 12>) -> (Dual<f64, 12>, Dual<f64, 12>) {
        let (sin, cos) = (omega.re * self).sin_cos();
        (Dual::constant(cos), Dual::constant(sin))
    }

    #[inline(always)]
    fn time(&self) -> Dual<f64, 12> {
        Dual::constant(*self)
    }
}

impl<const L: usize> TimeOf<crate::physics::Lanes<L>> for &[f64; L] {
    #[inline(always)]
    fn turn(
        &self,
        omega: crate::physics::Lanes<L>,
    ) -> (crate::physics::Lanes<L>, crate::physics::Lanes<L>) {
        let mut cos = [0.0; L];
        let mut sin = [0.0; L];
        for l in 0..L {
            let (s, c) = (omega.0[l] * self[l]).sin_cos();
            cos[l] = c;
            sin[l] = s;
        }
        (crate::physics::Lanes(cos), crate::physics::Lanes(sin))
    }

    #[inline(always)]
    fn time(&self) -> crate::physics::Lanes<L> {
        crate::physics::Lanes(**self)
    }
}
