use nalgebra::Vector3;

use super::reference::Reference;
use super::{Model, RelativeState, check_separation_step, dual_jacobian};
use crate::error::Error;
use crate::model::relative::add_relative;
use crate::ode::OdeSystem;
use crate::params::Params;
use crate::physics::force::ForceScalar;
use crate::physics::{AddedForces, Dual, Gravity, Link, Real, Satellite, Vec3};
use crate::state::{FlatState, Matrix12, State, vec3_at};

/// The satellite as its deviation from a [`Reference`], a motion that turns rigidly about
/// `Oz` at `omega` (usually a stationary motion's): centre of mass
/// `R = R_ref(t) + Delta` and separation `d = d_ref(t) + delta`, where `R_ref` and `d_ref`
/// are fixed vectors at `t = 0` turned by `omega t`. State `[Delta, delta, Delta', delta']`
/// (m, m/s), inertial frame. Started on the reference, the state is exactly zero.
///
/// Why: [`super::Relative`] rounds the centre of mass to an ulp of the orbit's radius
/// (about 1e-9 m) and the separation to an ulp of `|d|` at every stage, and its error
/// control lets the centre of mass err by `rtol |R|`; a soft spring answers a radial
/// error of the centre of mass with a change of its tidal stretch, a stiff one answers
/// the separation's rounding with a spring force `k ulp(|d|)`. Here both deviations are
/// controlled to their own precision, the gravity differences are taken from the
/// reference by Encke's formula (the centre of mass's from `R_ref`, the separation's from
/// `r2`), the reference's own centripetal acceleration cancels analytically except for the
/// small constant `omega^2 - GM/|R_ref|^3`, and the spring's extension is computed from the
/// deviation, `x = x0 + (2 d_ref . delta + |delta|^2) / (|d| + l + x0)`, never from a rounded
/// `|d|`. Costs a sine, a cosine and a second Encke term per evaluation more than
/// `Relative`.
#[derive(Debug, Clone, PartialEq)]
pub struct Deviation {
    params: Params,
    satellite: Satellite<f64>,
    forces: AddedForces,
    reference: Reference,
    /// `GM / |R_ref|^3`, 1/s^2.
    com_gravity: f64,
    /// `omega^2 - GM/|R_ref|^3`, 1/s^2: what is left of the reference centre of mass's
    /// gravity after its centripetal acceleration (zero for a point mass on a circle; for
    /// the satellite the tidal forces make the difference).
    centripetal_excess: f64,
}

