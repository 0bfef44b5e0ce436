//! The link between the two points: a force along their line, a function of the extension
//! `x = |d| - l` and of its rate.
//!
//! The extension is an argument, not recomputed here: a formulation passes it computed
//! without cancellation where it can (the relative formulation as `|d| - l` of its own
//! separation; the deviation formulation and the stationary motions from the reference's
//! extension), so that a stiff link keeps the digits of its tension.
//!
//! [`Spring`] is the paper's spring with the viscous damper along the line.

use super::scalar::Real;

/// A link's force law, over the scalar `S`.
///
/// With `d = r1 - r2`, `rho = |d|` and `e = d/rho`, the force on `A1` is `-F d` and on `A2`
/// `+F d`, where `F` is [`Link::coefficient`]; the tension `T = F rho` pulls the points
/// together when positive.
pub trait Link<S: Real> {
    /// The natural length `l`, m.
    fn natural_length(&self) -> S;

    /// The coefficient `F` (kg/s^2) for the extension `x` (m), the separation's length `rho`
    /// (m) and its square `rho2` (m^2), and `d' . d` (m^2/s).
    fn coefficient(&self, extension: S, rho: S, rho2: S, rate_projection: S) -> S;

    /// The tension `T` (N) for the extension `x` (m) and its rate `x' = e . d'` (m/s).
    fn tension(&self, extension: S, extension_rate: S) -> S;

    /// The link's potential energy at extension `x` (m), J.
    fn potential_energy(&self, extension: S) -> S;

    /// The power its damping dissipates, W, for `d' . d` (m^2/s) and `rho^2` (m^2).
    fn dissipation(&self, rate_projection: S, rho2: S) -> S;
}

/// A spring of stiffness `k` and natural length `l` with a viscous damper `mu` along the
/// line: `T = k x + mu x'`; it pulls when stretched and pushes when compressed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring<S> {
    /// Stiffness `k`, kg/s^2 (N/m).
    pub k: S,
    /// Natural length `l`, m.
    pub l: S,
    /// Damping coefficient `mu`, kg/s.
    pub mu: S,
}

impl<S: Real> Link<S> for Spring<S> {
    #[inline(always)]
    fn natural_length(&self) -> S {
        self.l
    }

    /// `F = (k x rho + mu d'.d) / rho^2`: one division serves both terms, and `x` passed in
    /// keeps the spring force's digits when the extension is small.
    #[inline(always)]
    fn coefficient(&self, extension: S, rho: S, rho2: S, rate_projection: S) -> S {
        (self.k * extension * rho + self.mu * rate_projection) / rho2
    }

    #[inline(always)]
    fn tension(&self, extension: S, extension_rate: S) -> S {
        self.k * extension + self.mu * extension_rate
    }

    #[inline(always)]
    fn potential_energy(&self, extension: S) -> S {
        self.k * 0.5 * extension * extension
    }

    #[inline(always)]
    fn dissipation(&self, rate_projection: S, rho2: S) -> S {
        self.mu * rate_projection * rate_projection / rho2
    }
}

impl Spring<f64> {
    /// Whether the force depends on the points' velocities: when the damper acts (`mu > 0`).
    pub fn depends_on_velocity(&self) -> bool {
        self.mu != 0.0
    }

    /// Whether the link conserves energy (no damper).
    pub fn is_conservative(&self) -> bool {
        self.mu == 0.0
    }
}
