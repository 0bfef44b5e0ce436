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
//! # Accuracy for stiff springs
//! The spring's mode has frequency `w_s = sqrt(k/m_red)`, up to `1.3e7 w` for `k = 1e9`,
//! while the librations are of order `w`. [`stability`] keeps every mode to full precision:
//! - **Coordinates.** The centre of mass `R` and the separation `d = r1 - r2`, the latter in
//!   its own axes `(e_d, e_a, e_b)` (stretch first), positions in m, velocities over `w`,
//!   time in `1/w`. The tension `F = k e / |d|` comes from [`Equilibrium::extension`]: from
//!   the absolute positions (as [`jacobian`] must) `|d| - l` carries an error `eps |r| ~ 1e-9`
//!   m, which times `k` is the whole tension at `k = 1e4`. The
//!   stiffness `k/m_red` then sits in one entry (stretch row, stretch column); the tidal
//!   couplings of `R` and `d` are of relative size `|d|/|R|`.
//! - **Neutral modes by elimination.** Three centre-of-mass coordinates (complete pivoting
//!   on `G`) are solved for from `G x = 0`, and one (the largest component of `v_z`) is set
//!   to zero: the induced 8x8 map keeps the separation's rows as they were (an orthonormal
//!   projection would smear the stiff entry over every row).
//! - **Balancing, Schur, Newton.** The 8x8 matrix `A` is balanced (Parlett-Reinsch, radix 2,
//!   exact); its Schur form (of each block, where it splits exactly: [`modes`]) gives
//!   starting values, good to `eps |A| ~ eps w_s`; each eigenpair
//!   is then refined by Newton's method on `(A - z I) x = 0`. The residual's entry `i` is
//!   rounded by at most `(n + 1) eps ((|A| + |z|) |x|)_i`: for a libration the stretch
//!   component of `x` is `O(w^2/w_s^2)`, so the stiff entry contributes `O(1)` and the
//!   fixed point is accurate to `eps` relative, as for the spring mode itself.
//!
//! **Error bound.** To first order, rounding of relative size `delta` in every entry of `A`
//! and of the residual moves an eigenvalue by at most
//! `|dz| <= delta |y|^T (|A| + |z| I) |x| / |y^T x|` (right and left eigenvectors `x`, `y`).
//! Each mode's [`Mode::tolerance`] is that bound with `delta = 8 (n + 2) eps` (each entry
//! comes out of about a dozen roundings, the residual adds `n + 1`), times `w`;
//! tests/equilibria_stiff.rs holds every mode within it against the exact characteristic
//! polynomials of the radial family, `k = 1e-4..1e9`.
//!
//! **Classification.** A mode is growing (damped) when its real part exceeds (is below minus)
//! its own tolerance, so a friction that damps the stretch at `mu / (2 m_red)` is detected for
//! `mu > ~320 eps m_red w_s` (5e-9 kg/s at `k = 1e9`, default masses). The verdict is unstable
//! when a mode grows; [`Stability::tolerance`] is the largest mode tolerance.
//! The full spectrum [`Stability::eigenvalues`] is the eight refined modes and the orbit's
//! four exact eigenvalues; [`modes`] gives their eigenvectors, names and per-mode rates.

use nalgebra::{Complex, DMatrix, DVector, Matrix3, SMatrix, Vector3};

pub mod modes;

use crate::equilibria::Equilibrium;
use crate::error::{Error, Result};
use crate::params::Params;
use crate::state::{FlatState, vec3_at};
pub use modes::{Eigenvectors, ModeName, ModeRate, RateStatus};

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
///
/// At an equilibrium of a stiff spring the tension `F` computed here from the absolute
/// positions carries an error of about `k eps |r|` (as large as `F` itself from `k ~ 1e4`
/// kg/s^2 at 7000 km); [`stability`] therefore does not use this matrix but builds its own
/// from the equilibrium's separation and extension.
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
    /// At least one mode grows: an eigenvalue's real part exceeds its tolerance.
    Unstable,
    /// Every mode's eigenvalue has real part at most the tolerance: no mode grows
    /// exponentially (a linear statement; nonlinear stability is not decided).
    SpectrallyStable,
}

impl Verdict {
    /// Every verdict, in the order of the enum.
    pub const ALL: [Self; 2] = [Self::Unstable, Self::SpectrallyStable];

    /// The verdict's name, as in messages and in Python: `unstable`, `spectrally_stable`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Unstable => "unstable",
            Self::SpectrallyStable => "spectrally_stable",
        }
    }
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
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

