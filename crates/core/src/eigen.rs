//! General eigenvalue tools for small dense real matrices: balancing, the Schur form's
//! eigenvalues with a bounded iteration, eigenvectors by inverse iteration, Newton's
//! refinement of an eigenpair, and its first-order rounding-error bound. [`crate::stability`]
//! applies them to the satellite's linearisation.

use nalgebra::{Complex, DMatrix, DVector};

use crate::error::{Error, Result};

/// The most QR iterations a Schur decomposition of an `n`x`n` matrix may take: LAPACK's
/// bound `30 max(10, n)` (dhseqr's ITMAX). A matrix on which the iteration stalls
/// (nalgebra's has no exceptional shifts) ends there with `NotConverged`, so a stability
/// analysis stays short on any input and needs no interrupt (docs/DESIGN.md, reliability
/// rule 1).
pub(crate) fn schur_iterations(n: usize) -> usize {
    30 * n.max(10)
}

/// Eigenvalues of a square matrix by nalgebra's real Schur decomposition, at most
/// [`schur_iterations`] QR iterations; `what` names the matrix in the error.
pub(crate) fn schur_eigenvalues(m: DMatrix<f64>, what: &'static str) -> Result<Vec<Complex<f64>>> {
    let n = m.nrows();
    let iterations = schur_iterations(n);
    nalgebra::linalg::Schur::try_new(m, f64::EPSILON, iterations)
        .map(|s| s.complex_eigenvalues().iter().copied().collect())
        .ok_or_else(|| Error::NotConverged {
            what,
            iterations,
            reason: format!("no convergence for the {n}x{n} matrix"),
        })
}

/// Starting values for the eigenvalues of `a`: its Schur form's, or, when nalgebra's QR
/// iteration stalls (it has no exceptional shifts, and a reducible matrix with exact zeros,
/// such as the orbit-normal family's, can cycle), those of `H a H` for a fixed Householder
/// reflection `H` (an orthogonal similarity: same eigenvalues, same norm). `what` names the
/// matrix in the error.
pub(crate) fn start_values(a: &DMatrix<f64>, what: &'static str) -> Result<Vec<Complex<f64>>> {
    schur_eigenvalues(a.clone(), what).or_else(|_| {
        let n = a.nrows();
        let v = DVector::from_fn(n, |i, _| 1.0 + (i as f64 * 0.7).sin());
        let h = DMatrix::identity(n, n) - (2.0 / v.norm_squared()) * &v * v.transpose();
        schur_eigenvalues(&h * a * &h, what)
    })
}

