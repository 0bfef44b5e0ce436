//! The three stationary motions of the satellite (docs/PHYSICS.md section 5): circular orbits
//! about `Oz` with the satellite's shape frozen, which are equilibria of the rotating-frame
//! equations (20) ([`crate::model::Rotating`]).
//!
//! - [`along_track`] (S1): both points on one circle, the spring unstressed;
//! - [`orbit_normal`] (S2): the points on either side of the orbit plane, the spring
//!   compressed; [`orbit_normal_with_radius`] fixes the centre of mass's orbit radius instead
//!   of the rate;
//! - [`radial`] (S3): both points on one radius, the spring stretched; every real root of the
//!   paper's quartic (14) with its classification in [`radial_roots`]; the least stiffness
//!   for which the family exists in [`radial_threshold`].
//!
//! Every equilibrium carries its separation vector and its spring's extension computed
//! directly (not as the difference of two absolute positions), so they keep full relative
//! precision; [`Equilibrium::relative_state`] passes them on to a simulation.
//!
//! # Example (the README's)
//! ```
//! use springsat::{Params, along_track, orbit_normal, radial, radial_roots, radial_threshold, stability};
//!
//! let p = Params::default();                       // the paper's example, k = 0.001 kg/s^2
//! let s3 = radial(&p, 7_000_002.0)?;               // S3: A1 at r1, the physical root
//! println!("r2 = {:.3} m, r1 - r2 = {:.3} m, extension {:e} m, w = {:e} rad/s",
//!          s3.r2(), s3.separation(), s3.extension(), s3.omega());
//! let t = radial_threshold(&p, 7_000_002.0)?;      // S3 exists only for k > t.k (p.k ignored)
//! for root in radial_roots(&p, 7_000_002.0)? {     // every real root of the quartic (14)
//!     println!("{:e} {:?}: {}", root.r2, root.class, root.reason);
//! }
//! let s1 = along_track(&p, 7.0e6)?;                // S1: both points on the circle r = 7000 km
//! let s2 = orbit_normal(&p, s3.omega())?;          // S2: any masses (Newton for m1 != m2)
//! for eq in [&s3, &s1, &s2] {
//!     let st = stability(&p, eq)?;                 // eigenvalues of the Jacobian of eq. (20)
//!     println!("{:?}: {:?}, growth rate {:e} 1/s", eq.kind(), st.verdict, st.growth_rate);
//! }
//! let start = s3.relative_state();                 // inertial R, d, V, d' at t = 0 for `simulate`
//! # Ok::<(), springsat::Error>(())
//! ```

mod along_track;
mod orbit_normal;
mod quartic;
mod radial;

pub use along_track::{along_track, along_track_with_omega};
pub use orbit_normal::{orbit_normal, orbit_normal_with_radius};
pub use quartic::{RadialRoot, RootClass, radial_quartic, radial_roots};
pub use radial::{RadialThreshold, radial, radial_threshold};

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::model::rotating::RotatingRelative;
use crate::model::{Reference, RelativeState, Rotating};
use crate::ode::OdeSystem;
use crate::params::Params;
use crate::physics::{Gravity, Link, Satellite, Vec3};
use crate::state::State;

/// Which of the three stationary motions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EquilibriumKind {
    /// S1: both points on one circular orbit, a fixed angle apart, the spring unstressed.
    AlongTrack,
    /// S2: the separation crosses the orbit plane (along `Oz` for equal masses), the spring
    /// compressed.
    OrbitNormal,
    /// S3: both points on one radius, `A1` outside, the spring stretched.
    Radial,
}

impl EquilibriumKind {
    /// Every family, in the order of the enum.
    pub const ALL: [Self; 3] = [Self::AlongTrack, Self::OrbitNormal, Self::Radial];

    /// The family's name, as in messages and in Python (the name of its function):
    /// `along_track`, `orbit_normal`, `radial`; [`str::parse`] reads it back.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::AlongTrack => "along_track",
            Self::OrbitNormal => "orbit_normal",
            Self::Radial => "radial",
        }
    }
}

impl std::str::FromStr for EquilibriumKind {
    type Err = crate::error::UnknownName;

    /// The family named by [`EquilibriumKind::as_str`].
    fn from_str(name: &str) -> std::result::Result<Self, Self::Err> {
        crate::error::parse_name(name, &Self::ALL, Self::as_str)
    }
}

