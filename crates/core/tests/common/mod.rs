//! Test systems shared by the multistep methods' tests.

use springsat::ode::OdeSystem;

/// x'' = -x as [x, v], from x = 1, v = 0: x = cos t.
pub struct Oscillator;

impl OdeSystem<2> for Oscillator {
    fn rhs(&self, _t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
        *dydt = [y[1], -y[0]];
    }
}

/// The largest error of `y` against the oscillator's exact `[cos t, -sin t]` at times `t`.
pub fn oscillator_error(t: &[f64], y: &[[f64; 2]]) -> f64 {
    t.iter()
        .zip(y)
        .map(|(&t, y)| (y[0] - t.cos()).abs().max((y[1] + t.sin()).abs()))
        .fold(0.0, f64::max)
}
