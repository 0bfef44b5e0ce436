//! Forces a Rust user adds to the satellite's (a thrust, a simple drag): the public [`Force`]
//! trait, written once over the scalar like the built-in forces, so that a simulation in any
//! formulation, its events, dense output, ensembles, lanes and Jacobians all run it.
//!
//! ```
//! use springsat::physics::{Force, ForceCapabilities, Points, Real, Vec3};
//! use springsat::{Initial, Params, SimulationOptions, radial, simulate};
//!
//! /// A constant push on A2 along +x, m/s^2.
//! struct Push(f64);
//!
//! impl Force for Push {
//!     fn name(&self) -> &str {
//!         "push"
//!     }
//!
//!     fn accelerations<S: Real>(&self, _t: S, _points: &Points<S>) -> [Vec3<S>; 2] {
//!         let zero = Vec3::zero();
//!         [zero, Vec3::new(S::constant(self.0), S::constant(0.0), S::constant(0.0))]
//!     }
//!
//!     fn capabilities(&self) -> ForceCapabilities {
//!         ForceCapabilities { velocity_dependent: false, ..ForceCapabilities::default() }
//!     }
//! }
//!
//! let p = Params { k: 0.07, ..Params::default() };
//! let eq = radial(&p, 7_000_002.0)?;
//! let options = SimulationOptions::default().with_force(Push(1e-7));
//! let run = simulate(&p, &Initial::Relative(eq.relative_state()), (0.0, 600.0), &options)?;
//! assert!(run.success());
//! # Ok::<(), springsat::Error>(())
//! ```

use std::fmt;
use std::sync::Arc;

use super::scalar::{Dual, Lanes, Real};
use super::vector::Vec3;

/// The satellite's two points as an added force sees them, over the scalar `S`: positions
/// (m) and velocities (m/s) in the inertial frame, and the separation `r1 - r2` with its
/// rate at the precision of the formulation integrated (full relative precision in the
/// relative and deviation formulations, where `positions[0] - positions[1]` would be rounded
/// to the positions' precision).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Points<S> {
    /// `r1`, `r2`, m.
    pub positions: [Vec3<S>; 2],
    /// `v1`, `v2`, m/s.
    pub velocities: [Vec3<S>; 2],
    /// `d = r1 - r2`, m.
    pub separation: Vec3<S>,
    /// `d' = v1 - v2`, m/s.
    pub separation_velocity: Vec3<S>,
}

/// What an added force allows; the default is the most restrictive (a force that depends on
/// the velocities, does not conserve energy and rules out stationary motions).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ForceCapabilities {
    /// Its accelerations depend on the velocities (RKN12 and Störmer do not apply).
    pub velocity_dependent: bool,
    /// It derives from a potential.
    pub conservative: bool,
}

impl Default for ForceCapabilities {
    fn default() -> Self {
        Self {
            velocity_dependent: true,
            conservative: false,
        }
    }
}

/// A force on the satellite's points that a Rust user adds to the model's own.
///
/// [`Force::accelerations`] is written once over the scalar [`Real`]: springsat evaluates it
/// on `f64` for a run, on [`Dual`] numbers for a Jacobian, and lane by lane (on `f64`) for
/// runs in SIMD lanes, so a run in lanes stays the bits of the run alone. Add it to a
/// simulation with [`crate::SimulationOptions::with_force`].
pub trait Force: Send + Sync + 'static {
    /// The force's name, as messages give it.
    fn name(&self) -> &str;

    /// The accelerations (m/s^2, inertial frame) the force gives `A1` and `A2` at time `t`
    /// (s) when the points are at `points`.
    fn accelerations<S: Real>(&self, t: S, points: &Points<S>) -> [Vec3<S>; 2];

    /// What the force allows ([`ForceCapabilities::default`]: the most restrictive).
    fn capabilities(&self) -> ForceCapabilities {
        ForceCapabilities::default()
    }
}

/// A [`Force`] behind a pointer, evaluated on each scalar springsat uses.
pub(crate) trait ErasedForce: Send + Sync {
    fn name(&self) -> &str;
    fn on_f64(&self, t: f64, points: &Points<f64>) -> [Vec3<f64>; 2];
    fn on_dual(&self, t: Dual<f64, 12>, points: &Points<Dual<f64, 12>>)
    -> [Vec3<Dual<f64, 12>>; 2];
    fn capabilities(&self) -> ForceCapabilities;
}

impl<F: Force> ErasedForce for F {
    fn name(&self) -> &str {
        Force::name(self)
    }

    fn on_f64(&self, t: f64, points: &Points<f64>) -> [Vec3<f64>; 2] {
        self.accelerations(t, points)
    }