/// A stationary motion: an equilibrium of the rotating-frame equations (20) for the frame
/// rate [`Equilibrium::omega`]. All positions are at `t = 0`, when the rotating and the
/// inertial frames coincide.
///
/// Only the family functions ([`along_track`], [`orbit_normal`], [`radial`], ...) and
/// [`Equilibrium::from_parts`] make one, so its numbers are finite and consistent: the
/// separation vector and the extension are computed directly (full relative precision), the
/// positions and the distances are each family's own (exact where the family fixes them, such
/// as `|r1| = |r2| = r` on the along-track circle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    kind: EquilibriumKind,
    omega: f64,
    /// Positions of `A1` and `A2` in the rotating frame, m.
    positions: [Vector3<f64>; 2],
    com: Vector3<f64>,
    separation_vector: Vector3<f64>,
    separation: f64,
    extension: f64,
    r1: f64,
    r2: f64,
}

/// The numbers of an [`Equilibrium`], for storing and reloading one
/// ([`Equilibrium::parts`], [`Equilibrium::from_parts`]); each field is the accessor of the
/// same name.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EquilibriumParts {
    /// [`Equilibrium::kind`].
    pub kind: EquilibriumKind,
    /// [`Equilibrium::omega`], rad/s.
    pub omega: f64,
    /// [`Equilibrium::state`], m (velocities zero).
    pub state: State,
    /// [`Equilibrium::com`], m.
    pub com: Vector3<f64>,
    /// [`Equilibrium::separation_vector`], m.
    pub separation_vector: Vector3<f64>,
    /// [`Equilibrium::separation`], m.
    pub separation: f64,
    /// [`Equilibrium::extension`], m.
    pub extension: f64,
    /// [`Equilibrium::r1`], m.
    pub r1: f64,
    /// [`Equilibrium::r2`], m.
    pub r2: f64,
}

/// How well an equilibrium satisfies the rotating-frame equations (20): each figure is a
/// largest acceleration residual divided by the acceleration scale it is compared with
/// (dimensionless). See [`Equilibrium::residuals`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Residuals {
    /// [`Rotating`]'s right-hand side at [`Equilibrium::state`]: largest `|a_i|` over the two
    /// points, divided by the largest term of the equation (gravity `GM/|r_i|^2`, the
    /// centrifugal `w^2 |r_i|`, the spring and friction force `|F d|/m_i`). The rounding of the
    /// absolute positions (about `1e-16 |r|`) bounds it by about `k 1e-16 |r| / (m_i GM/|r|^2)`.
    pub absolute: f64,
    /// The centre of mass's equation `(m1 a1 + m2 a2)/M = 0`, divided by `GM/|R|^2`.
    pub com: f64,
    /// The separation's equation `a1 - a2 = 0` evaluated from the separation and extension
    /// themselves (the gravity difference by [`Gravity::difference`], the spring from
    /// [`Equilibrium::extension`]), divided by the largest of its terms (`w^2 |d|`, the tidal
    /// term `GM |T|`, the spring `|F| |d| / m_red`).
    pub separation: f64,
}

impl Equilibrium {
    /// Which family.
    pub fn kind(&self) -> EquilibriumKind {
        self.kind
    }

    /// Orbital rate `w` about `Oz`, rad/s: the rate of the frame in which this is an
    /// equilibrium.
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// Positions of both points in the rotating frame (m) with zero velocities: the state in
    /// the frame turning at [`Equilibrium::omega`], not an inertial start (for that, see
    /// [`Equilibrium::inertial_state`] or, keeping the separation's digits,
    /// [`Equilibrium::relative_state`]). The absolute positions round the separation to
    /// about `1e-16 |r|`; see [`Equilibrium::separation_vector`].
    pub fn state(&self) -> State {
        State {
            r1: self.positions[0],
            r2: self.positions[1],
            v1: Vector3::zeros(),
            v2: Vector3::zeros(),
        }
    }

    /// Centre of mass `(m1 r1 + m2 r2)/(m1 + m2)` in the rotating frame, m.
    pub fn com(&self) -> Vector3<f64> {
        self.com
    }

    /// Separation `d = r1 - r2` in the rotating frame, m, computed directly (full precision).
    pub fn separation_vector(&self) -> Vector3<f64> {
        self.separation_vector
    }

    /// Separation `|r1 - r2|`, m (exactly `l` on the along-track circle).
    pub fn separation(&self) -> f64 {
        self.separation
    }

    /// Extension of the spring `|r1 - r2| - l`, m, computed directly (full relative
    /// precision): positive when stretched, negative when compressed, zero when unstressed.
    pub fn extension(&self) -> f64 {
        self.extension
    }

    /// Distance of `A1` from the planet's centre, m.
    pub fn r1(&self) -> f64 {
        self.r1
    }

    /// Distance of `A2` from the planet's centre, m.
    pub fn r2(&self) -> f64 {
        self.r2
    }