impl Deviation {
    /// The model of `params` whose reference is `reference`: started on it (its
    /// [`Reference::state_at`] at `t = 0`), the deviation is exactly zero.
    ///
    /// For a stationary motion's reference ([`Reference::is_stationary`], as
    /// [`crate::equilibria::Equilibrium::reference`] gives it), `omega^2 - GM/|R_ref|^3` is
    /// taken from the motion's own balance, the Encke terms of the centre of mass's equation at
    /// the reference, which are small and carry no rounding: computed directly from the rate
    /// (rounded to an ulp) and the radius it would carry the rounding of both terms (about
    /// `eps GM/|R|^3`), a spurious constant force on the centre of mass that drifts it along
    /// the track by 3e-7 m over 10 orbits. The two values differ by a few `eps GM/|R|^3`
    /// (tested), so this changes the physics by no more than the rounding of the gravity
    /// itself. Any other reference takes the direct difference: the deviation is then an
    /// exact change of variables whatever the reference.
    ///
    /// Errors: `InvalidSetting` naming `reference` when its extension is not
    /// `|separation_vector| - l` of `params` to 4 ulps of `|d|`, or when a stationary
    /// motion's centre of mass is not in balance with the gravity of `params` (the balanced
    /// difference is not within 16 `eps GM/|R|^3` of the direct one): the reference then
    /// belongs to another planet or other masses. The spring and the friction do not enter
    /// the centre of mass's balance: a stationary motion's reference serves for any `k` and
    /// `mu` (with `l` fixed by the extension).
    pub fn new(params: Params, reference: &Reference) -> crate::error::Result<Self> {
        let com = reference.com();
        let separation = reference.separation_vector();
        let length = separation.norm();
        if (length - (params.l + reference.extension())).abs() > 4.0 * f64::EPSILON * length {
            return Err(Error::InvalidSetting {
                name: "reference",
                rule: format!(
                    "its extension {:?} m is not |separation_vector| - l = {:?} m of these \
                     parameters (l = {:?} m) to 4 ulps of |d|: the reference belongs to other \
                     parameters",
                    reference.extension(),
                    length - params.l,
                    params.l
                ),
            });
        }
        let satellite = Satellite::new(&params);
        let gravity = &satellite.gravity;
        let (_, com_gravity) = gravity.axial_rates(&Vec3::from_vector(&com));
        let omega = reference.omega();
        let direct = omega * omega - com_gravity;
        let mut model = Self {
            params,
            satellite,
            forces: AddedForces::none(),
            reference: *reference,
            com_gravity,
            centripetal_excess: direct,
        };
        let in_plane2 = com.x * com.x + com.y * com.y;
        // On the axis `Oz` the difference multiplies zero: the direct one serves.
        if reference.is_stationary() && in_plane2 > 0.0 {
            let m = &satellite.masses;
            let s = -m.fraction1 * separation;
            let (com_v, s_v) = (Vec3::from_vector(&com), Vec3::from_vector(&s));
            let tidal = gravity.difference(&(com_v + s_v), &Vec3::from_vector(&separation));
            let r2_excess = gravity.difference(&com_v, &s_v);
            let pull = (r2_excess + tidal.scale(m.fraction1)).scale(gravity.gm());
            let balanced = (pull.x() * com.x + pull.y() * com.y) / in_plane2;
            let limit = 16.0 * f64::EPSILON * com_gravity;
            let gap = (balanced - direct).abs();
            // A gap that is not a number (an overflow) fits no better than a large one.
            if gap.is_nan() || gap > limit {
                return Err(Error::InvalidSetting {
                    name: "reference",
                    rule: format!(
                        "is a stationary motion's, but its centre of mass is not in balance \
                         with the gravity of these parameters (GM, masses): the balance leaves \
                         omega^2 - GM/|R|^3 = {balanced:e} 1/s^2 against {direct:e} 1/s^2 from \
                         its rate and radius (allowed: 16 eps GM/|R|^3 = {:e} 1/s^2); use the \
                         stationary motion of these parameters, or Reference::new for a \
                         reference that is not one",
                        limit
                    ),
                });
            }
            model.centripetal_excess = balanced;
        }
        Ok(model)
    }

    /// This model with the forces `forces` added to its own.
    #[must_use]
    pub fn with_forces(mut self, forces: AddedForces) -> Self {
        self.forces = forces;
        self
    }

    /// The reference motion.
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// `omega^2 - GM/|R_ref|^3` (1/s^2) as the model uses it: the reference centre of mass's
    /// centripetal acceleration less its gravity, per metre of its distance from `Oz`.
    pub fn centripetal_excess(&self) -> f64 {
        self.centripetal_excess
    }

    /// `omega^2 - GM/|R_ref|^3` (1/s^2) computed directly from the rate and the radius.
    pub fn direct_centripetal_excess(&self) -> f64 {
        let omega = self.reference.omega();
        omega * omega - self.com_gravity
    }

    /// The state of the reference motion itself at `t = 0`: all zeros.
    pub fn start_at_reference(&self) -> FlatState {
        [0.0; 12]
    }

    /// The spring's extension `|d| - l` (m) at time `t` (s), to its own relative precision.
    pub fn extension(&self, t: f64, y: &FlatState) -> f64 {
        let d_ref = self.reference.state_at(t).separation_vector;
        let delta = vec3_at(y, 3);
        self.extension_of(&d_ref, &delta)
    }

    #[inline]
    fn extension_of(&self, d_ref: &Vector3<f64>, delta: &Vector3<f64>) -> f64 {
        extension_from_reference(
            self.reference.extension(),
            self.params.l,
            &Vec3::from_vector(d_ref),
            &Vec3::from_vector(delta),
        )
    }

    /// Centre of mass and separation (inertial frame) at time `t` (s): the reference plus the
    /// deviation, so the centre of mass is rounded to an ulp of the orbit and the separation to
    /// an ulp of `|d|` here; use [`Deviation::extension`] for the extension.
    pub fn relative_state(&self, t: f64, y: &FlatState) -> RelativeState {
        let reference = self.reference.state_at(t);
        RelativeState {
            com: reference.com + vec3_at(y, 0),
            separation_vector: reference.separation_vector + vec3_at(y, 3),
            com_velocity: reference.com_velocity + vec3_at(y, 6),
            separation_velocity: reference.separation_velocity + vec3_at(y, 9),
        }
    }

