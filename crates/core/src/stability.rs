//! Linear stability of the stationary motions: the analytic Jacobian of the rotating-frame
//! equations (20), its eigenvalues, and a verdict.
//!
//! # The orbit's own neutral modes
//! Every stationary motion sits in a family that the planet's spherical symmetry generates,
//! and the Jacobian `J` has four eigenvalues that say nothing about the satellite's
//! stability: a double zero (turning the configuration about `Oz`, and the neighbouring
//! orbit with another rate, which drifts in angle: a Jordan block) and `+-i w` (tilting the
//! orbit's plane, seen from the rotating frame). Rounding splits a double zero into a pair
//! `+-sqrt(eps |J|)` that looks like a growth rate, so these modes are removed exactly, not by
//! matching eigenvalues:
//! - the angular momentum `L` (rotating-frame components) obeys `dL/dt = -w z^ x L` for every
//!   `mu`, so the three rows of `G = dL/dx` span a left-invariant subspace of `J` with
//!   eigenvalues `{0, +-i w}`; on `ker G`, which `J` maps into itself, those three are gone;
//! - the rotation generator `v_z = (z^ x r1, z^ x r2, 0, 0)` is in `ker G` with `J v_z = 0`;
//!   the map that `J` induces on `ker G / span(v_z)` has the remaining eight eigenvalues.
//!
//! [`stability`] forms that 8x8 map with an orthonormal basis of the complement of
//! `span(G^T, v_z)` in time units `1/w` (velocities scaled by `w`, so positions and velocities
//! weigh alike), and judges its eigenvalues. The full spectrum is reported too.

use nalgebra::{Complex, DMatrix, Matrix3, SMatrix, SymmetricEigen, Vector3};

use crate::equilibria::Equilibrium;
use crate::error::{Error, Result};
use crate::params::Params;
use crate::state::{FlatState, vec3_at};

/// A 12x12 matrix: the Jacobian of the 12-dimensional state `[r1, r2, v1, v2]`.
pub type Matrix12 = SMatrix<f64, 12, 12>;

/// The analytic Jacobian `d f / d y` (units of 1/s and 1/s^2 by block) of the rotating-frame
/// equations (20) ([`crate::model::Rotating`]) at any state `y = [r1, r2, v1, v2]` (m, m/s) for
/// the frame rate `omega` (rad/s).
///
/// With `d = r1 - r2`, `rho = |d|` and `F = k (1 - l/rho) + mu (d'.d)/rho^2`, the force on `A1`
/// is `-F d`, whose derivatives are `d(F d)/dd = F I + d (dF/dd)^T` with
/// `dF/dd = k l d/rho^3 + mu (d'/rho^2 - 2 (d'.d) d/rho^4)` and `d(F d)/dd' = mu d d^T/rho^2`;
/// gravity gives `-GM (I/r^3 - 3 r r^T/r^5)`, the frame `w^2 diag(1, 1, 0)` (centrifugal) and
/// `2w [[0, 1, 0], [-1, 0, 0], [0, 0, 0]]` (Coriolis, on the velocities).
pub fn jacobian(params: &Params, omega: f64, y: &FlatState) -> Matrix12 {
    let p = params;
    let r1 = vec3_at(y, 0);
    let r2 = vec3_at(y, 3);
    let d = r1 - r2;
    let d_dot = vec3_at(y, 6) - vec3_at(y, 9);
    let rho2 = d.norm_squared();
    let rho = rho2.sqrt();
    let projection = d_dot.dot(&d);
    let coupling = p.k * (rho - p.l) / rho + p.mu * projection / rho2;
    let grad_f =
        p.l * p.k / (rho2 * rho) * d + p.mu * (d_dot / rho2 - 2.0 * projection / (rho2 * rho2) * d);
    let c_pos = Matrix3::identity() * coupling + d * grad_f.transpose();
    let c_vel = (p.mu / rho2) * d * d.transpose();
    let gravity = |r: &Vector3<f64>| {
        let n2 = r.norm_squared();
        let n = n2.sqrt();
        -p.gm / (n2 * n) * (Matrix3::identity() - 3.0 / n2 * r * r.transpose())
    };
    let w = omega;
    let centrifugal = Matrix3::from_diagonal(&Vector3::new(w * w, w * w, 0.0));
    let coriolis = Matrix3::new(0.0, 2.0 * w, 0.0, -2.0 * w, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut j = Matrix12::zeros();
    j.fixed_view_mut::<6, 6>(0, 6).fill_with_identity();
    let blocks: [(usize, usize, Matrix3<f64>); 8] = [
        (6, 0, gravity(&r1) + centrifugal - c_pos / p.m1),
        (6, 3, c_pos / p.m1),
        (9, 0, c_pos / p.m2),
        (9, 3, gravity(&r2) + centrifugal - c_pos / p.m2),
        (6, 6, coriolis - c_vel / p.m1),
        (6, 9, c_vel / p.m1),
        (9, 6, c_vel / p.m2),
        (9, 9, coriolis - c_vel / p.m2),
    ];
    for (row, col, block) in blocks {
        j.fixed_view_mut::<3, 3>(row, col).copy_from(&block);
    }
    j
}

/// The overall verdict on a stationary motion's linear stability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// At least one mode grows: an eigenvalue's real part exceeds the tolerance.
    Unstable,
    /// Every mode's eigenvalue has real part at most the tolerance: no mode grows
    /// exponentially (a linear statement; nonlinear stability is not decided).
    SpectrallyStable,
}

