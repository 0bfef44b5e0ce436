//! Hill's (Clohessy-Wiltshire) equations for the separation `d` of the two points, linearised
//! about each family's stationary motion with the spring's pre-tension, and the roots of their
//! characteristic polynomials by an iteration that shares no code with the stability module.
//!
//! In the frame turning at the orbital rate `n`, with `d = (xi, eta, zeta)` (radial, along the
//! track, along the orbit normal), time in `1/n`, `kappa = k / (m_red n^2)`, `c = mu / (m_red n)`
//! and the tension per unit reduced mass `phi` (units of `n^2`, positive when stretched):
//!     xi''   - 2 eta' - 3 xi = -(spring and friction along d)_xi
//!     eta''  + 2 xi'         = -(...)_eta
//!     zeta''     + zeta      = -(...)_zeta
//! where the spring's linearisation is `kappa` along `d` and `phi` across it, and the friction
//! `c` acts on the rate along `d`. The equilibrium fixes `phi`: radial `phi = 3` (the tidal
//! stretch `3 n^2 xi`), along the track `phi = 0` (the unstressed spring), along the normal
//! `phi = -1` (the tidal squeeze `-n^2 zeta`, a compressed spring). The terms left out are of
//! relative size `|d| / |R|` (for equal masses `(|d| / |R|)^2`).

use nalgebra::Complex;

/// Every root of the monic polynomial `z^n + c[n-1] z^(n-1) + ... + c[0]` by the
/// Durand-Kerner (Weierstrass) iteration from the usual starts `(0.4 + 0.9 i)^j` scaled to the
/// roots' size, until the corrections stop shrinking (at most 500 sweeps).
pub fn polynomial_roots(c: &[f64]) -> Vec<Complex<f64>> {
    let n = c.len();
    let eval = |z: Complex<f64>| {
        c.iter()
            .rev()
            .fold(Complex::new(1.0, 0.0), |acc, &a| acc * z + a)
    };
    let radius = 1.0 + c.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
    let seed = Complex::new(0.4, 0.9);
    let mut z: Vec<Complex<f64>> = (0..n).map(|j| seed.powi(j as i32) * radius).collect();
    let mut last = f64::INFINITY;
    for _ in 0..500 {
        let mut largest: f64 = 0.0;
        for i in 0..n {
            let mut denominator = Complex::new(1.0, 0.0);
            for j in (0..n).filter(|&j| j != i) {
                denominator *= z[i] - z[j];
            }
            let step = eval(z[i]) / denominator;
            z[i] -= step;
            largest = largest.max(step.norm() / z[i].norm().max(1e-300));
        }
        if largest < 1e-15 && largest >= last {
            break;
        }
        last = largest;
    }
    z
}

/// A root `s` (units of `n`) of one of Hill's characteristic polynomials, with the share of
/// the separation's motion across the line (the pitch) in its eigenvector,
/// `|across|^2 / (|across|^2 + |along|^2)`, and its condition: `|ds| <= condition * delta`
/// to first order when every term of the polynomial's coefficients changes by at most the
/// relative amount `delta` (the terms Hill's equations leave out are of relative size
/// `|d| / |R|`, so `delta` is that ratio, or its square for equal masses).
#[derive(Debug, Clone, Copy)]
pub struct HillRoot {
    pub s: Complex<f64>,
    pub pitch_share: f64,
    pub condition: f64,
}

fn share(across_over_along: Complex<f64>) -> f64 {
    let r = across_over_along.norm_sqr();
    r / (1.0 + r)
}

/// The roots of the monic polynomial with coefficients `c` (as [`polynomial_roots`]) and each
/// one's condition, `sum_i size[i] |s|^i / |P'(s)|`, where `size[i]` is the sum of the absolute
/// values of the terms that make up `c[i]` (the leading 1 included as `|s|^n`).
fn conditioned(c: &[f64], size: &[f64]) -> Vec<(Complex<f64>, f64)> {
    let n = c.len();
    polynomial_roots(c)
        .into_iter()
        .map(|s| {
            let mut derivative = Complex::new(n as f64, 0.0) * s.powi(n as i32 - 1);
            for (i, &ci) in c.iter().enumerate().skip(1) {
                derivative += ci * i as f64 * s.powi(i as i32 - 1);
            }
            let spread = s.norm().powi(n as i32)
                + size
                    .iter()
                    .enumerate()
                    .map(|(i, t)| t * s.norm().powi(i as i32))
                    .sum::<f64>();
            (s, spread / derivative.norm())
        })
        .collect()
}

/// The pitch share of the radial family's in-plane eigenvector for `s`: `eta / xi = -2 s /
/// (s^2 + 3)`.
pub fn radial_pitch_share(s: Complex<f64>) -> f64 {
    share(-2.0 * s / (s * s + 3.0))
}

/// The pitch share of the along-track family's in-plane eigenvector for `s`: `xi / eta = 2 s /
/// (s^2 - 3)`.
pub fn along_track_pitch_share(s: Complex<f64>) -> f64 {
    share(2.0 * s / (s * s - 3.0))
}

