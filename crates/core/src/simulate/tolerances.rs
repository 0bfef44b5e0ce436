//! The default absolute tolerances of a simulation, per formulation, and the tolerances of
//! the separation that the absolute formulations control beside their components.

use crate::model::{Deviation, Inertial, Model, Relative, Rotating, norm3};
use crate::ode::{DifferenceTolerance, Tolerance};
use crate::params::Params;
use crate::state::FlatState;

/// The absolute tolerances a simulation of a model uses when none are given.
pub trait DefaultTolerances: Model {
    /// A typical magnitude of each component of the state near `y` (m for positions, m/s for
    /// velocities): `rtol` times these are the default absolute tolerances. Positions take
    /// the orbit's radius and velocities its speed, at least the circular speed `sqrt(GM/r)`
    /// (velocities in a rotating frame can be near zero).
    fn state_scales(&self, y: &FlatState) -> [f64; 12] {
        let orbit = norm3(y, 0).max(norm3(y, 3));
        let circular = (self.params().gm / orbit).sqrt();
        let speed = norm3(y, 6).max(norm3(y, 9)).max(circular);
        std::array::from_fn(|i| if i < 6 { orbit } else { speed })
    }

    /// The absolute tolerances of a simulation at relative tolerance `rtol` that starts at
    /// `y`: `rtol` times [`DefaultTolerances::state_scales`] unless the formulation says
    /// otherwise.
    fn default_atol(&self, rtol: f64, y: &FlatState) -> Tolerance<12> {
        Tolerance::PerComponent(self.state_scales(y).map(|s| rtol * s))
    }

    /// The differences of components that the step control holds to their own tolerances
    /// at relative tolerance `rtol` from the start `y`, beside the components: none unless
    /// the formulation says otherwise.
    fn separation_tolerance(&self, _rtol: f64, _y: &FlatState) -> DifferenceTolerance<12> {
        DifferenceTolerance::NONE
    }
}

/// The least error, in units of machine epsilon `eps` times the magnitude at which a
/// formulation carries the separation, that the step control is asked to hold the separation
/// to, and, times the fastest rate `w` of the internal motion, its velocity: the relative
/// formulation carries `d` itself (the magnitude `max(|d|, l)`), the inertial and rotating
/// ones the two positions (the magnitude `|r|`, the larger distance of the points from the
/// planet's centre at the start). Each number carries up to half an ulp of its magnitude (at
/// most `eps/2` of it), every stage of a step evaluates the spring and the friction at that
/// rounded separation, and a rounding error `e` of the separation comes with an error of
/// about `w e` in its velocity: asked for less, the step control would chase its own
/// rounding.
pub const SEPARATION_FLOOR: f64 = 4.0;

/// The separation `d = r1 - r2` and its velocity `v1 - v2` of a state `[r1, r2, v1, v2]`,
/// held to `rtol |d| + atol` with the relative formulation's default absolute tolerances of
/// the separation's blocks, each at least its floor ([`SEPARATION_FLOOR`] times `eps |r|`, and
/// `eps |r| w` for the velocity): in absolute coordinates the separation is a tiny part of
/// either position (3e-7 of it for a 2 m satellite at 7000 km), and a norm weighted by
/// `rtol |r|` would let its error, and that of the motions inside the satellite (a friction's
/// decay, a spring's oscillation), grow to `rtol |r|`.
fn absolute_separation_tolerance(
    params: &Params,
    rtol: f64,
    y: &FlatState,
) -> DifferenceTolerance<12> {
    let radius = norm3(y, 0).max(norm3(y, 3));
    let difference = |offset: usize| -> f64 {
        let d: [f64; 3] = std::array::from_fn(|i| y[offset + i] - y[offset + 3 + i]);
        norm3(&d, 0)
    };
    let (size, turning) = separation_scales(
        params,
        difference(0),
        difference(6),
        orbital_rate(params, radius),
    );
    let floor = SEPARATION_FLOOR * f64::EPSILON * radius;
    let atol_d = (rtol * size).max(floor);
    let atol_v = (rtol * turning).max(floor * internal_rate(params, radius));
    let pairs: [((usize, usize), f64, f64); 6] = std::array::from_fn(|i| {
        let (first, atol) = if i < 3 { (i, atol_d) } else { (3 + i, atol_v) };
        ((first, first + 3), rtol, atol)
    });
    // Finite, positive tolerances on pairs of distinct components: a start whose scales
    // overflow is refused before (its default atol is not finite), so this cannot fail.
    DifferenceTolerance::new(&pairs).unwrap_or(DifferenceTolerance::NONE)
}

impl DefaultTolerances for Inertial {
    /// The separation and its velocity (`r1 - r2`, `v1 - v2`), at the precision the
    /// relative formulation asks of them, never below their floor ([`SEPARATION_FLOOR`]).
    fn separation_tolerance(&self, rtol: f64, y: &FlatState) -> DifferenceTolerance<12> {
        absolute_separation_tolerance(self.params(), rtol, y)
    }
}

impl DefaultTolerances for Rotating {
    /// The separation and its velocity in the rotating axes (`r1 - r2`, `v1 - v2`), as for
    /// the inertial formulation.
    fn separation_tolerance(&self, rtol: f64, y: &FlatState) -> DifferenceTolerance<12> {
        absolute_separation_tolerance(self.params(), rtol, y)
    }
}