impl ModeClass {
    /// Every class, in the order of the enum.
    pub const ALL: [Self; 3] = [Self::Growing, Self::Neutral, Self::Damped];

    /// The class's name, as in messages and in Python: `growing`, `neutral`, `damped`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Growing => "growing",
            Self::Neutral => "neutral",
            Self::Damped => "damped",
        }
    }
}

impl std::fmt::Display for ModeClass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One mode of the linearised motion (the orbit's own neutral modes excluded).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// The eigenvalue `lambda`, 1/s: the mode goes as `exp(lambda t)`.
    pub eigenvalue: Complex<f64>,
    /// Growing, neutral or damped.
    pub class: ModeClass,
    /// The bound on the rounding error of [`Mode::eigenvalue`], 1/s (module documentation):
    /// the real part is judged against it.
    pub tolerance: f64,
    /// The part of the satellite it moves, from its eigenvector ([`modes`]).
    pub name: ModeName,
}

/// The linear stability of a stationary motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Stability {
    /// All 12 eigenvalues of the Jacobian of eq. (20) at the equilibrium, 1/s: the 8
    /// [`Stability::modes`] and the orbit's 4 [`Stability::orbit_eigenvalues`] (exact),
    /// sorted by real part, then imaginary part (the two zeros in the order of their columns
    /// in [`Stability::eigenvectors`]).
    pub eigenvalues: Vec<Complex<f64>>,
    /// The rounding-error bound of each of [`Stability::eigenvalues`], 1/s: the mode's
    /// [`Mode::tolerance`], `0.0` for the orbit's four (exact by the planet's symmetry, not
    /// computed).
    pub eigenvalue_tolerances: Vec<f64>,
    /// The eigenvectors, column `j` for `eigenvalues[j]`, in the coordinates
    /// `[dR, dd, dR', dd']` of the rotating frame (m, m/s); the second zero's column is the
    /// Jordan block's generalised vector ([`modes`]).
    pub eigenvectors: Eigenvectors,
    /// The name of each of [`Stability::eigenvalues`], from its eigenvector ([`modes`]): the
    /// orbit's four and the epicycle are [`ModeName::Orbit`].
    pub mode_names: Vec<ModeName>,
    /// The share of its name in each eigenvector's mass-weighted norm
    /// `M |dR|^2 + m_red |dd|^2` (between 0 and 1; near 1/2 the name is ambiguous).
    pub mode_shares: Vec<f64>,
    /// The in-plane libration's frequency and rate ([`modes`]); `None` for the orbit-normal
    /// family, which has no pitch.
    pub pitch: Option<ModeRate>,
    /// The out-of-plane libration's frequency and rate ([`modes`]).
    pub roll: Option<ModeRate>,
    /// The spring's frequency and rate ([`modes`]).
    pub stretch: Option<ModeRate>,
    /// The 8 modes left when the orbit's neutral modes are removed (see the module's
    /// documentation), sorted by real part, largest first.
    pub modes: Vec<Mode>,
    /// The orbit's neutral eigenvalues that were removed, exactly: `0, 0, +i w, -i w` (1/s).
    pub orbit_eigenvalues: [Complex<f64>; 4],
    /// The largest real part among [`Stability::modes`], 1/s: the growth rate when unstable.
    pub growth_rate: f64,
    /// The slowest decay rate among the damped modes, 1/s (positive): the least `-Re lambda`
    /// over the modes of class [`ModeClass::Damped`], so a perturbation of the damped modes
    /// dies out as `exp(-decay_rate t)` at the slowest; `0.0` when no mode is damped.
    /// Friction also damps the centre of mass's epicycle (frequency `w`), through the tidal
    /// coupling, at about `(|d|/|R|)^2 mu / m_red`: where that exceeds its tolerance (soft
    /// springs, large separations) it is the slowest damped mode, at the level of rounding
    /// for most: the libration's damping is [`Stability::pitch`]'s. Without friction, a
    /// growing mode's mirror `-lambda` counts as damped.
    pub decay_rate: f64,
    /// The number of modes that are neither growing nor damped ([`ModeClass::Neutral`],
    /// eigenvalues counted one by one), the orbit's own neutral modes excluded: 8 for a
    /// spectrally stable motion without friction.
    pub n_neutral: usize,
    /// The largest of the modes' [`Mode::tolerance`], 1/s: a first-order bound on the
    /// rounding error of every mode's eigenvalue (module documentation).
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

