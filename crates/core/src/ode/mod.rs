//! Integrators for any system of ordinary differential equations `y' = f(t, y)` of a fixed
//! dimension `N`, so that other tools can integrate their own models with them.

/// A system of `N` first-order ordinary differential equations `y' = f(t, y)`.
///
/// Implementations must not allocate in [`OdeSystem::rhs`]: the integrators call it in
/// their step loop.
pub trait OdeSystem<const N: usize> {
    /// Writes `f(t, y)` into `dydt`.
    fn rhs(&self, t: f64, y: &[f64; N], dydt: &mut [f64; N]);

    /// Says why `y` is outside the system's domain (for example a singular configuration),
    /// or `Ok(())` if it is inside. The integrators call it on every accepted step and stop
    /// with a failure status carrying the message; the default accepts every state.
    fn check_state(&self, _t: f64, _y: &[f64; N]) -> Result<(), String> {
        Ok(())
    }
}