impl DefaultTolerances for Relative {
    /// The centre of mass's block takes the orbit's radius and speed (at least the circular
    /// speed `sqrt(GM/|R|)`); the separation's block takes the satellite's size
    /// `max(|d|, l)`, and its velocity that size times the orbital rate `n = sqrt(GM/|R|^3)`
    /// (the speed at which the separation turns with the orbit), or `|d'|` if larger, so
    /// that each is controlled to its own precision.
    ///
    /// The velocity's scale is not the size times the spring's rate `w = sqrt(k/m_red)`:
    /// that is the speed of an oscillation as large as the satellite, far above a stiff
    /// link's own oscillations, and it lets the error estimate miss a ringing at the method's
    /// stability limit. Held to the turning speed, the estimate sees the ringing before it
    /// grows (measured in BENCHMARKS.md, "What the fixes of issue 20 (items 2 and 4)
    /// change, measured").
    fn state_scales(&self, y: &FlatState) -> [f64; 12] {
        let params = self.params();
        let (orbit, speed, _) = centre_of_mass_scales(params, y);
        let n = orbital_rate(params, norm3(y, 0));
        let (size, turning) = separation_scales(params, norm3(y, 3), norm3(y, 9), n);
        std::array::from_fn(|i| [orbit, size, speed, turning][i / 3])
    }

    /// `rtol` times [`DefaultTolerances::state_scales`], the separation's blocks at least
    /// their floor ([`SEPARATION_FLOOR`] times `eps max(|d|, l)`, and that times the fastest
    /// internal rate `w` for the velocity: the orbital rate, the spring's `sqrt(k/m_red)` or
    /// the friction's `mu/m_red`).
    fn default_atol(&self, rtol: f64, y: &FlatState) -> Tolerance<12> {
        let params = self.params();
        let scales = self.state_scales(y);
        let floor = SEPARATION_FLOOR * f64::EPSILON * scales[3];
        let rate = internal_rate(params, norm3(y, 0));
        Tolerance::PerComponent(std::array::from_fn(|i| {
            let atol = rtol * scales[i];
            match i / 3 {
                1 => atol.max(floor),
                3 => atol.max(floor * rate),
                _ => atol,
            }
        }))
    }
}

impl DefaultTolerances for Deviation {
    /// The tolerances of the deviations (a relative tolerance applies to the deviations
    /// themselves), whatever `rtol` and `y`: a 64th of an ulp of the reference orbit's radius
    /// for `Delta` and of the reference's length for `delta`, times the orbital rate and the
    /// fastest internal rate for their rates. The deviations have no scale of their own (they
    /// are zero on the reference), and controlling them below the rounding of `R` and `d` is
    /// what keeps the separation to a few ulps. They do not depend on `rtol`: they are the
    /// floor below which the deviations carry no information, whatever the relative
    /// tolerance.
    fn default_atol(&self, _rtol: f64, _y: &FlatState) -> Tolerance<12> {
        let params = self.params();
        let reference = self.reference().state_at(0.0).to_flat();
        let (orbit, _, internal_rate) = centre_of_mass_scales(params, &reference);
        let radius = self.reference().com().norm();
        let orbital_rate = (params.gm / (radius * radius * radius)).sqrt();
        let com = f64::EPSILON * orbit / 64.0;
        let separation = f64::EPSILON * norm3(&reference, 3) / 64.0;
        Tolerance::PerComponent(std::array::from_fn(|i| {
            [
                com,
                separation,
                com * orbital_rate,
                separation * internal_rate,
            ][i / 3]
        }))
    }
}

/// For a state `[R, ., V, .]`: the orbit's radius `|R|` (m), its speed `|V|`, at least the
/// circular speed (m/s), and the fastest rate of the satellite's internal motion (1/s,
/// [`internal_rate`]).
fn centre_of_mass_scales(p: &Params, y: &FlatState) -> (f64, f64, f64) {
    let orbit = norm3(y, 0);
    let speed = norm3(y, 6).max(orbital_rate(p, orbit) * orbit);
    (orbit, speed, internal_rate(p, orbit))
}

/// The orbital rate `sqrt(GM/radius^3)` at the distance `radius` (m) from the planet's
/// centre, 1/s.
fn orbital_rate(p: &Params, radius: f64) -> f64 {
    (p.gm / (radius * radius * radius)).sqrt()
}

/// The fastest rate of the satellite's internal motion at the distance `radius` (m) from the
/// planet's centre, 1/s: the orbital rate, the spring's `sqrt(k/m_red)` or the friction's
/// `mu/m_red`.
fn internal_rate(p: &Params, radius: f64) -> f64 {
    let m_red = p.reduced_mass();
    orbital_rate(p, radius)
        .max((p.k / m_red).sqrt())
        .max(p.mu / m_red)
}

/// The scales of the separation's blocks from its length `separation` (m), the length of its
/// velocity `speed` (m/s) and the orbital rate `n` (1/s): the satellite's size
/// `max(|d|, l)`, and the speed at which that size turns with the orbit, `n max(|d|, l)`, or
/// `|d'|` if larger.
fn separation_scales(p: &Params, separation: f64, speed: f64, n: f64) -> (f64, f64) {
    let size = separation.max(p.l);
    (size, (size * n).max(speed))
}