    /// The model's state at time `t` (s) for the centre of mass and separation `s`.
    pub fn state_from_relative(&self, t: f64, s: &RelativeState) -> FlatState {
        let reference = self.reference.state_at(t);
        RelativeState {
            com: s.com - reference.com,
            separation_vector: s.separation_vector - reference.separation_vector,
            com_velocity: s.com_velocity - reference.com_velocity,
            separation_velocity: s.separation_velocity - reference.separation_velocity,
        }
        .to_flat()
    }
}

impl Deviation {
    /// The model's constants over the scalar `S` (lanes or dual numbers).
    pub(crate) fn terms<S: Real>(&self, f: impl Fn(f64) -> S + Copy) -> DeviationTerms<S> {
        DeviationTerms {
            satellite: self.satellite.map(f),
            com_gravity: f(self.com_gravity),
            centripetal_excess: f(self.centripetal_excess),
            omega: f(self.reference.omega()),
            extension: f(self.reference.extension()),
        }
    }
}

impl OdeSystem<12> for Deviation {
    #[inline(always)]
    fn rhs(&self, t: f64, y: &[f64; 12], dydt: &mut [f64; 12]) {
        let reference = ReferenceAt::of(&self.reference, t);
        deviation_rhs(&self.terms(|x| x), &self.forces, t, &reference, y, dydt);
    }

    fn check_step(
        &self,
        t: f64,
        y: &[f64; 12],
        t_new: f64,
        y_new: &[f64; 12],
    ) -> Result<(), String> {
        let separation =
            |t: f64, y: &[f64; 12]| self.reference.state_at(t).separation_vector + vec3_at(y, 3);
        check_separation_step(&separation(t, y), &separation(t_new, y_new))
    }
}

impl Model for Deviation {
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
        let terms = self.terms(Dual::constant);
        let reference = ReferenceAt::of(&self.reference, t).map(Dual::constant);
        dual_jacobian(y, |y, out| {
            deviation_rhs(&terms, &self.forces, Dual::constant(t), &reference, y, out)
        })
    }

    fn to_inertial(&self, t: f64, y: &FlatState) -> State {
        self.relative_state(t, y).to_state(&self.params)
    }

    fn state_from_inertial(&self, t: f64, s: &State) -> FlatState {
        self.state_from_relative(t, &RelativeState::from_state(&self.params, s))
    }

    fn radii(&self, t: f64, y: &FlatState) -> (f64, f64) {
        let s = self.relative_state(t, y);
        let m = &self.satellite.masses;
        (
            (s.com + m.fraction2 * s.separation_vector).norm(),
            (s.com - m.fraction1 * s.separation_vector).norm(),
        )
    }

    fn separation_vector(&self, t: f64, y: &FlatState) -> Vector3<f64> {
        self.reference.state_at(t).separation_vector + vec3_at(y, 3)
    }

    fn relative_state(&self, t: f64, y: &FlatState) -> RelativeState {
        Deviation::relative_state(self, t, y)
    }

    fn extension(&self, t: f64, y: &FlatState) -> f64 {
        Deviation::extension(self, t, y)
    }
}

/// What the deviation's right-hand side needs besides the satellite, over the scalar `S`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DeviationTerms<S> {
    pub(crate) satellite: Satellite<S>,
    /// `GM/|R_ref|^3`, 1/s^2.
    pub(crate) com_gravity: S,
    /// [`Deviation::centripetal_excess`], 1/s^2.
    pub(crate) centripetal_excess: S,
    /// The reference's rate, rad/s.
    pub(crate) omega: S,
    /// The reference's extension, m.
    pub(crate) extension: S,
}

/// The reference's centre of mass, separation and the separation's rate at one time (m,
/// m/s, inertial frame), over the scalar `S`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ReferenceAt<S> {
    pub(crate) com: Vec3<S>,
    pub(crate) com_velocity: Vec3<S>,
    pub(crate) separation: Vec3<S>,
    pub(crate) separation_velocity: Vec3<S>,
}