    fn on_dual(
        &self,
        t: Dual<f64, 12>,
        points: &Points<Dual<f64, 12>>,
    ) -> [Vec3<Dual<f64, 12>>; 2] {
        self.accelerations(t, points)
    }

    fn capabilities(&self) -> ForceCapabilities {
        Force::capabilities(self)
    }
}

/// The forces added to a model's own ([`Force`]), shared between the runs and threads that
/// use them. Empty by default, at no cost to the right-hand sides.
#[derive(Clone, Default)]
pub struct AddedForces(Option<Arc<[Arc<dyn ErasedForce>]>>);

impl AddedForces {
    /// No added force.
    pub fn none() -> Self {
        Self(None)
    }

    /// These forces with `force` added.
    #[must_use]
    pub fn with(&self, force: impl Force) -> Self {
        let mut all: Vec<Arc<dyn ErasedForce>> = self.iter().cloned().collect();
        all.push(Arc::new(force));
        Self(Some(all.into()))
    }

    /// Whether no force is added.
    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.0.is_none()
    }

    /// The added forces' names.
    pub fn names(&self) -> Vec<String> {
        self.iter().map(|f| f.name().to_string()).collect()
    }

    fn iter(&self) -> impl Iterator<Item = &Arc<dyn ErasedForce>> {
        self.0.iter().flat_map(|forces| forces.iter())
    }

    /// The name of the first added force whose accelerations depend on the velocities.
    pub fn velocity_dependent(&self) -> Option<String> {
        self.iter()
            .find(|f| f.capabilities().velocity_dependent)
            .map(|f| f.name().to_string())
    }

    /// The name of the first added force that does not derive from a potential.
    pub fn non_conservative(&self) -> Option<String> {
        self.iter()
            .find(|f| !f.capabilities().conservative)
            .map(|f| f.name().to_string())
    }

    /// The sum of the added forces' accelerations of `A1` and `A2` at `t` (s), on the
    /// scalar `S`.
    #[inline]
    pub(crate) fn accelerations<S: ForceScalar>(&self, t: S, points: &Points<S>) -> [Vec3<S>; 2] {
        let mut total = [Vec3::zero(); 2];
        for (i, force) in self.iter().enumerate() {
            let a = S::added(force.as_ref(), t, points);
            total = if i == 0 {
                a
            } else {
                [total[0] + a[0], total[1] + a[1]]
            };
        }
        total
    }
}

impl fmt::Debug for AddedForces {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_tuple("AddedForces").field(&self.names()).finish()
    }
}

impl PartialEq for AddedForces {
    /// The same forces: the same objects, in the same order.
    fn eq(&self, other: &Self) -> bool {
        let (a, b): (Vec<_>, Vec<_>) = (self.iter().collect(), other.iter().collect());
        a.len() == b.len() && a.iter().zip(&b).all(|(x, y)| Arc::ptr_eq(x, y))
    }
}

/// The scalars an added force is evaluated on: `f64`, [`Lanes`] (lane by lane on `f64`) and
/// the Jacobian's [`Dual`] numbers.
pub(crate) trait ForceScalar: Real {
    /// `force`'s accelerations on this scalar.
    fn added(force: &dyn ErasedForce, t: Self, points: &Points<Self>) -> [Vec3<Self>; 2];
}

impl ForceScalar for f64 {
    fn added(force: &dyn ErasedForce, t: f64, points: &Points<f64>) -> [Vec3<f64>; 2] {
        force.on_f64(t, points)
    }
}

impl ForceScalar for Dual<f64, 12> {
    fn added(force: &dyn ErasedForce, t: Self, points: &Points<Self>) -> [Vec3<Self>; 2] {
        force.on_dual(t, points)
    }
}

impl<const L: usize> ForceScalar for Lanes<L> {
    fn added(force: &dyn ErasedForce, t: Self, points: &Points<Self>) -> [Vec3<Self>; 2] {
        let lane_vec = |v: &Vec3<Lanes<L>>, l: usize| v.map(|c| c.0[l]);
        let mut out = [Vec3([Lanes([0.0; L]); 3]); 2];
        for l in 0..L {
            let p = Points {
                positions: points.positions.map(|v| lane_vec(&v, l)),
                velocities: points.velocities.map(|v| lane_vec(&v, l)),
                separation: lane_vec(&points.separation, l),
                separation_velocity: lane_vec(&points.separation_velocity, l),
            };
            let a = force.on_f64(t.0[l], &p);
            for (point, acceleration) in a.iter().enumerate() {
                for i in 0..3 {
                    out[point].0[i].0[l] = acceleration.0[i];
                }
            }
        }
        out
    }
}