/// The radial family, in the plane: `(s^2 + c s + kappa - 3)(s^2 + 3) + 4 s^2 = 0`, that is
/// `s^4 + c s^3 + (kappa + 4) s^2 + 3 c s + 3 (kappa - 3)`; the along-track row
/// `2 s xi + (s^2 + 3) eta = 0` gives the eigenvector ([`radial_pitch_share`]).
pub fn radial_in_plane(kappa: f64, c: f64) -> Vec<HillRoot> {
    let share_at = radial_pitch_share;
    conditioned(
        &[3.0 * (kappa - 3.0), 3.0 * c, kappa + 4.0, c],
        &[3.0 * kappa + 9.0, 3.0 * c, kappa + 4.0, c],
    )
    .into_iter()
    .map(|(s, condition)| HillRoot {
        s,
        pitch_share: share_at(s),
        condition,
    })
    .collect()
}

/// The along-track family, in the plane (`d` along the track, `eta`):
/// `(s^2 - 3)(s^2 + c s + kappa) + 4 s^2 = 0`, that is
/// `s^4 + c s^3 + (kappa + 1) s^2 - 3 c s - 3 kappa`; the radial row
/// `(s^2 - 3) xi - 2 s eta = 0` gives the eigenvector ([`along_track_pitch_share`]).
pub fn along_track_in_plane(kappa: f64, c: f64) -> Vec<HillRoot> {
    let share_at = along_track_pitch_share;
    conditioned(
        &[-3.0 * kappa, -3.0 * c, kappa + 1.0, c],
        &[3.0 * kappa, 3.0 * c, kappa + 7.0, c],
    )
    .into_iter()
    .map(|(s, condition)| HillRoot {
        s,
        pitch_share: share_at(s),
        condition,
    })
    .collect()
}

/// The orbit-normal family across the line (`xi`, `eta`, with `phi = -1`):
/// `(s^2 - 4)(s^2 - 1) + 4 s^2 = s^4 - s^2 + 4 = 0` (both directions across the line are
/// the roll: `pitch_share` is 0).
pub fn orbit_normal_across() -> Vec<HillRoot> {
    conditioned(&[4.0, 0.0, -1.0, 0.0], &[4.0, 0.0, 9.0, 0.0])
        .into_iter()
        .map(|(s, condition)| HillRoot {
            s,
            pitch_share: 0.0,
            condition,
        })
        .collect()
}

/// The orbit-normal family along the line: `s^2 + c s + kappa + 1 = 0`.
pub fn orbit_normal_along(kappa: f64, c: f64) -> Vec<HillRoot> {
    conditioned(&[kappa + 1.0, c], &[kappa + 1.0, c])
        .into_iter()
        .map(|(s, condition)| HillRoot {
            s,
            pitch_share: 0.0,
            condition,
        })
        .collect()
}

/// The out-of-plane libration: `zeta'' + (1 + phi) zeta = 0`, frequency `sqrt(1 + phi)`:
/// 2 for the radial family, 1 along the track; its condition `(1 + |phi|) / (2 sqrt(1 + phi))`.
pub fn roll(phi: f64) -> HillRoot {
    let f = (1.0 + phi).sqrt();
    HillRoot {
        s: Complex::new(0.0, f),
        pitch_share: 0.0,
        condition: (1.0 + phi.abs()) / (2.0 * f),
    }
}

impl HillRoot {
    /// How far the centre of mass's epicycle (`s^2 = -1`), which Hill's equations leave out,
    /// moves this root: the separation and the centre of mass are coupled by the tidal
    /// difference `G1 - G2`, of relative size `3 |d| / |R|` each way (times the mass
    /// fractions' product `m1 m2 / M^2 <= 1/4` one way), so `s^2` moves by at most
    /// `9 (|d| / |R|)^2 / |s^2 + 1|` and `s` by that over `2 |s|`: this factor times
    /// `(|d| / |R|)^2`.
    pub fn epicycle_coupling(&self) -> f64 {
        9.0 / (2.0 * self.s.norm() * (self.s * self.s + 1.0).norm())
    }
}

/// Which of an in-plane pair's four roots are the pitch: the two (a complex-conjugate pair,
/// or two real roots) whose eigenvectors' pitch shares sum largest, the stretch the others,
/// as the stability module names them.
pub fn pitch_roots(roots: &[HillRoot]) -> [bool; 4] {
    let mut best = ([false; 4], f64::NEG_INFINITY);
    for a in 0..4 {
        for b in a + 1..4 {
            let mut pitch = [false; 4];
            pitch[a] = true;
            pitch[b] = true;
            // A conjugate pair is never split.
            let split = (0..4).any(|i| {
                roots[i].s.im != 0.0
                    && (0..4).any(|j| {
                        j != i
                            && (roots[j].s - roots[i].s.conj()).norm() < 1e-9 * roots[i].s.norm()
                            && pitch[i] != pitch[j]
                    })
            });
            if split {
                continue;
            }
            let score: f64 = (0..4)
                .map(|i| {
                    if pitch[i] {
                        roots[i].pitch_share
                    } else {
                        1.0 - roots[i].pitch_share
                    }
                })
                .sum();
            if score > best.1 {
                best = (pitch, score);
            }
        }
    }
    best.0
}
