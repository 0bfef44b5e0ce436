//! The physics of the satellite, written once: the planet's gravity ([`gravity`]), the link
//! between the points ([`link`]), and the points' masses, composed in [`Satellite`]; each
//! generic over the scalar ([`scalar::Real`]: `f64`, SIMD [`scalar::Lanes`], [`scalar::Dual`]
//! numbers), so that every formulation's right-hand side, its lanes and its Jacobian are one
//! source instantiated three ways.
//!
//! A formulation ([`crate::model`]) maps its state to the points' positions and velocities,
//! computes the separation's extension as precisely as its variables allow, and adds its
//! frame's terms; everything physical it asks of this layer. What an analysis or a method
//! may assume (no velocity-dependent force, a conservative system, a field's symmetry) is
//! asked of the parts too ([`Satellite::capabilities`]), never read off a parameter.
//!
//! Nothing here is fixed at two points: gravity acts on each point, the link on a pair of
//! points, and the state size of a formulation is `6` times its number of points.

pub mod force;
pub mod gravity;
pub mod link;
pub mod scalar;
pub mod vector;

pub use force::{AddedForces, Force, ForceCapabilities, Points};
pub use gravity::{Central, Gravity, Symmetry};
pub use link::{Link, Spring};
pub use scalar::{Dual, Lanes, Real};
pub use vector::Vec3;

use crate::params::Params;

/// The number of mass points of the satellite.
pub const POINTS: usize = 2;

/// The dimension of a formulation's state: a position and a velocity for each point.
pub const STATE_DIM: usize = 6 * POINTS;

/// How messages name the link's damper.
const FRICTION: &str = "friction (mu > 0)";

/// The masses of the two points and what the formulations derive from them once (so that
/// no right-hand side divides by a mass), over the scalar `S`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Masses<S> {
    /// `m1`, `m2`, kg.
    pub m1: S,
    /// See [`Masses::m1`].
    pub m2: S,
    /// `1/m1`, `1/m2`, 1/kg.
    pub inv_m1: S,
    /// See [`Masses::inv_m1`].
    pub inv_m2: S,
    /// The mass fractions `m1/M` and `m2/M` (`M = m1 + m2`).
    pub fraction1: S,
    /// See [`Masses::fraction1`].
    pub fraction2: S,
    /// `1/m_red` with `m_red = m1 m2/M`, 1/kg.
    pub inv_reduced: S,
}

/// Everything physical about the two-point satellite, over the scalar `S`: the masses, the
/// planet's gravity and the link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Satellite<S> {
    /// The points' masses.
    pub masses: Masses<S>,
    /// The planet's gravity.
    pub gravity: Central<S>,
    /// The link between the points.
    pub link: Spring<S>,
}

/// What the forces of a [`Satellite`] allow, asked by the methods and the analyses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct Capabilities {
    /// The force whose acceleration depends on the velocities, if one does (named as in
    /// messages, e.g. "friction (mu > 0)"): the second-order methods (RKN12, Störmer) do not
    /// apply.
    pub velocity_dependent: Option<&'static str>,
    /// The force that does not derive from a potential, if one does not: the energy (the
    /// Jacobi integral in a rotating frame) is then not conserved.
    pub non_conservative: Option<&'static str>,
    /// The force that rules out stationary motions, if one does: one that is not autonomous
    /// in axes turning about `Oz`, or whose non-conservative part does not vanish when the
    /// points are at rest in those axes. Without one, the stationary motions, their
    /// stability and the maps apply.
    pub rules_out_stationary_motions: Option<&'static str>,
    /// The gravity field's symmetry: which components of the angular momentum are conserved.
    pub symmetry: Symmetry,
}

impl Satellite<f64> {
    /// The satellite of `params` (assumed valid: [`Params::validate`]).
    pub fn new(params: &Params) -> Self {
        let total = params.total_mass();
        Self {
            masses: Masses {
                m1: params.m1,
                m2: params.m2,
                inv_m1: 1.0 / params.m1,
                inv_m2: 1.0 / params.m2,
                fraction1: params.m1 / total,
                fraction2: params.m2 / total,
                inv_reduced: 1.0 / params.reduced_mass(),
            },
            gravity: Central::new(params.gm),
            link: Spring {
                k: params.k,
                l: params.l,
                mu: params.mu,
            },
        }
    }

    /// What the forces allow.
    pub fn capabilities(&self) -> Capabilities {
        let damper = (!self.link.is_conservative()).then_some(FRICTION);
        Capabilities {
            velocity_dependent: self.link.depends_on_velocity().then_some(FRICTION),
            non_conservative: damper,
            // The axial damper's force vanishes with the relative velocity, as at rest in the
            // rotating axes; the central field is autonomous in them.
            rules_out_stationary_motions: None,
            symmetry: self.gravity.symmetry(),
        }
    }
}

impl<S: Real> Satellite<S> {
    /// Every number mapped by `f` (to lanes, or to dual numbers with zero derivatives).
    pub fn map<T: Real>(&self, f: impl Fn(S) -> T) -> Satellite<T> {
        let m = &self.masses;
        Satellite {
            masses: Masses {
                m1: f(m.m1),
                m2: f(m.m2),
                inv_m1: f(m.inv_m1),
                inv_m2: f(m.inv_m2),
                fraction1: f(m.fraction1),
                fraction2: f(m.fraction2),
                inv_reduced: f(m.inv_reduced),
            },
            gravity: Central::new(f(self.gravity.gm)),
            link: Spring {
                k: f(self.link.k),
                l: f(self.link.l),
                mu: f(self.link.mu),
            },
        }
    }
}

impl<const L: usize> Satellite<Lanes<L>> {
    /// Lane `lane` set to `satellite`'s numbers.
    pub fn set_lane(&mut self, lane: usize, satellite: &Satellite<f64>) {
        let (m, s) = (&mut self.masses, &satellite.masses);
        for (to, from) in [
            (&mut m.m1, s.m1),
            (&mut m.m2, s.m2),
            (&mut m.inv_m1, s.inv_m1),
            (&mut m.inv_m2, s.inv_m2),
            (&mut m.fraction1, s.fraction1),
            (&mut m.fraction2, s.fraction2),
            (&mut m.inv_reduced, s.inv_reduced),
            (&mut self.gravity.gm, satellite.gravity.gm),
            (&mut self.link.k, satellite.link.k),
            (&mut self.link.l, satellite.link.l),
            (&mut self.link.mu, satellite.link.mu),
        ] {
            to.0[lane] = from;
        }
    }
}