    /// The stationary motion as the reference of the deviation formulation
    /// ([`crate::simulate::Formulation::Deviation`]): its rate, centre of mass, separation
    /// vector and extension, marked as a stationary motion ([`Reference::is_stationary`]).
    pub fn reference(&self) -> Reference {
        Reference::of_stationary_motion(
            self.omega,
            self.com,
            self.separation_vector,
            self.extension,
        )
    }

    /// The numbers of this equilibrium, for storing it ([`Equilibrium::from_parts`]).
    pub fn parts(&self) -> EquilibriumParts {
        EquilibriumParts {
            kind: self.kind,
            omega: self.omega,
            state: self.state(),
            com: self.com,
            separation_vector: self.separation_vector,
            separation: self.separation,
            extension: self.extension,
            r1: self.r1,
            r2: self.r2,
        }
    }

    /// The equilibrium of these numbers (as [`Equilibrium::parts`] gives them), for reloading
    /// a stored one. They are taken as they are, not checked against any parameters
    /// ([`crate::stability::stability`] checks its equilibrium's residuals).
    ///
    /// Errors: `NoEquilibrium` for numbers no family function returns: a number that is not
    /// finite (or whose square is not), velocities that are not zero, a rate or a separation
    /// that is not positive, a point or the centre of mass at the planet's centre.
    pub fn from_parts(parts: &EquilibriumParts) -> Result<Self> {
        let p = parts;
        if [p.state.v1, p.state.v2]
            .iter()
            .any(|v| *v != Vector3::zeros())
        {
            return Err(no_equilibrium(
                p.kind,
                "the velocities of its state must be zero (rotating frame)".into(),
            ));
        }
        finite_equilibrium(
            p.kind,
            Ok(Self {
                kind: p.kind,
                omega: p.omega,
                positions: [p.state.r1, p.state.r2],
                com: p.com,
                separation_vector: p.separation_vector,
                separation: p.separation,
                extension: p.extension,
                r1: p.r1,
                r2: p.r2,
            }),
        )
    }

    /// Assembles an equilibrium from its centre of mass `com` (m), separation `d` (m) with
    /// the spring's `extension` (m), and rate `omega` (rad/s).
    fn assemble(
        params: &Params,
        kind: EquilibriumKind,
        omega: f64,
        com: Vector3<f64>,
        d: Vector3<f64>,
        extension: f64,
    ) -> Self {
        let total = params.total_mass();
        let r1 = com + (params.m2 / total) * d;
        let r2 = com - (params.m1 / total) * d;
        Self {
            kind,
            omega,
            positions: [r1, r2],
            com,
            separation_vector: d,
            separation: d.norm(),
            extension,
            r1: r1.norm(),
            r2: r2.norm(),
        }
    }

    /// The stationary motion as an inertial-frame relative state at `t = 0`: centre of mass
    /// `R` (m), separation `d` (m, taken from [`Equilibrium::separation_vector`], so its digits
    /// are kept), `V = w x R` and `d' = w x d` (m/s) with `w = omega z^`.
    pub fn relative_state(&self) -> RelativeState {
        let w = Vector3::new(0.0, 0.0, self.omega);
        RelativeState {
            com: self.com,
            separation_vector: self.separation_vector,
            com_velocity: w.cross(&self.com),
            separation_velocity: w.cross(&self.separation_vector),
        }
    }

    /// The stationary motion as an inertial state at `t = 0`, when the frames coincide: the
    /// positions of [`Equilibrium::state`] (m) with the velocities `v_i = w x r_i` (m/s),
    /// `w = omega z^`: the state to start an absolute (inertial-frame) simulation on it. The
    /// absolute positions round the separation to about `1e-16 |r|`;
    /// [`Equilibrium::relative_state`] keeps its digits.
    pub fn inertial_state(&self) -> State {
        let w = Vector3::new(0.0, 0.0, self.omega);
        let [r1, r2] = self.positions;
        State {
            r1,
            r2,
            v1: w.cross(&r1),
            v2: w.cross(&r2),
        }
    }

    /// The rotating-frame model [`Rotating`] in which this is an equilibrium.
    pub fn rotating_model(&self, params: &Params) -> Rotating {
        Rotating::new(*params, self.omega)
    }