/// What the stability analysis's Schur decompositions name in their error.
const JACOBIAN_SCHUR: &str = "Schur decomposition of the Jacobian";

/// The relative rounding of the reduced matrix's entries, in units of `(n + 2) eps`: each
/// entry comes out of at most a dozen roundings (the gravity gradients, the frame change to
/// the separation's axes, the elimination of the neutral modes), the residual adds `n + 1`.
const ENTRY_ROUNDING: f64 = 8.0;

/// The linearisation in centre-of-mass and separation coordinates, time unit `1/w`.
struct Linearisation {
    /// The 12x12 matrix of `x = [dR, dq, dR'/w, dq'/w]` (see the module documentation).
    a: DMatrix<f64>,
    /// The three rows `dL/dx` (any scale).
    g: DMatrix<f64>,
    /// The rotation generator about `Oz` in these coordinates.
    vz: DVector<f64>,
}

/// Orthonormal axes of the separation: `e_d = d/|d|` first, then `e_a` (along `z^ x e_d` when
/// that is well defined, along the orbit in the radial family), then `e_b = e_d x e_a`.
fn separation_axes(d: &Vector3<f64>) -> Matrix3<f64> {
    let e_d = d.normalize();
    let turned = Vector3::z().cross(&e_d);
    let e_a = if turned.norm() > 0.5 {
        turned.normalize()
    } else {
        // The coordinate axis least aligned with e_d, made orthogonal to it.
        let i = (0..3)
            .min_by(|&p, &q| e_d[p].abs().total_cmp(&e_d[q].abs()))
            .unwrap_or(0);
        let mut axis = Vector3::zeros();
        axis[i] = 1.0;
        (axis - e_d * e_d.dot(&axis)).normalize()
    };
    let e_b = e_d.cross(&e_a);
    Matrix3::from_columns(&[e_d, e_a, e_b])
}

fn linearise(p: &Params, eq: &Equilibrium) -> Linearisation {
    let w = eq.omega();
    let total = p.total_mass();
    let m_red = p.reduced_mass();
    let (fraction1, fraction2) = (p.m1 / total, p.m2 / total);
    let com = eq.com();
    let d = eq.separation_vector();
    let rho = eq.separation();
    let r1 = com + fraction2 * d;
    let r2 = com - fraction1 * d;
    let gradient = |r: &Vector3<f64>| {
        let n2 = r.norm_squared();
        let n = n2.sqrt();
        -p.gm / (n2 * n) * (Matrix3::identity() - 3.0 / n2 * r * r.transpose())
    };
    let (g1, g2) = (gradient(&r1), gradient(&r2));
    let t = separation_axes(&d);
    let frame = Matrix3::from_diagonal(&Vector3::new(w * w, w * w, 0.0));
    let coriolis = Matrix3::new(0.0, 2.0 * w, 0.0, -2.0 * w, 0.0, 0.0, 0.0, 0.0, 0.0);
    // The spring and friction in the separation's axes: F = k e / rho from the extension
    // itself; the stiffness along d is F + k l / rho (= k); the friction acts along d only.
    let tension = p.k * eq.extension() / rho;
    let spring = Matrix3::from_diagonal(&Vector3::new(tension + p.k * p.l / rho, tension, tension));
    let friction = Matrix3::from_diagonal(&Vector3::new(p.mu, 0.0, 0.0));
    let tidal = g1 - g2;
    let blocks: [(usize, usize, Matrix3<f64>); 6] = [
        // With the mass fractions c1 = m1/M, c2 = m2/M:
        // dR'' = (frame + c1 G1 + c2 G2) dR + c1 c2 (G1 - G2) T dq + Coriolis dR'
        (6, 0, frame + fraction1 * g1 + fraction2 * g2),
        (6, 3, fraction1 * fraction2 * tidal * t),
        (6, 6, coriolis),
        // dq'' = T^T (G1 - G2) dR + T^T (frame + c2 G1 + c1 G2) T dq - spring dq / m_red
        //        + (T^T Coriolis T - friction / m_red) dq'
        (9, 0, t.transpose() * tidal),
        (
            9,
            3,
            t.transpose() * (frame + fraction2 * g1 + fraction1 * g2) * t - spring / m_red,
        ),
        (9, 9, t.transpose() * coriolis * t - friction / m_red),
    ];
    let mut a = DMatrix::zeros(12, 12);
    for i in 0..6 {
        a[(i, i + 6)] = 1.0;
    }
    for (row, col, block) in blocks {
        // Units of 1/w: accelerations over w^2, velocities in units of w.
        let scale = if col < 6 { 1.0 / (w * w) } else { 1.0 / w };
        for i in 0..3 {
            for j in 0..3 {
                a[(row + i, col + j)] = block[(i, j)] * scale;
            }
        }
    }
    // L = M R x (V + w z^ x R) + m_red d x (d' + w z^ x d); at V = d' = 0,
    // dL/dr = w m [[-z, 0, -x], [0, -z, -y], [2x, 2y, 0]] and dL/dv = m [r]x.
    let dl_dr = |r: &Vector3<f64>, m: f64| {
        w * m * Matrix3::new(-r.z, 0.0, -r.x, 0.0, -r.z, -r.y, 2.0 * r.x, 2.0 * r.y, 0.0)
    };
    let g_blocks = [
        (0, dl_dr(&com, total)),
        (3, dl_dr(&d, m_red) * t),
        (6, total * com.cross_matrix() * w),
        (9, m_red * d.cross_matrix() * t * w),
    ];
    let mut g = DMatrix::zeros(3, 12);
    for (col, block) in g_blocks {
        for i in 0..3 {
            for j in 0..3 {
                g[(i, col + j)] = block[(i, j)];
            }
        }
    }
    let mut vz = DVector::zeros(12);
    let turned_com = Vector3::z().cross(&com);
    let turned_d = t.transpose() * Vector3::z().cross(&d);
    for i in 0..3 {
        vz[i] = turned_com[i];
        vz[3 + i] = turned_d[i];
    }
    Linearisation { a, g, vz }
}