/// What one mode does, by the real part of its eigenvalue compared with the tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ModeClass {
    /// Real part above `+tolerance`: grows as `exp(Re t)`.
    Growing,
    /// Real part within `+-tolerance`: neither grows nor decays to the precision available.
    Neutral,
    /// Real part below `-tolerance`: decays (the friction `mu` damps it).
    Damped,
}

/// One mode of the linearised motion (the orbit's own neutral modes excluded).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// The eigenvalue `lambda`, 1/s: the mode goes as `exp(lambda t)`.
    pub eigenvalue: Complex<f64>,
    /// Growing, neutral or damped.
    pub class: ModeClass,
}

/// The linear stability of a stationary motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Stability {
    /// All 12 eigenvalues of the Jacobian of eq. (20) at the equilibrium, 1/s, including the
    /// orbit's neutral modes (sorted by real part, then imaginary part).
    pub eigenvalues: Vec<Complex<f64>>,
    /// The 8 modes left when the orbit's neutral modes are removed (see the module's
    /// documentation), sorted by real part, largest first.
    pub modes: Vec<Mode>,
    /// The orbit's neutral eigenvalues that were removed, exactly: `0, 0, +i w, -i w` (1/s).
    pub orbit_eigenvalues: [Complex<f64>; 4],
    /// The largest real part among [`Stability::modes`], 1/s: the growth rate when unstable.
    pub growth_rate: f64,
    /// The tolerance on real parts, 1/s: `100 n eps |M|_F w`, where `M` is the 8x8 reduced
    /// matrix in time units `1/w`, `n = 8` and `eps` the double's epsilon, a bound on the
    /// rounding of the eigenvalues of a well-conditioned eigenproblem (backward error of the
    /// Schur decomposition, a small multiple of `n eps |M|`).
    pub tolerance: f64,
    /// `true` when [`Stability::verdict`] is `SpectrallyStable`.
    pub stable: bool,
    /// The verdict.
    pub verdict: Verdict,
}

impl Stability {
    /// The number of damped modes (eigenvalues counted one by one; a damped oscillation is
    /// a complex pair, two of them).
    pub fn damped_count(&self) -> usize {
        self.modes
            .iter()
            .filter(|m| m.class == ModeClass::Damped)
            .count()
    }
}

/// Eigenvalues of a square matrix by nalgebra's real Schur decomposition.
fn eigenvalues(m: DMatrix<f64>) -> Result<Vec<Complex<f64>>> {
    let n = m.nrows();
    nalgebra::linalg::Schur::try_new(m, f64::EPSILON, 100_000)
        .map(|s| s.complex_eigenvalues().iter().copied().collect())
        .ok_or_else(|| Error::NotConverged {
            what: "Schur decomposition of the Jacobian",
            iterations: 100_000,
            reason: format!("no convergence for the {n}x{n} matrix"),
        })
}