    /// How well this equilibrium satisfies eq. (20) for `params` (which must be the
    /// parameters it was computed with); see [`Residuals`].
    pub fn residuals(&self, params: &Params) -> Residuals {
        let p = params;
        let w2 = self.omega * self.omega;
        // Absolute positions through the model's own right-hand side.
        let state = self.state();
        let y = state.to_flat();
        let mut f = [0.0; 12];
        Rotating::new(*p, self.omega).rhs(0.0, &y, &mut f);
        let satellite = Satellite::new(p);
        let (gravity, link) = (&satellite.gravity, &satellite.link);
        let d_abs = state.separation_vector();
        let rho_abs = d_abs.norm();
        let spring_abs = link
            .coefficient(rho_abs - p.l, rho_abs, rho_abs * rho_abs, 0.0)
            .abs()
            * rho_abs;
        let mut absolute: f64 = 0.0;
        for (i, (r, m)) in [(state.r1, p.m1), (state.r2, p.m2)].into_iter().enumerate() {
            let a = Vector3::new(f[6 + 3 * i], f[7 + 3 * i], f[8 + 3 * i]).norm();
            let scale = gravity
                .acceleration(&Vec3::from_vector(&r))
                .norm()
                .max(w2 * r.norm())
                .max(spring_abs / m);
            absolute = absolute.max(a / scale);
        }
        // Centre of mass and separation from the full-precision quantities, at rest in the
        // rotating frame.
        let (com, d) = (
            Vec3::from_vector(&self.com),
            Vec3::from_vector(&self.separation_vector),
        );
        let rest = Vec3::zero();
        let at = RotatingRelative::at(
            &satellite,
            self.omega,
            &com,
            &rest,
            &d,
            &rest,
            &d,
            &rest,
            self.extension,
        );
        let com_scale = gravity.acceleration(&com).norm();
        let separation = at.separation + at.link;
        let sep_scale = (w2 * self.separation)
            .max(at.tidal.norm())
            .max(at.link.norm());
        let (com, separation) = (at.com.norm() / com_scale, separation.norm() / sep_scale);
        Residuals {
            absolute,
            com,
            separation,
        }
    }
}

/// `InvalidParameter` for a bad argument of one of the family functions.
fn invalid(name: &'static str, value: f64, rule: &'static str) -> Error {
    Error::InvalidParameter { name, value, rule }
}

fn no_equilibrium(kind: EquilibriumKind, reason: String) -> Error {
    Error::NoEquilibrium {
        family: kind.as_str(),
        reason,
    }
}

/// The one check of every equilibrium a family function returns: a non-finite number in it
/// (inputs at the edge of the doubles' range, a radius of 1e29 m, GM of 1e307, can overflow
/// in the formulas), or a stationary motion that is not one because a quantity underflowed
/// (an orbital rate of zero for a radius of 1e308 m, a separation of zero for a stiffness of
/// 5e-324), is `NoEquilibrium` saying which, never a NaN, an infinity or a degenerate result.
fn finite_equilibrium(kind: EquilibriumKind, result: Result<Equilibrium>) -> Result<Equilibrium> {
    let eq = result?;
    let squares = [
        eq.positions[0].norm_squared(),
        eq.positions[1].norm_squared(),
        eq.com.norm_squared(),
        eq.separation_vector.norm_squared(),
    ];
    let finite = eq
        .positions
        .iter()
        .flat_map(|v| v.iter())
        .all(|v| v.is_finite())
        && squares.iter().all(|v| v.is_finite())
        && [eq.omega, eq.separation, eq.extension, eq.r1, eq.r2]
            .iter()
            .all(|v| v.is_finite())
        && eq
            .com
            .iter()
            .chain(eq.separation_vector.iter())
            .all(|v| v.is_finite());
    let reason = if !finite {
        "the computation overflowed the range of doubles for these inputs".to_string()
    } else if eq.omega <= 0.0 {
        format!(
            "the orbital rate underflowed to {:?} rad/s: the orbit is too wide for doubles to \
             hold its rate",
            eq.omega
        )
    } else if eq.separation <= 0.0 || eq.separation_vector.norm_squared() == 0.0 {
        format!(
            "the separation underflowed to zero (extension {:?} m): the spring cannot hold the \
             points apart at a representable distance",
            eq.extension
        )
    } else if !(eq.r1 > 0.0 && eq.r2 > 0.0) || eq.com.norm_squared() == 0.0 {
        "a point or the centre of mass is at the planet's centre".to_string()
    } else {
        return Ok(eq);
    };
    Err(Error::NoEquilibrium {
        family: kind.as_str(),
        reason,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overflowing_inputs_are_errors_not_nans() {
        let huge_orbit = radial_threshold(&Params::default(), 6e29);
        assert!(huge_orbit.is_err() || huge_orbit.as_ref().is_ok_and(|t| t.k.is_finite()));
        let huge_gm = Params {
            gm: 4.5e307,
            ..Params::default()
        };
        let result = orbit_normal(&huge_gm, 1.0);
        assert!(
            result.is_err()
                || result
                    .as_ref()
                    .is_ok_and(|e| e.state().to_flat().iter().all(|v| v.is_finite()))
        );
    }
}