/// The largest residual of eq. (20) that [`stability`] accepts for its equilibrium, relative
/// to the largest term of the equation ([`crate::equilibria::Residuals`]'s `com` and
/// `separation` figures): a hundred times the bound that the three families' own
/// equilibria are tested against (1e-12, about 4500 eps: the rounding of the residual's own
/// terms). An equilibrium of other parameters misses by the relative change of the forces
/// that the change of parameters brings.
pub const EQUILIBRIUM_RESIDUAL_LIMIT: f64 = 1e-10;

/// Refuses an `eq` that is not a stationary motion of `params` (for example one computed
/// with other parameters): its residuals must be within [`EQUILIBRIUM_RESIDUAL_LIMIT`].
fn check_equilibrium(params: &Params, eq: &Equilibrium) -> Result<()> {
    let finite = eq
        .com()
        .iter()
        .chain(eq.separation_vector().iter())
        .chain([eq.separation(), eq.extension()].iter())
        .all(|v| v.is_finite());
    if !finite || eq.separation_vector().norm_squared() == 0.0 || eq.com().norm_squared() == 0.0 {
        return Err(Error::InvalidState {
            name: "eq".into(),
            rule: "its centre of mass and separation must be finite and not zero".into(),
        });
    }
    let residuals = eq.residuals(params);
    let worst = residuals.com.max(residuals.separation);
    // NaN fails the test as well.
    if residuals.com <= EQUILIBRIUM_RESIDUAL_LIMIT
        && residuals.separation <= EQUILIBRIUM_RESIDUAL_LIMIT
    {
        return Ok(());
    }
    let worst = if residuals.com.is_nan() || residuals.separation.is_nan() {
        f64::NAN
    } else {
        worst
    };
    Err(Error::InvalidState {
        name: "eq".into(),
        rule: format!(
            "is not a stationary motion of these parameters: its residual in eq. (20) is {worst:?} \
             of the largest force (at most {EQUILIBRIUM_RESIDUAL_LIMIT:?} for one computed with \
             them); compute it with the same parameters"
        ),
    })
}

/// Refuses a linearisation with a non-finite entry, naming the input whose scale overflows:
/// the spring's rate `k/m_red` or the friction's `mu/m_red` over `w^2`, or gravity's.
fn check_linearisation(params: &Params, eq: &Equilibrium, lin: &Linearisation) -> Result<()> {
    if lin.a.iter().chain(lin.g.iter()).all(|v| v.is_finite()) {
        return Ok(());
    }
    let w2 = eq.omega() * eq.omega();
    let m_red = params.reduced_mass();
    let (name, value, rule) = if !(params.k / m_red / w2).is_finite() {
        (
            "k",
            params.k,
            "the spring's rate k/m_red over the orbital rate squared overflows the range of \
             doubles: this motion's linearisation cannot be computed",
        )
    } else if !(params.mu / m_red / eq.omega()).is_finite() {
        (
            "mu",
            params.mu,
            "the friction's rate mu/m_red over the orbital rate overflows the range of doubles: \
             this motion's linearisation cannot be computed",
        )
    } else {
        (
            "gm",
            params.gm,
            "the gravity gradient over the orbital rate squared overflows the range of doubles: \
             this motion's linearisation cannot be computed",
        )
    };
    Err(Error::InvalidParameter { name, value, rule })
}