/// Diagonal balancing (the Parlett-Reinsch iteration in radix 2): scales row `i` by `1/s_i`
/// and column `i` by `s_i`, powers of two (exact), until every row and column have comparable
/// off-diagonal 1-norms. Returns the balanced matrix `S^-1 A S` and the scaling `s`
/// (`S = diag(s)`): the eigenvalues are unchanged, and an eigenvector `x` of the balanced
/// matrix is the eigenvector `S x` of `A` (exactly: products by powers of two do not round).
///
/// Every loop is bounded whatever the entries: at most [`BALANCE_SWEEPS`] sweeps, and the
/// scaling of one row by at most [`BALANCE_DOUBLINGS`] factors of two (the whole exponent
/// range of doubles); a row or column whose norm is zero or not finite is left as it is (the
/// caller refuses a matrix with a non-finite entry before it gets here).
pub(crate) fn balance_with_scaling(mut a: DMatrix<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let n = a.nrows();
    let mut scaling = DVector::from_element(n, 1.0);
    for _sweep in 0..BALANCE_SWEEPS {
        let mut converged = true;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in (0..n).filter(|&j| j != i) {
                c += a[(j, i)].abs();
                r += a[(i, j)].abs();
            }
            if !(c > 0.0 && r > 0.0 && c.is_finite() && r.is_finite()) {
                continue;
            }
            let total = c + r;
            let mut f = 1.0;
            let mut doublings = 0;
            while c < r / 2.0 && doublings < BALANCE_DOUBLINGS {
                f *= 2.0;
                c *= 4.0;
                doublings += 1;
            }
            while c >= 2.0 * r && doublings < BALANCE_DOUBLINGS {
                f /= 2.0;
                c /= 4.0;
                doublings += 1;
            }
            if (c + r) / f < 0.95 * total && f.is_finite() && f > 0.0 {
                converged = false;
                scaling[i] *= f;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    (a, scaling)
}

/// The most sweeps of [`balance`].
const BALANCE_SWEEPS: usize = 200;

/// The most factors of two by which [`balance`] scales one row in one sweep: the exponent
/// range of doubles, subnormals included, is 2098 binades.
const BALANCE_DOUBLINGS: usize = 2100;

/// `(A - z I) x` for a real matrix and complex `z`, `x`, by plain dot products: the
/// rounding of entry `i` is at most `(n + 1) eps ((|A| + |z| I)|x|)_i`.
fn residual(a: &DMatrix<f64>, z: Complex<f64>, x: &DVector<Complex<f64>>) -> DVector<Complex<f64>> {
    DVector::from_fn(a.nrows(), |i, _| {
        let mut s = -z * x[i];
        for j in 0..a.ncols() {
            s += x[j] * a[(i, j)];
        }
        s
    })
}

/// `A - z I` as a complex matrix.
fn shifted(a: &DMatrix<f64>, z: Complex<f64>) -> DMatrix<Complex<f64>> {
    let n = a.nrows();
    DMatrix::from_fn(n, n, |i, j| {
        Complex::new(a[(i, j)], 0.0) - if i == j { z } else { Complex::new(0.0, 0.0) }
    })
}

/// An eigenvector of `a` for the eigenvalue estimate `z` by two steps of inverse iteration
/// (`None` if the shifted matrix is exactly singular twice over), scaled to largest entry 1.
fn inverse_iteration(a: &DMatrix<f64>, z: Complex<f64>) -> Option<DVector<Complex<f64>>> {
    let n = a.nrows();
    let nudge = Complex::new(f64::EPSILON * a.norm().max(f64::MIN_POSITIVE), 0.0);
    let lu = shifted(a, z).lu();
    let lu = if lu.is_invertible() {
        lu
    } else {
        shifted(a, z + nudge).lu()
    };
    // A start with no special structure (not orthogonal to any eigenvector in practice).
    let mut x = DVector::from_fn(n, |i, _| Complex::new(1.0 + 0.1 * i as f64, 0.0));
    for _ in 0..2 {
        x = lu.solve(&x)?;
        let big = x.iter().map(|v| v.norm()).fold(0.0, f64::max);
        if !(big.is_finite() && big > 0.0) {
            return None;
        }
        x /= Complex::new(big, 0.0);
    }
    Some(x)
}

/// An eigenpair of a real matrix refined by [`refine_pair`].
#[derive(Debug, Clone)]
pub(crate) struct Eigenpair {
    /// The eigenvalue.
    pub value: Complex<f64>,
    /// A right eigenvector for it, scaled to largest entry 1.
    pub vector: DVector<Complex<f64>>,
    /// The first-order rounding-error bound of [`bound`] (infinite when it is not found).
    pub error: f64,
}

/// One eigenpair refined by Newton's method: a start `z0` (from the Schur form) and the
/// residual `(A - z I) x`, whose every entry carries only the rounding of its own terms, so
/// that the fixed point is as accurate as the matrix entries allow (module documentation of
/// [`crate::stability`]). Newton may not move the estimate by more than a tenth of `spacing`
/// (the distance to the nearest other estimate). Returns the eigenvalue, its eigenvector
/// (Newton's fixed point `x`, largest entry 1), the first-order error bound of [`bound`] for
/// entries of relative rounding `rounding`. Where Newton's method fails the start is the
/// value, its vector the inverse iteration's at the start, or where that fails too (a shifted matrix exactly singular twice over) the right singular vector
/// of `A - z I` for its least singular value.
pub(crate) fn refine_pair(
    a: &DMatrix<f64>,
    z0: Complex<f64>,
    spacing: f64,
    rounding: f64,
) -> Eigenpair {
    let n = a.nrows();
    let fallback = |z: Complex<f64>| Eigenpair {
        value: z,
        vector: inverse_iteration(a, z).unwrap_or_else(|| null_vector(a, z)),
        error: bound(a, z, rounding).unwrap_or(f64::INFINITY),
    };
    let Some(mut x) = inverse_iteration(a, z0) else {
        return fallback(z0);
    };
    let mut z = z0;
    let mut last_step = f64::INFINITY;
    for _ in 0..12 {
        let j = largest_entry(&x);
        let scale = x[j];
        x /= scale;
        let r = residual(a, z, &x);
        // (A - z I) dx - dz x = -r with dx_j = 0: column j carries -x instead.
        let mut m = shifted(a, z);
        for i in 0..n {
            m[(i, j)] = -x[i];
        }
        let Some(step) = m.lu().solve(&(-r)) else {
            break;
        };
        let dz = step[j];
        for i in (0..n).filter(|&i| i != j) {
            x[i] += step[i];
        }
        z += dz;
        let size = dz.norm();
        if size <= 2.0 * f64::EPSILON * z.norm() || size >= last_step {
            break;
        }
        last_step = size;
    }
    // Newton may not leave the start's neighbourhood: within a tenth of the distance to the
    // nearest other eigenvalue estimate (else it found another root).
    let finite = x.iter().all(|v| v.re.is_finite() && v.im.is_finite());
    if !(z.re.is_finite() && z.im.is_finite() && finite) || (z - z0).norm() > 0.1 * spacing {
        return fallback(z0);
    }
    match bound(a, z, rounding) {
        Some(error) => {
            let j = largest_entry(&x);
            let scale = x[j];
            x /= scale;
            Eigenpair {
                value: z,
                vector: x,
                error,
            }
        }
        None => fallback(z0),
    }
}

/// The index of the entry of largest modulus.
fn largest_entry(x: &DVector<Complex<f64>>) -> usize {
    (0..x.len())
        .max_by(|&p, &q| x[p].norm().total_cmp(&x[q].norm()))
        .unwrap_or(0)
}

/// The right singular vector of `A - z I` for its least singular value (scaled to largest
/// entry 1), at most [`schur_iterations`] sweeps; the first unit vector if the decomposition
/// does not converge.
fn null_vector(a: &DMatrix<f64>, z: Complex<f64>) -> DVector<Complex<f64>> {
    let n = a.nrows();
    let mut unit = DVector::from_element(n, Complex::new(0.0, 0.0));
    if n > 0 {
        unit[0] = Complex::new(1.0, 0.0);
    }
    let Some(svd) = nalgebra::linalg::SVD::try_new(
        shifted(a, z),
        false,
        true,
        f64::EPSILON,
        schur_iterations(n),
    ) else {
        return unit;
    };
    let (Some(v_t), values) = (svd.v_t, svd.singular_values) else {
        return unit;
    };
    let least = (0..values.len())
        .min_by(|&p, &q| values[p].total_cmp(&values[q]))
        .unwrap_or(0);
    // The rows of V^H are the conjugated right singular vectors.
    let mut x = DVector::from_fn(n, |i, _| v_t[(least, i)].conj());
    let big = x[largest_entry(&x)];
    if big.norm() > 0.0 && big.re.is_finite() && big.im.is_finite() {
        x /= big;
        x
    } else {
        unit
    }
}

/// The first-order error bound of an eigenvalue `z` of `a` against rounding of relative size
/// `rounding` (dimensionless) in every entry of `a` and in the residual: with right and left
/// eigenvectors `x`, `y`, `|dz| <= rounding |y|^T (|A| + |z| I) |x| / |y^T x|` (in the units
/// of `z`); `None` when an eigenvector is not found or `y^T x = 0`.
pub(crate) fn bound(a: &DMatrix<f64>, z: Complex<f64>, rounding: f64) -> Option<f64> {
    let x = inverse_iteration(a, z)?;
    let y = inverse_iteration(&a.transpose(), z)?;
    let n = a.nrows();
    let mut weighted = 0.0;
    for i in 0..n {
        let mut row = z.norm() * x[i].norm();
        for j in 0..n {
            row += a[(i, j)].abs() * x[j].norm();
        }
        weighted += y[i].norm() * row;
    }
    // y^T x (not y^H x): for a real matrix the left eigenvector of A for z solves
    // A^T y = z y, and the eigenvalue's derivative is y^T dA x / y^T x.
    let overlap = y
        .iter()
        .zip(x.iter())
        .map(|(u, v)| u * v)
        .sum::<Complex<f64>>()
        .norm();
    (overlap > 0.0).then(|| rounding * weighted / overlap)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stalling_schur_iteration_stops_at_lapacks_bound() {
        // A cyclic permutation (eigenvalues the 12th roots of unity) stalls a Francis
        // double-shift iteration without exceptional shifts: it must end at 30 max(10, n)
        // iterations, not run on.
        let n = 12;
        let mut cycle = DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            cycle[((i + 1) % n, i)] = 1.0;
        }
        match schur_eigenvalues(cycle, "the cyclic permutation") {
            Err(Error::NotConverged { iterations, .. }) => assert_eq!(iterations, 360),
            other => panic!("expected the iteration to stop at its bound, got {other:?}"),
        }
    }

    /// A non-normal 3x3 matrix with entries of very different sizes and the eigenvalues
    /// 1, 2 and 3: `T D T^-1` for an upper triangular `T` with unit diagonal.
    fn graded() -> DMatrix<f64> {
        let t = DMatrix::from_row_slice(3, 3, &[1.0, 1e4, 0.0, 0.0, 1.0, 1e-4, 0.0, 0.0, 1.0]);
        let d = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 2.0, 3.0]));
        let t_inv = t.clone().try_inverse().unwrap();
        t * d * t_inv
    }

    #[test]
    fn balancing_scales_by_powers_of_two_and_keeps_the_eigenvalues() {
        let a = graded();
        let (b, s) = balance_with_scaling(a.clone());
        // Diagonal similarity: the diagonal is unchanged and each entry is scaled by a power
        // of two, b_ij = a_ij s_j / s_i, so the products of symmetric pairs are unchanged.
        for i in 0..3 {
            assert_eq!(b[(i, i)], a[(i, i)]);
            for j in 0..3 {
                if a[(i, j)] != 0.0 {
                    let ratio = b[(i, j)] / a[(i, j)];
                    assert_eq!(ratio, 2f64.powi(ratio.log2().round() as i32), "{ratio}");
                    assert_eq!(b[(i, j)] * b[(j, i)], a[(i, j)] * a[(j, i)]);
                    assert_eq!(b[(i, j)], a[(i, j)] * s[j] / s[i]);
                }
            }
        }
        assert!(b.norm() < a.norm(), "{} vs {}", b.norm(), a.norm());
        let mut z = schur_eigenvalues(b, "the graded matrix").unwrap();
        z.sort_by(|p, q| p.re.total_cmp(&q.re));
        for (z, exact) in z.iter().zip([1.0, 2.0, 3.0]) {
            assert!((z - Complex::new(exact, 0.0)).norm() < 1e-9, "{z}");
        }
    }

    #[test]
    fn refinement_reaches_the_eigenvalue_within_its_bound() {
        let a = balance_with_scaling(graded()).0;
        let rounding = 8.0 * 5.0 * f64::EPSILON;
        for exact in [1.0, 2.0, 3.0] {
            let start = Complex::new(exact * (1.0 + 1e-7), 1e-9);
            let pair = refine_pair(&a, start, 1.0, rounding);
            let (z, error) = (pair.value, pair.error);
            // The eigenvector: (A - z I) x = 0 to rounding, x of largest entry 1.
            let residual = residual(&a, z, &pair.vector).norm();
            assert!(
                residual < 1e-12 * a.norm(),
                "{exact}: residual {residual:e}"
            );
            assert_eq!(
                pair.vector[largest_entry(&pair.vector)],
                Complex::new(1.0, 0.0)
            );
            let miss = (z - Complex::new(exact, 0.0)).norm();
            assert!(miss <= error, "{exact}: off by {miss:e}, bound {error:e}");
            // The bound is a rounding bound: a few hundred eps here, not a loose figure.
            assert!(error < 1e-11, "{exact}: bound {error:e}");
        }
        // A start nearer another eigenvalue than a tenth of the spacing is not moved.
        let pair = refine_pair(&a, Complex::new(1.5, 0.0), 0.1, rounding);
        assert_eq!(pair.value, Complex::new(1.5, 0.0), "{pair:?}");
    }
}
