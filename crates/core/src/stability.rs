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

use nalgebra::{Complex, DMatrix, DVector, Matrix3, Vector3};

pub mod modes;

use crate::equilibria::Equilibrium;
use crate::error::{Error, Result};
use crate::model::deviation::extension_from_reference;
use crate::model::rotating::RotatingRelative;
use crate::model::{Model, Rotating};
use crate::params::Params;
use crate::physics::{Dual, Link, Real, Satellite, Symmetry, Vec3};
use crate::state::FlatState;
pub use modes::{Eigenvectors, ModeName, ModeRate, RateStatus};

pub use crate::state::Matrix12;

/// The Jacobian `d f / d y` (units of 1/s and 1/s^2 by block) of the rotating-frame
/// equations (20) ([`crate::model::Rotating`]) at any state `y = [r1, r2, v1, v2]` (m, m/s) for
/// the frame rate `omega` (rad/s): [`Model::jacobian`] of the rotating formulation, from its
/// right-hand side on dual numbers.
///
/// At an equilibrium of a stiff spring the tension `F` computed here from the absolute
/// positions carries an error of about `k eps |r|` (as large as `F` itself from `k ~ 1e4`
/// kg/s^2 at 7000 km); [`stability`] therefore does not use this matrix but linearises in the
/// equilibrium's own separation and extension.
pub fn jacobian(params: &Params, omega: f64, y: &FlatState) -> Matrix12 {
    Rotating::new(*params, omega).jacobian(0.0, y)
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

/// The stationary motion `eq` in the coordinates of the stability analysis, over any scalar:
/// the centre of mass `R` and the separation's rate in the rotating frame, the separation's
/// deviation `q` in its own axes `T` (stretch first), velocities over `w`, time in `1/w`.
struct Linearised<'a> {
    satellite: &'a Satellite<f64>,
    eq: &'a Equilibrium,
    axes: Matrix3<f64>,
}

impl Linearised<'_> {
    /// `dx/dtau` at `x = [dR, q, dR'/w, q'/w]` (the derivative of the deviation from `eq`,
    /// time in units of `1/w`): the rotating-frame equations (20) in these variables, the
    /// separation's link force in its own axes from the equilibrium's extension (so that a
    /// stiff link's stiffness sits in the stretch entries alone).
    fn rhs<S: Real>(&self, x: &[S; 12]) -> [S; 12] {
        let lift = |v: f64| S::constant(v);
        let satellite = self.satellite.map(lift);
        let w = lift(self.eq.omega());
        let axes: [[S; 3]; 3] =
            std::array::from_fn(|i| std::array::from_fn(|j| lift(self.axes[(i, j)])));
        let to_frame = |q: &Vec3<S>| {
            Vec3(std::array::from_fn(|i| {
                axes[i][0] * q.0[0] + axes[i][1] * q.0[1] + axes[i][2] * q.0[2]
            }))
        };
        let to_axes = |v: &Vec3<S>| {
            Vec3(std::array::from_fn(|j| {
                axes[0][j] * v.0[0] + axes[1][j] * v.0[1] + axes[2][j] * v.0[2]
            }))
        };
        let (d_r, q) = (Vec3::at(x, 0), Vec3::at(x, 3));
        let (u, u_q) = (Vec3::at(x, 6), Vec3::at(x, 9));
        let com = Vec3::from_vector(&self.eq.com()).map(lift) + d_r;
        let d = Vec3::from_vector(&self.eq.separation_vector()).map(lift) + to_frame(&q);
        let com_velocity = u.scale(w);
        let d_dot = to_frame(&u_q).scale(w);
        // The separation in its own axes: (|d_eq|, 0, 0) + q, its extension from the
        // equilibrium's.
        let zero = S::constant(0.0);
        let d_eq_axes = Vec3::new(lift(self.eq.separation()), zero, zero);
        let extension = extension_from_reference(
            lift(self.eq.extension()),
            satellite.link.natural_length(),
            &d_eq_axes,
            &q,
        );
        let accelerations = RotatingRelative::at(
            &satellite,
            w,
            &com,
            &com_velocity,
            &d,
            &d_dot,
            &(d_eq_axes + q),
            &u_q.scale(w),
            extension,
        );
        let com_accel = accelerations.com;
        let d_accel = to_axes(&accelerations.separation) + accelerations.link;
        let w2 = w * w;
        let mut out = [zero; 12];
        u.put(&mut out, 0);
        u_q.put(&mut out, 3);
        (com_accel.scale(w2.recip())).put(&mut out, 6);
        (d_accel.scale(w2.recip())).put(&mut out, 9);
        out
    }

    /// The angular momentum about the planet's centre, `M R x (V + w z^ x R) + m_red d x
    /// (d' + w z^ x d)` (rotating-frame components, kg m^2/s), at `x`.
    fn angular_momentum<S: Real>(&self, x: &[S; 12]) -> Vec3<S> {
        let lift = |v: f64| S::constant(v);
        let m = &self.satellite.masses;
        let (total, reduced) = (lift(m.m1 + m.m2), lift(m.m1 * m.m2 / (m.m1 + m.m2)));
        let w = lift(self.eq.omega());
        let axes: [[S; 3]; 3] =
            std::array::from_fn(|i| std::array::from_fn(|j| lift(self.axes[(i, j)])));
        let to_frame = |q: &Vec3<S>| {
            Vec3(std::array::from_fn(|i| {
                axes[i][0] * q.0[0] + axes[i][1] * q.0[1] + axes[i][2] * q.0[2]
            }))
        };
        let z = Vec3::new(lift(0.0), lift(0.0), lift(1.0));
        let com = Vec3::from_vector(&self.eq.com()).map(lift) + Vec3::at(x, 0);
        let d =
            Vec3::from_vector(&self.eq.separation_vector()).map(lift) + to_frame(&Vec3::at(x, 3));
        let com_velocity = Vec3::at(x, 6).scale(w) + z.cross(&com).scale(w);
        let d_dot = to_frame(&Vec3::at(x, 9)).scale(w) + z.cross(&d).scale(w);
        com.cross(&com_velocity).scale(total) + d.cross(&d_dot).scale(reduced)
    }
}

fn linearise(p: &Params, eq: &Equilibrium) -> Linearisation {
    let satellite = Satellite::new(p);
    let com = eq.com();
    let d = eq.separation_vector();
    let t = separation_axes(&d);
    let at = Linearised {
        satellite: &satellite,
        eq,
        axes: t,
    };
    let seeded: [Dual<f64, 12>; 12] = std::array::from_fn(|i| Dual::variable(0.0, i));
    let rates = at.rhs(&seeded);
    let a = DMatrix::from_fn(12, 12, |row, column| rates[row].eps[column]);
    // The conserved components of the angular momentum: all three in a spherical field, the
    // axial one in an axisymmetric field.
    let momentum = at.angular_momentum(&seeded);
    let conserved: &[usize] = match satellite.capabilities().symmetry {
        Symmetry::Spherical => &[0, 1, 2],
        Symmetry::Axial => &[2],
    };
    let g = DMatrix::from_fn(conserved.len(), 12, |row, column| {
        momentum.0[conserved[row]].eps[column]
    });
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