/// The linear stability of the stationary motion `eq` (computed with `params`): the
/// Jacobian of eq. (20) at it ([`jacobian`]), the eigenvalues of the map it induces once
/// the orbit's neutral modes are removed (module documentation), and the verdict against
/// [`Stability::tolerance`].
///
/// Errors: `InvalidParameter` for invalid `params`; `NotConverged` if an eigenvalue
/// computation fails.
pub fn stability(params: &Params, eq: &Equilibrium) -> Result<Stability> {
    params.validate()?;
    let p = params;
    let w = eq.omega;
    if !(w.is_finite() && w > 0.0) {
        return Err(Error::InvalidParameter {
            name: "eq.omega",
            value: w,
            rule: "must be a positive finite number",
        });
    }
    let y = eq.state.to_flat();
    let j = jacobian(p, w, &y);
    // Time unit 1/w: x~ = D^-1 x with D = diag(1 x6, w x6), J~ = D^-1 J D / w.
    let mut js = j;
    for r in 0..12 {
        for c in 0..12 {
            let row_scale = if r < 6 { 1.0 } else { 1.0 / w };
            let col_scale = if c < 6 { 1.0 } else { w };
            js[(r, c)] *= row_scale * col_scale / w;
        }
    }
    // Left-invariant rows G = dL/dx (scaled: velocity columns times w) and v_z.
    let mut basis: Vec<SMatrix<f64, 12, 1>> = Vec::with_capacity(4);
    for axis in 0..3 {
        let mut g = SMatrix::<f64, 12, 1>::zeros();
        for (i, m, r) in [(0, p.m1, eq.state.r1), (1, p.m2, eq.state.r2)] {
            // L = sum m (r x v + w r x (z^ x r)); at v = 0:
            // dL/dr = w m [[-z, 0, -x], [0, -z, -y], [2x, 2y, 0]], dL/dv = m [r]x.
            let dl_dr =
                w * m * Matrix3::new(-r.z, 0.0, -r.x, 0.0, -r.z, -r.y, 2.0 * r.x, 2.0 * r.y, 0.0);
            let dl_dv = m * r.cross_matrix();
            for c in 0..3 {
                g[3 * i + c] = dl_dr[(axis, c)];
                g[6 + 3 * i + c] = dl_dv[(axis, c)] * w;
            }
        }
        basis.push(g);
    }
    let mut vz = SMatrix::<f64, 12, 1>::zeros();
    for (i, r) in [(0, eq.state.r1), (1, eq.state.r2)] {
        vz[3 * i] = -r.y;
        vz[3 * i + 1] = r.x;
    }
    basis.push(vz);
    // Orthonormalise (modified Gram-Schmidt, twice for safety).
    let mut ortho: Vec<SMatrix<f64, 12, 1>> = Vec::with_capacity(4);
    for mut v in basis {
        for _ in 0..2 {
            for u in &ortho {
                v -= u * u.dot(&v);
            }
        }
        let n = v.norm();
        if n > 0.0 {
            ortho.push(v / n);
        }
    }
    // Orthonormal basis Q of the complement: eigenvectors of I - U U^T with eigenvalue 1.
    let mut projector = Matrix12::identity();
    for u in &ortho {
        projector -= u * u.transpose();
    }
    let sym = SymmetricEigen::new(projector);
    let columns: Vec<SMatrix<f64, 12, 1>> = (0..12)
        .filter(|&i| sym.eigenvalues[i] > 0.5)
        .map(|i| sym.eigenvectors.column(i).into_owned())
        .collect();
    let q = DMatrix::from_fn(12, columns.len(), |r, c| columns[c][r]);
    let js_dyn = DMatrix::from_fn(12, 12, |r, c| js[(r, c)]);
    let reduced = q.transpose() * &js_dyn * &q;
    let n = reduced.nrows();
    let tolerance = 100.0 * n as f64 * f64::EPSILON * reduced.norm() * w;
    let mut full: Vec<Complex<f64>> = eigenvalues(js_dyn)?.into_iter().map(|z| z * w).collect();
    full.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    let mut modes: Vec<Mode> = eigenvalues(reduced)?
        .into_iter()
        .map(|z| {
            let eigenvalue = z * w;
            let class = if eigenvalue.re > tolerance {
                ModeClass::Growing
            } else if eigenvalue.re < -tolerance {
                ModeClass::Damped
            } else {
                ModeClass::Neutral
            };
            Mode { eigenvalue, class }
        })
        .collect();
    modes.sort_by(|a, b| {
        b.eigenvalue
            .re
            .total_cmp(&a.eigenvalue.re)
            .then(b.eigenvalue.im.total_cmp(&a.eigenvalue.im))
    });
    let growth_rate = modes
        .iter()
        .map(|m| m.eigenvalue.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let stable = growth_rate <= tolerance;
    Ok(Stability {
        eigenvalues: full,
        modes,
        orbit_eigenvalues: [
            Complex::new(0.0, 0.0),
            Complex::new(0.0, 0.0),
            Complex::new(0.0, w),
            Complex::new(0.0, -w),
        ],
        growth_rate,
        tolerance,
        stable,
        verdict: if stable {
            Verdict::SpectrallyStable
        } else {
            Verdict::Unstable
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Rotating;
    use crate::ode::OdeSystem;

    #[test]
    fn jacobian_matches_central_differences() {
        // A general state of moderate magnitudes (no cancellation), mu > 0, moving points.
        let p = Params {
            gm: 1.0,
            m1: 1.5,
            m2: 0.7,
            k: 0.8,
            l: 0.3,
            mu: 0.25,
            planet_radius: 0.1,
        };
        let y: FlatState = [
            1.1, 0.2, -0.1, 0.9, -0.15, 0.05, -0.1, 0.9, 0.2, 0.05, 1.1, -0.1,
        ];
        let omega = 0.37;
        let model = Rotating::new(p, omega);
        let j = jacobian(&p, omega, &y);
        let h = 1e-5;
        let mut worst: f64 = 0.0;
        for c in 0..12 {
            let mut plus = y;
            let mut minus = y;
            plus[c] += h;
            minus[c] -= h;
            let (mut fp, mut fm) = ([0.0; 12], [0.0; 12]);
            model.rhs(0.0, &plus, &mut fp);
            model.rhs(0.0, &minus, &mut fm);
            for r in 0..12 {
                let numeric = (fp[r] - fm[r]) / (2.0 * h);
                worst = worst.max((numeric - j[(r, c)]).abs());
            }
        }
        // Central differences: truncation h^2 f'''/6 ~ 1e-10 with third derivatives O(1)
        // here, rounding eps |f| / h ~ 1e-11.
        assert!(worst < 1e-9, "worst entry error {worst:e}");
    }
}