/// The linear stability of the stationary motion `eq` (computed with `params`): the
/// linearisation of eq. (20) at it in centre-of-mass and separation coordinates, the
/// eigenvalues of the map it induces once the orbit's neutral modes are removed, each refined
/// and given an error bound (module documentation), and the verdict.
///
/// # Examples
/// ```
/// use springsat::{Error, ModeName, Params, RateStatus, Verdict, along_track, radial, stability};
///
/// let p = Params::default();
/// let s3 = radial(&p, 7_000_002.0)?;
/// let st3 = stability(&p, &s3)?;
/// assert_eq!(st3.verdict, Verdict::SpectrallyStable);
/// // Each eigenvalue is named from its eigenvector; the roll librates at twice the rate.
/// assert_eq!(st3.mode_names.iter().filter(|&&n| n == ModeName::Roll).count(), 2);
/// let roll = st3.roll.expect("the radial motion has a roll");
/// assert!((roll.frequency / s3.omega() - 2.0).abs() < 1e-6);
/// assert_eq!(roll.status, RateStatus::ExactlyNeutral);
/// let s1 = along_track(&p, 7.0e6)?;
/// let st = stability(&p, &s1)?;
/// assert_eq!(st.verdict, Verdict::Unstable);
/// println!("along the track the pitch grows at {:.2} w", st.growth_rate / s1.omega());
/// // An equilibrium of other parameters is refused.
/// let stiff = Params { k: 0.07, ..p };
/// assert!(matches!(stability(&stiff, &s3), Err(Error::InvalidState { .. })));
/// # Ok::<(), Error>(())
/// ```
///
/// # Errors
/// - [`Error::InvalidParameter`] for invalid `params`, or naming the parameter whose rate
///   overflows the linearisation (`k` near `1e308`).
/// - [`Error::InvalidState`] naming `eq` when it is not a stationary motion of `params`
///   (residuals above [`EQUILIBRIUM_RESIDUAL_LIMIT`]: an equilibrium of other parameters).
/// - [`Error::NotConverged`] if an eigenvalue computation fails.
pub fn stability(params: &Params, eq: &Equilibrium) -> Result<Stability> {
    params.validate()?;
    let p = params;
    let w = eq.omega();
    if !(w.is_finite() && w > 0.0) {
        return Err(Error::InvalidParameter {
            name: "eq.omega",
            value: w,
            rule: "must be a positive finite number",
        });
    }
    check_equilibrium(p, eq)?;
    let lin = linearise(p, eq);
    check_linearisation(p, eq, &lin)?;
    let analysis = modes::analyse(p, eq, &lin)?;
    let modes = analysis.modes;
    let growth_rate = modes
        .iter()
        .map(|m| m.eigenvalue.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let decay_rate = modes
        .iter()
        .filter(|m| m.class == ModeClass::Damped)
        .map(|m| -m.eigenvalue.re)
        .reduce(f64::min)
        .unwrap_or(0.0);
    let n_neutral = modes
        .iter()
        .filter(|m| m.class == ModeClass::Neutral)
        .count();
    let tolerance = modes.iter().map(|m| m.tolerance).fold(0.0, f64::max);
    let stable = modes.iter().all(|m| m.class != ModeClass::Growing);
    Ok(Stability {
        eigenvalues: analysis.eigenvalues,
        eigenvalue_tolerances: analysis.tolerances,
        eigenvectors: analysis.eigenvectors,
        mode_names: analysis.names,
        mode_shares: analysis.shares,
        pitch: analysis.pitch,
        roll: analysis.roll,
        stretch: analysis.stretch,
        modes,
        orbit_eigenvalues: [
            Complex::new(0.0, 0.0),
            Complex::new(0.0, 0.0),
            Complex::new(0.0, w),
            Complex::new(0.0, -w),
        ],
        growth_rate,
        decay_rate,
        n_neutral,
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