impl<S: Real> ReferenceAt<S> {
    /// Every number mapped by `f`.
    pub(crate) fn map<T: Real>(&self, f: impl Fn(S) -> T + Copy) -> ReferenceAt<T> {
        ReferenceAt {
            com: self.com.map(f),
            com_velocity: self.com_velocity.map(f),
            separation: self.separation.map(f),
            separation_velocity: self.separation_velocity.map(f),
        }
    }
}

impl ReferenceAt<f64> {
    /// `reference` at time `t` (s).
    #[inline(always)]
    pub(crate) fn of(reference: &Reference, t: f64) -> Self {
        let at = reference.state_at(t);
        Self {
            com: Vec3::from_vector(&at.com),
            com_velocity: Vec3::from_vector(&at.com_velocity),
            separation: Vec3::from_vector(&at.separation_vector),
            separation_velocity: Vec3::from_vector(&at.separation_velocity),
        }
    }
}

/// The deviation's equations over any scalar: the derivative `dydt` of the state
/// `y = [Delta, delta, Delta', delta']` with the reference at `reference`.
#[inline(always)]
pub(crate) fn deviation_rhs<S: ForceScalar>(
    terms: &DeviationTerms<S>,
    forces: &AddedForces,
    t: S,
    reference: &ReferenceAt<S>,
    y: &[S; 12],
    dydt: &mut [S; 12],
) {
    let satellite = &terms.satellite;
    let (m, gravity, link) = (&satellite.masses, &satellite.gravity, &satellite.link);
    let gm = gravity.gm();
    let com_deviation = Vec3::at(y, 0);
    let delta = Vec3::at(y, 3);
    let d_ref = reference.separation;
    let d = d_ref + delta;
    let d_dot = reference.separation_velocity + Vec3::at(y, 9);
    let rho2 = d.norm_squared();
    let rho = rho2.sqrt();
    let x = extension_from_reference(terms.extension, link.natural_length(), &d_ref, &delta);
    let coupling = link.coefficient(x, rho, rho2, d_dot.dot(&d));
    // r2 = R - (m1/M) d = R_ref + s, with s small: its gravity is R_ref's plus an Encke term.
    let s = com_deviation - d.scale(m.fraction1);
    let r_ref = reference.com;
    let r2 = r_ref + s;
    let tidal = gravity.difference(&r2, &d);
    let r2_excess = gravity.difference(&r_ref, &s);
    // -GM R_ref/|R_ref|^3 + omega^2 (x, y, 0): the reference's gravity less its own
    // centripetal acceleration, with the large parts cancelled analytically.
    let reference_residual = Vec3::new(
        terms.centripetal_excess * r_ref.x(),
        terms.centripetal_excess * r_ref.y(),
        -terms.com_gravity * r_ref.z(),
    );
    let com_accel = reference_residual - (r2_excess + tidal.scale(m.fraction1)).scale(gm);
    let d_accel = tidal.scale(-gm) - d.scale(coupling * m.inv_reduced);
    let w2 = terms.omega * terms.omega;
    let delta_accel = d_accel + Vec3::new(w2 * d_ref.x(), w2 * d_ref.y(), S::constant(0.0));
    dydt[0..3].copy_from_slice(&y[6..9]);
    dydt[3..6].copy_from_slice(&y[9..12]);
    com_accel.put(dydt, 6);
    delta_accel.put(dydt, 9);
    if !forces.is_empty() {
        let state = [
            reference.com + Vec3::at(y, 0),
            reference.separation + Vec3::at(y, 3),
            reference.com_velocity + Vec3::at(y, 6),
            reference.separation_velocity + Vec3::at(y, 9),
        ];
        add_relative([m.fraction1, m.fraction2], forces, t, state, dydt);
    }
}

/// The extension `|d_ref + delta| - l` (m) from the reference's own `extension` (m), without
/// cancellation: `x0 + (2 d_ref . delta + |delta|^2) / (|d| + l + x0)`.
#[inline(always)]
pub(crate) fn extension_from_reference<S: Real>(
    extension: S,
    natural_length: S,
    d_ref: &Vec3<S>,
    delta: &Vec3<S>,
) -> S {
    let length = natural_length + extension;
    let rho = (*d_ref + *delta).norm();
    extension + (d_ref.dot(delta) * 2.0 + delta.norm_squared()) / (rho + length)
}
