//! The modes of a stationary motion by name: eigenvectors, physical names and per-mode rates.
//!
//! # Eigenvectors
//! [`Stability::eigenvectors`](super::Stability::eigenvectors) has one column per entry of
//! [`Stability::eigenvalues`](super::Stability::eigenvalues), in the coordinates
//! `x = [dR, dd, dR', dd']` of the rotating frame (eq. 20, axes `x~, y~, z`): the centre of
//! mass's and the separation's displacements `dR`, `dd = dr1 - dr2` (m) and their rates in
//! the rotating frame (m/s), so that `x(t) = Re(c e^(lambda t) v)` solves the linearised
//! equations for any complex `c` (the points' displacements are `dr1 = dR + (m2/M) dd`,
//! `dr2 = dR - (m1/M) dd`). Each column's position part `(dR, dd)` has unit Euclidean norm
//! and its largest entry real and positive; the columns of a complex-conjugate pair of
//! eigenvalues are exact conjugates.
//!
//! The orbit's four eigenvalues (module documentation of [`super`]) have exact columns: for
//! the first `0` the rotation about `Oz`, `v = (z^ x R, z^ x d, 0, 0)`; for the second `0`,
//! where the Jacobian has no second eigenvector (a Jordan block), the generalised vector `g`
//! with `J g = v` and `g` orthogonal to `v` (a neighbouring circular orbit of another rate:
//! the perturbation `g` grows as `g + t v`, so `g` is in units of `v` times seconds); for
//! `+-i w` the tilt of the orbit's plane about an axis that is fixed in inertial space,
//! `(a x R, a x d, +-i w a x R, +-i w a x d)` with `a = (1, +-i, 0)`.
//!
//! The eight modes' columns come from the eigenvectors of the reduced matrix (the refined
//! Newton fixed points of [`super`]), lifted back: the three centre-of-mass coordinates that
//! the reduction solved for from `G x = 0` are computed again from it, and the component
//! along the rotation `v` that the quotient leaves open is the one for which `J x = lambda x`
//! (the reduced eigenvector is a representative with one coordinate set to zero; for a mode
//! whose eigenvalue is within its bound of zero, at a family's fold, that representative is
//! kept). Each column is therefore an eigenvector of `J` that does not change the angular
//! momentum, which is what sets the modes apart from the orbit's tilt where they share its
//! frequency.
//!
//! Where the reduced matrix splits exactly into blocks (the in-plane and the out-of-plane
//! motion of the two families whose equilibria lie in the orbit plane, by their mirror
//! symmetry `z -> -z`), each block's eigenpairs are computed from the block alone, so that
//! the along-track motion's roll and the centre of mass's epicycle, which both have the
//! orbit's frequency there, are never mixed by rounding.
//!
//! # Names
//! Each eigenvalue is named after the part of the satellite its eigenvector moves, by the
//! shares of the mass-weighted norm `m1 |dr1|^2 + m2 |dr2|^2 = M |dR|^2 + m_red |dd|^2` of
//! its position part ([`Stability::mode_shares`](super::Stability::mode_shares) holds the
//! share of the name it got):
//! - `orbit`: the centre of mass, `M |dR|^2`;
//! - `stretch`: the separation along itself, `m_red |dd . e_d|^2` (the spring);
//! - `pitch`: the separation perpendicular to itself within the orbit plane, along
//!   `z^ x e_d` (the in-plane libration, a rotation of the line about the orbit normal);
//! - `roll`: the separation perpendicular to itself and to that direction (the out-of-plane
//!   libration, a rotation of the line about an axis in the orbit plane).
//!
//! For the orbit-normal family the separation lies along the orbit normal (within 30 degrees
//! of it, as its axes are chosen): every rotation of the line is about an axis in the orbit
//! plane (the radial or the along-track direction, coupled by the Coriolis force into one
//! quadruple of eigenvalues), so both perpendicular directions are `roll` and the family has
//! no `pitch`.
//!
//! The four orbit eigenvalues are `orbit`. The eight modes are named together: two `orbit`
//! (the centre of mass's epicycle), two `pitch`, two `roll` and two `stretch` (orbit-normal:
//! two `orbit`, four `roll`, two `stretch`), each complex-conjugate pair under one name, so
//! that the sum of the shares of the names given is largest.
//!
//! Where it is ambiguous: the names follow the eigenvectors, and two modes of nearly the same
//! frequency mix. By Hill's equations for the radial motion (PHYSICS.md, section 7), a mode
//! `s` of the in-plane pair moves the separation along the track and along itself in the
//! ratio `|d_along / d_radial| = 2 n |s| / |s^2 + 3 n^2|`: for `K = k/m_red >> 3 n^2` the
//! lower mode is the pitch (near `sqrt(3) n`) and the upper the stretch; as `K` falls towards
//! `3 n^2` (the family's threshold) the lower mode's frequency goes to zero and its
//! eigenvector turns radial. At `K = 6 n^2` both modes are half and half, the names change
//! places (below it the pitch is the upper mode, about `sqrt(7) n` near the threshold), and
//! the lower mode's frequency is the orbit's `n`, so that there it also mixes with the
//! epicycle, at the coupling's relative size `|d|/|R|`. Along the track, the roll's frequency
//! is the orbit's `n` exactly (the unstressed spring exerts no torque out of the plane): only
//! the eigenvector tells it from the epicycle and the orbit's tilt, which the reduction and
//! the blocks keep apart exactly.
//!
//! # Per-mode rates
//! [`Stability::pitch`](super::Stability::pitch), `roll` and `stretch` summarise the
//! eigenvalues of one name by the one of largest real part (an overdamped pair's slower root,
//! a growing mode's growth): its frequency `|Im lambda|` (rad/s), its decay rate `-Re lambda`
//! (1/s, negative when the mode grows) and its rounding-error bound, with a [`RateStatus`]:
//! - [`RateStatus::ExactlyNeutral`]: the rate is zero by the model's symmetry: the real part
//!   lies within its bound, the eigenvalue belongs to a part of the linearisation that has no
//!   friction (without friction all of it; with friction, the out-of-plane motion of the
//!   in-plane families, on which a damper along the line exerts no force), and no other
//!   eigenvalue lies near enough to be its mirror `-conj(lambda)`: without friction the
//!   linearisation is Hamiltonian, so an eigenvalue off the imaginary axis has that mirror as
//!   another eigenvalue, and the isolation rules it out;
//! - [`RateStatus::Undetermined`]: the real part lies within its bound and no symmetry fixes
//!   it: the rate's sign is not known, and no number is given;
//! - [`RateStatus::Determined`]: the real part exceeds its bound.

use nalgebra::{Complex, DMatrix, DVector, Matrix3, SMatrix, SVector, Vector3};

use super::{ENTRY_ROUNDING, JACOBIAN_SCHUR, Linearisation, Mode, ModeClass, separation_axes};
use crate::eigen::{balance_with_scaling, refine_pair, start_values};
use crate::equilibria::Equilibrium;
use crate::error::{Error, Result};
use crate::params::Params;

/// The eigenvectors of a stationary motion's linearisation: one column per eigenvalue, 12
/// complex entries `[dR, dd, dR', dd']` in the rotating frame (m, m/s; module documentation).
pub type Eigenvectors = SMatrix<Complex<f64>, 12, 12>;

/// One column of [`Eigenvectors`].
type Column = SVector<Complex<f64>, 12>;

/// The part of the satellite a mode moves (module documentation: how the names are given).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ModeName {
    /// The centre of mass: the orbit's own modes and the epicycle.
    Orbit,
    /// The in-plane libration: the line turning about the orbit normal.
    Pitch,
    /// The out-of-plane libration: the line turning about an axis in the orbit plane.
    Roll,
    /// The spring: the separation along itself.
    Stretch,
}

impl ModeName {
    /// Every name, in the order of the enum.
    pub const ALL: [Self; 4] = [Self::Orbit, Self::Pitch, Self::Roll, Self::Stretch];

    /// The name, as in Python: `orbit`, `pitch`, `roll`, `stretch`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Orbit => "orbit",
            Self::Pitch => "pitch",
            Self::Roll => "roll",
            Self::Stretch => "stretch",
        }
    }

    const fn index(self) -> usize {
        match self {
            Self::Orbit => 0,
            Self::Pitch => 1,
            Self::Roll => 2,
            Self::Stretch => 3,
        }
    }
}

impl std::fmt::Display for ModeName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What is known of a mode's rate (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RateStatus {
    /// The real part exceeds its rounding-error bound: the rate is that number.
    Determined,
    /// The real part is within its bound and no symmetry fixes it: no number.
    Undetermined,
    /// Zero by the model's symmetry: neither damped nor growing, exactly.
    ExactlyNeutral,
}

impl RateStatus {
    /// Every status, in the order of [`RateStatus::code`].
    pub const ALL: [Self; 3] = [Self::Determined, Self::Undetermined, Self::ExactlyNeutral];

    /// The status's name, as in Python: `determined`, `undetermined`, `exactly_neutral`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Determined => "determined",
            Self::Undetermined => "undetermined",
            Self::ExactlyNeutral => "exactly_neutral",
        }
    }

    /// A small integer for arrays: 0 determined, 1 undetermined, 2 exactly neutral (the index
    /// in [`RateStatus::ALL`]).
    pub const fn code(self) -> u8 {
        match self {
            Self::Determined => 0,
            Self::Undetermined => 1,
            Self::ExactlyNeutral => 2,
        }
    }
}

impl std::fmt::Display for RateStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One named mode's frequency and rate: those of its eigenvalue of largest real part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeRate {
    /// `|Im lambda|`, rad/s (0 for an overdamped or a purely growing mode).
    pub frequency: f64,
    /// `-Re lambda`, 1/s: positive when the mode is damped, negative when it grows, `0.0`
    /// when it is [`RateStatus::ExactlyNeutral`]; `None` exactly when it is
    /// [`RateStatus::Undetermined`].
    pub decay_rate: Option<f64>,
    /// The rounding-error bound of the eigenvalue, 1/s: of the frequency and of the rate.
    pub tolerance: f64,
    /// Determined, undetermined or exactly neutral.
    pub status: RateStatus,
}

/// The reduced 8x8 matrix of [`super`] and what lifts its vectors back to the 12 coordinates.
struct Reduction {
    /// The map induced on `ker G / span(v_z)`, on the coordinates `kept`.
    matrix: DMatrix<f64>,
    /// The three centre-of-mass coordinates solved for from `G x = 0`.
    pivots: Vec<usize>,
    /// The other nine coordinates.
    free: Vec<usize>,
    /// The index in `free` of the coordinate set to zero (a centre-of-mass position).
    fixed: usize,
    /// The indices in `free` of the reduced matrix's coordinates.
    kept: Vec<usize>,
    /// `x_P = -h x_N` on `ker G` (3 x 9).
    h: DMatrix<f64>,
    /// `v_z` on `free`.
    v: Vec<f64>,
}

/// The 8x8 map induced on `ker G / span(v_z)`, by elimination rather than projection: three
/// centre-of-mass coordinates (pivots of `G`, complete pivoting) are solved for from `G x = 0`,
/// and one more (the largest component of `v_z` among the centre of mass's positions) is set
/// to zero to pick the representative of each class. The separation's rows and columns keep
/// their entries (up to the tidal coupling), so the spring's stiffness stays in one entry.
fn reduce(lin: &Linearisation) -> Reduction {
    let com_columns = [0usize, 1, 2, 6, 7, 8];
    // One row of G per conserved component of the angular momentum (the field's symmetry).
    let conserved = lin.g.nrows();
    // Complete pivoting over the centre of mass's columns of G.
    let mut g = lin.g.clone();
    let mut pivots: Vec<usize> = Vec::with_capacity(conserved);
    let mut rows: Vec<usize> = (0..conserved).collect();
    for _ in 0..conserved {
        let mut best = (0usize, 0usize, 0.0);
        for &r in &rows {
            for &c in com_columns.iter().filter(|c| !pivots.contains(c)) {
                if g[(r, c)].abs() > best.2 {
                    best = (r, c, g[(r, c)].abs());
                }
            }
        }
        let (r, c, _) = best;
        pivots.push(c);
        rows.retain(|&q| q != r);
        for &q in &rows {
            let factor = g[(q, c)] / g[(r, c)];
            for j in 0..12 {
                g[(q, j)] -= factor * g[(r, j)];
            }
        }
    }
    let free: Vec<usize> = (0..12).filter(|c| !pivots.contains(c)).collect();
    // x_P = -G_P^-1 G_N x_N.
    let g_p = DMatrix::from_fn(conserved, conserved, |i, j| lin.g[(i, pivots[j])]);
    let g_n = DMatrix::from_fn(conserved, free.len(), |i, j| lin.g[(i, free[j])]);
    let h = g_p
        .lu()
        .solve(&g_n)
        .unwrap_or_else(|| DMatrix::zeros(conserved, free.len()));
    let j_nn = DMatrix::from_fn(free.len(), free.len(), |i, j| lin.a[(free[i], free[j])]);
    let j_np = DMatrix::from_fn(free.len(), conserved, |i, j| lin.a[(free[i], pivots[j])]);
    let a_n = j_nn - j_np * &h;
    // The representative with coordinate `fixed` of v_z zero.
    let v: Vec<f64> = free.iter().map(|&c| lin.vz[c]).collect();
    let fixed = (0..free.len())
        .filter(|&i| free[i] < 3)
        .max_by(|&p, &q| v[p].abs().total_cmp(&v[q].abs()))
        .unwrap_or(0);
    let kept: Vec<usize> = (0..free.len()).filter(|&i| i != fixed).collect();
    let matrix = DMatrix::from_fn(kept.len(), kept.len(), |i, j| {
        let (r, c) = (kept[i], kept[j]);
        a_n[(r, c)] - v[r] * a_n[(fixed, c)] / v[fixed]
    });
    Reduction {
        matrix,
        pivots,
        free,
        fixed,
        kept,
        h,
        v,
    }
}

impl Reduction {
    /// The eigenvector of the 12x12 matrix `a` (scaled coordinates of [`Linearisation`]) for
    /// the reduced eigenpair `(z, x)` (`x` on `kept`, `z` in units of `w` with error bound
    /// `error`): the representative with `x_fixed = 0` in `ker G`, plus the multiple of `v_z`
    /// that makes it an eigenvector (`J x - z x = beta v_z`, `beta = x'_fixed / v_fixed`).
    fn lift(
        &self,
        x: &DVector<Complex<f64>>,
        z: Complex<f64>,
        error: f64,
        vz: &DVector<f64>,
    ) -> DVector<Complex<f64>> {
        let zero = Complex::new(0.0, 0.0);
        let mut on_free = vec![zero; self.free.len()];
        for (i, &k) in self.kept.iter().enumerate() {
            on_free[k] = x[i];
        }
        let mut full = DVector::from_element(12, zero);
        for (i, &c) in self.free.iter().enumerate() {
            full[c] = on_free[i];
        }
        for (r, &c) in self.pivots.iter().enumerate() {
            let mut sum = zero;
            for (j, value) in on_free.iter().enumerate() {
                sum += value * self.h[(r, j)];
            }
            full[c] = -sum;
        }
        // The rows of the positions are x' = v: (J x)_fixed is the velocity's entry.
        let column = self.free[self.fixed];
        if z.norm() > error {
            let beta = full[column + 6] / (z * self.v[self.fixed]);
            for i in 0..12 {
                full[i] += beta * vz[i];
            }
        }
        full
    }
}

/// The connected components of the non-zero pattern of a square matrix (an entry `(i, j)`
/// links `i` and `j`), each sorted, in the order of their smallest index: blocks that the
/// matrix keeps apart exactly.
fn blocks(a: &DMatrix<f64>) -> Vec<Vec<usize>> {
    let n = a.nrows();
    let mut label: Vec<usize> = (0..n).collect();
    // At most n passes: each pass lowers some label or stops.
    for _ in 0..n {
        let mut changed = false;
        for i in 0..n {
            for j in 0..n {
                if i != j && (a[(i, j)] != 0.0 || a[(j, i)] != 0.0) && label[j] < label[i] {
                    label[i] = label[j];
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    let mut out: Vec<Vec<usize>> = Vec::new();
    for i in 0..n {
        match out.iter_mut().find(|b| label[b[0]] == label[i]) {
            Some(block) => block.push(i),
            None => out.push(vec![i]),
        }
    }
    out
}

/// One of the eight modes before naming.
struct Raw {
    /// The eigenvalue, 1/s.
    value: Complex<f64>,
    /// Its rounding-error bound, 1/s.
    tolerance: f64,
    /// Its eigenvector in the documented coordinates, normalised.
    vector: Column,
    /// The block of the reduced matrix it came from.
    block: usize,
    /// The index of its complex conjugate among the modes (itself when real).
    partner: usize,
}

/// The documented coordinates of a vector in the scaled coordinates `[dR, dq, dR'/w, dq'/w]`
/// of [`Linearisation`] (`dq` in the separation's axes `t`).
fn physical(x: &DVector<Complex<f64>>, t: &Matrix3<f64>, w: f64) -> Column {
    let mut out = SVector::<Complex<f64>, 12>::zeros();
    for i in 0..3 {
        out[i] = x[i];
        out[6 + i] = x[6 + i] * w;
        let mut position = Complex::new(0.0, 0.0);
        let mut velocity = Complex::new(0.0, 0.0);
        for j in 0..3 {
            position += x[3 + j] * t[(i, j)];
            velocity += x[9 + j] * t[(i, j)];
        }
        out[3 + i] = position;
        out[9 + i] = velocity * w;
    }
    out
}

/// The factor that gives `x`'s position part unit norm and its largest entry a real
/// positive value (1 for a zero position part).
fn normaliser(x: &Column) -> Complex<f64> {
    let norm = (0..6).map(|i| x[i].norm_sqr()).sum::<f64>().sqrt();
    let largest = (0..6)
        .max_by(|&p, &q| x[p].norm().total_cmp(&x[q].norm()))
        .unwrap_or(0);
    let big = x[largest];
    if norm > 0.0 && big.norm() > 0.0 && norm.is_finite() {
        (big.conj() / big.norm()) / norm
    } else {
        Complex::new(1.0, 0.0)
    }
}

/// `x` normalised ([`normaliser`]), its largest position entry made exactly real.
fn normalised(x: Column) -> Column {
    let factor = normaliser(&x);
    let mut out = x * factor;
    let largest = (0..6)
        .max_by(|&p, &q| x[p].norm().total_cmp(&x[q].norm()))
        .unwrap_or(0);
    out[largest] = Complex::new(out[largest].norm(), 0.0);
    out
}

/// The geometry that names the modes.
struct Geometry {
    /// The separation's axes `(e_d, e_a, e_b)`.
    axes: Matrix3<f64>,
    /// The separation lies within 30 degrees of the orbit normal: no pitch.
    along_normal: bool,
    total: f64,
    m_red: f64,
}

impl Geometry {
    /// The shares of orbit, pitch, roll and stretch in `x`'s mass-weighted norm.
    fn shares(&self, x: &Column) -> [f64; 4] {
        let com = self.total * (0..3).map(|i| x[i].norm_sqr()).sum::<f64>();
        let mut q = [Complex::new(0.0, 0.0); 3];
        for (j, slot) in q.iter_mut().enumerate() {
            for i in 0..3 {
                *slot += x[3 + i] * self.axes[(i, j)];
            }
        }
        let [along, first, second] = q.map(|c| self.m_red * c.norm_sqr());
        let (pitch, roll) = if self.along_normal {
            (0.0, first + second)
        } else {
            (first, second)
        };
        let total = com + along + pitch + roll;
        if total > 0.0 && total.is_finite() {
            [com / total, pitch / total, roll / total, along / total]
        } else {
            [1.0, 0.0, 0.0, 0.0]
        }
    }

    /// How many of the eight modes get each name.
    fn quota(&self) -> [usize; 4] {
        if self.along_normal {
            [2, 0, 4, 2]
        } else {
            [2, 2, 2, 2]
        }
    }
}

/// The names of the groups (a conjugate pair or a real eigenvalue) that maximise the sum of
/// the shares under the quota, by a search over the assignments (at most 4^8 leaves, cut by
/// the quota); each group's largest share where no assignment meets the quota.
fn assign(groups: &[Vec<usize>], shares: &[[f64; 4]], quota: [usize; 4]) -> Vec<ModeName> {
    struct Search<'a> {
        groups: &'a [Vec<usize>],
        shares: &'a [[f64; 4]],
        left: [usize; 4],
        current: Vec<usize>,
        best: Option<(f64, Vec<usize>)>,
    }
    impl Search<'_> {
        fn run(&mut self, g: usize, score: f64) {
            if g == self.groups.len() {
                if self.left.iter().all(|&l| l == 0)
                    && self.best.as_ref().is_none_or(|(b, _)| score > *b)
                {
                    self.best = Some((score, self.current.clone()));
                }
                return;
            }
            let size = self.groups[g].len();
            for name in 0..4 {
                if self.left[name] < size {
                    continue;
                }
                let gain: f64 = self.groups[g].iter().map(|&i| self.shares[i][name]).sum();
                self.left[name] -= size;
                self.current.push(name);
                self.run(g + 1, score + gain);
                self.current.pop();
                self.left[name] += size;
            }
        }
    }
    let mut search = Search {
        groups,
        shares,
        left: quota,
        current: Vec::with_capacity(groups.len()),
        best: None,
    };
    search.run(0, 0.0);
    let choice: Vec<usize> = match search.best {
        Some((_, choice)) => choice,
        None => groups
            .iter()
            .map(|group| {
                (0..4)
                    .max_by(|&p, &q| shares[group[0]][p].total_cmp(&shares[group[0]][q]))
                    .unwrap_or(0)
            })
            .collect(),
    };
    let mut names = vec![ModeName::Orbit; shares.len()];
    for (group, &name) in groups.iter().zip(&choice) {
        for &i in group {
            names[i] = ModeName::ALL[name];
        }
    }
    names
}

/// One of the twelve eigenvalues with what is reported of it.
struct Entry {
    value: Complex<f64>,
    tolerance: f64,
    vector: Column,
    name: ModeName,
    share: f64,
}

/// Everything [`super::stability`] reports about the modes.
pub(super) struct Analysis {
    /// The eight modes, largest real part first.
    pub modes: Vec<Mode>,
    /// All twelve eigenvalues, by real part then imaginary part, 1/s.
    pub eigenvalues: Vec<Complex<f64>>,
    /// Their rounding-error bounds, 1/s (0 for the orbit's exact ones).
    pub tolerances: Vec<f64>,
    /// Their eigenvectors, columns aligned with `eigenvalues`.
    pub eigenvectors: Eigenvectors,
    /// Their names.
    pub names: Vec<ModeName>,
    /// The share of its name in each eigenvector's mass-weighted norm.
    pub shares: Vec<f64>,
    /// The pitch, roll and stretch summaries (`None` where the motion has no such mode).
    pub pitch: Option<ModeRate>,
    pub roll: Option<ModeRate>,
    pub stretch: Option<ModeRate>,
}

/// The scaled coordinate of the separation's velocity along itself: the only entry of the
/// linearisation that the friction changes (`-mu / (m_red w)`).
const FRICTION_COORDINATE: usize = 9;

/// The modes of the linearisation `lin` of `eq` (with `params`): the reduced matrix's
/// eigenpairs block by block, refined, lifted to eigenvectors, named, and summarised by name
/// (module documentation).
pub(super) fn analyse(params: &Params, eq: &Equilibrium, lin: &Linearisation) -> Result<Analysis> {
    let w = eq.omega();
    let reduction = reduce(lin);
    if !reduction.matrix.iter().all(|v| v.is_finite()) {
        return Err(Error::NotConverged {
            what: "elimination of the orbit's neutral modes",
            iterations: 1,
            reason: "the reduced matrix has a non-finite entry".into(),
        });
    }
    let n = reduction.matrix.nrows();
    let (balanced, scaling) = balance_with_scaling(reduction.matrix.clone());
    let rounding = ENTRY_ROUNDING * (n as f64 + 2.0) * f64::EPSILON;
    let axes = separation_axes(&eq.separation_vector());
    let split = blocks(&balanced);
    let mut raw: Vec<Raw> = Vec::with_capacity(n);
    for (b, block) in split.iter().enumerate() {
        let sub = DMatrix::from_fn(block.len(), block.len(), |i, j| {
            balanced[(block[i], block[j])]
        });
        let starts = start_values(&sub, JACOBIAN_SCHUR)?;
        // Conjugate pairs are refined once and mirrored, when the starts come in pairs.
        let upper = starts.iter().filter(|z| z.im > 0.0).count();
        let lower = starts.iter().filter(|z| z.im < 0.0).count();
        let mirrored = upper == lower;
        for (i, &z0) in starts.iter().enumerate() {
            if mirrored && z0.im < 0.0 {
                continue;
            }
            let spacing = starts
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, z)| (z - z0).norm())
                .fold(f64::INFINITY, f64::min);
            let pair = refine_pair(&sub, z0, spacing, rounding);
            let mut x = DVector::from_element(n, Complex::new(0.0, 0.0));
            for (k, &row) in block.iter().enumerate() {
                x[row] = pair.vector[k] * scaling[row];
            }
            let lifted = reduction.lift(&x, pair.value, pair.error, &lin.vz);
            let vector = normalised(physical(&lifted, &axes, w));
            let index = raw.len();
            raw.push(Raw {
                value: pair.value * w,
                tolerance: pair.error * w,
                vector,
                block: b,
                partner: index,
            });
            if mirrored && z0.im > 0.0 {
                raw[index].partner = index + 1;
                raw.push(Raw {
                    value: (pair.value * w).conj(),
                    tolerance: pair.error * w,
                    vector: vector.map(|c| c.conj()),
                    block: b,
                    partner: index,
                });
            }
        }
    }
    let geometry = Geometry {
        axes,
        along_normal: Vector3::z().cross(&axes.column(0).into_owned()).norm() <= 0.5,
        total: params.total_mass(),
        m_red: params.reduced_mass(),
    };
    let shares: Vec<[f64; 4]> = raw.iter().map(|m| geometry.shares(&m.vector)).collect();
    let groups: Vec<Vec<usize>> = (0..raw.len())
        .filter(|&i| raw[i].partner >= i)
        .map(|i| {
            if raw[i].partner == i {
                vec![i]
            } else {
                vec![i, raw[i].partner]
            }
        })
        .collect();
    let quota = if raw.len() == 8 {
        geometry.quota()
    } else {
        [raw.len(); 4]
    };
    let names = assign(&groups, &shares, quota);

    // Which blocks have no friction, and which eigenvalues may be a mode's mirror.
    let in_plane = eq.com().z == 0.0 && eq.separation_vector().z == 0.0;
    let friction_block = reduction
        .kept
        .iter()
        .position(|&k| reduction.free[k] == FRICTION_COORDINATE)
        .and_then(|row| split.iter().position(|b| b.contains(&row)));
    // Every force conservative (the capabilities of the satellite's physics), or a block the
    // damper does not reach.
    let all_conservative = crate::physics::Satellite::new(params)
        .capabilities()
        .non_conservative
        .is_none();
    let conservative =
        |block: usize| all_conservative || (in_plane && Some(block) != friction_block);
    let exactly_neutral = |i: usize| {
        let m = &raw[i];
        conservative(m.block)
            && raw.iter().enumerate().all(|(j, other)| {
                j == i
                    || (in_plane && other.block != m.block)
                    || (other.value - m.value).norm()
                        > m.tolerance + other.tolerance + 2.0 * m.value.re.abs()
            })
    };
    let summary = |name: ModeName| -> Option<ModeRate> {
        let lead = (0..raw.len())
            .filter(|&i| names[i] == name)
            .max_by(|&p, &q| {
                raw[p]
                    .value
                    .re
                    .total_cmp(&raw[q].value.re)
                    .then(raw[p].value.im.total_cmp(&raw[q].value.im))
            })?;
        let m = &raw[lead];
        let (decay_rate, status) = if m.value.re.abs() > m.tolerance {
            (Some(-m.value.re), RateStatus::Determined)
        } else if exactly_neutral(lead) {
            (Some(0.0), RateStatus::ExactlyNeutral)
        } else {
            (None, RateStatus::Undetermined)
        };
        Some(ModeRate {
            frequency: m.value.im.abs(),
            decay_rate,
            tolerance: m.tolerance,
            status,
        })
    };
    let pitch = summary(ModeName::Pitch);
    let roll = summary(ModeName::Roll);
    let stretch = summary(ModeName::Stretch);

    let mut modes: Vec<Mode> = raw
        .iter()
        .zip(&names)
        .map(|(m, &name)| {
            let class = if m.value.re > m.tolerance {
                ModeClass::Growing
            } else if m.value.re < -m.tolerance {
                ModeClass::Damped
            } else {
                ModeClass::Neutral
            };
            Mode {
                eigenvalue: m.value,
                class,
                tolerance: m.tolerance,
                name,
            }
        })
        .collect();
    modes.sort_by(|a, b| {
        b.eigenvalue
            .re
            .total_cmp(&a.eigenvalue.re)
            .then(b.eigenvalue.im.total_cmp(&a.eigenvalue.im))
    });

    // The twelve: the orbit's exact four, then the modes, sorted.
    let mut all: Vec<Entry> = orbit_columns(lin, eq, &axes)?
        .into_iter()
        .map(|(value, vector)| Entry {
            value,
            tolerance: 0.0,
            share: geometry.shares(&vector)[0],
            vector,
            name: ModeName::Orbit,
        })
        .collect();
    for (i, m) in raw.iter().enumerate() {
        let name = names[i];
        all.push(Entry {
            value: m.value,
            tolerance: m.tolerance,
            vector: m.vector,
            name,
            share: shares[i][name.index()],
        });
    }
    all.sort_by(|a, b| {
        a.value
            .re
            .total_cmp(&b.value.re)
            .then(a.value.im.total_cmp(&b.value.im))
    });
    let mut eigenvectors = Eigenvectors::zeros();
    for (j, entry) in all.iter().enumerate() {
        eigenvectors.set_column(j, &entry.vector);
    }
    Ok(Analysis {
        modes,
        eigenvalues: all.iter().map(|e| e.value).collect(),
        tolerances: all.iter().map(|e| e.tolerance).collect(),
        eigenvectors,
        names: all.iter().map(|e| e.name).collect(),
        shares: all.iter().map(|e| e.share).collect(),
        pitch,
        roll,
        stretch,
    })
}

/// The orbit's four eigenvalues and their columns (module documentation): the rotation
/// about `Oz` and the Jordan block's generalised vector for `0, 0`, the tilt for `+-i w`.
fn orbit_columns(
    lin: &Linearisation,
    eq: &Equilibrium,
    axes: &Matrix3<f64>,
) -> Result<[(Complex<f64>, Column); 4]> {
    let w = eq.omega();
    let com = eq.com();
    let d = eq.separation_vector();
    let zero = Complex::new(0.0, 0.0);
    let to_complex = |v: Vector3<f64>| v.map(|c| Complex::new(c, 0.0));
    // The rotation about Oz.
    let mut rotation = SVector::<Complex<f64>, 12>::zeros();
    let (turned_com, turned_d) = (Vector3::z().cross(&com), Vector3::z().cross(&d));
    for i in 0..3 {
        rotation[i] = Complex::new(turned_com[i], 0.0);
        rotation[3 + i] = Complex::new(turned_d[i], 0.0);
    }
    let factor = normaliser(&rotation).re;
    // J g = v_z, g orthogonal to v_z, in the scaled coordinates: the bordered system
    // [[A, l], [v_z^T, 0]] (g, s) = (v_z, 0) with l = dL_z/dx (a left null vector of A, not
    // in its range), both borders scaled to the matrix's largest entry.
    let scale = lin.a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let left: Vec<f64> = (0..12).map(|j| lin.g[(2, j)]).collect();
    let left_norm = left.iter().map(|v| v * v).sum::<f64>().sqrt();
    let vz_norm = lin.vz.norm();
    let bordered = DMatrix::from_fn(13, 13, |i, j| match (i < 12, j < 12) {
        (true, true) => lin.a[(i, j)],
        (true, false) => left[i] / left_norm * scale,
        (false, true) => lin.vz[j] / vz_norm * scale,
        (false, false) => 0.0,
    });
    let rhs = DVector::from_fn(13, |i, _| if i < 12 { lin.vz[i] } else { 0.0 });
    let solved = bordered
        .lu()
        .solve(&rhs)
        .filter(|g| g.iter().all(|v| v.is_finite()))
        .ok_or_else(|| Error::NotConverged {
            what: "the orbit's generalised eigenvector",
            iterations: 1,
            reason: "the bordered system of the Jordan block is singular".into(),
        })?;
    let scaled = DVector::from_fn(12, |i, _| Complex::new(solved[i], 0.0));
    // In seconds: J_phys (P g / w) = P v_z.
    let generalised = physical(&scaled, axes, w) * Complex::new(factor / w, 0.0);
    // The tilt about an inertial axis: a(t) = Re(e^(i w t) (1, i, 0)) in the rotating frame.
    let axis = Vector3::new(
        Complex::new(1.0, 0.0),
        Complex::new(0.0, 1.0),
        Complex::new(0.0, 0.0),
    );
    let (tilted_com, tilted_d) = (axis.cross(&to_complex(com)), axis.cross(&to_complex(d)));
    let rate = Complex::new(0.0, w);
    let mut tilt = SVector::<Complex<f64>, 12>::zeros();
    for i in 0..3 {
        tilt[i] = tilted_com[i];
        tilt[3 + i] = tilted_d[i];
        tilt[6 + i] = rate * tilted_com[i];
        tilt[9 + i] = rate * tilted_d[i];
    }
    let tilt = normalised(tilt);
    Ok([
        (zero, normalised(rotation)),
        (zero, generalised),
        (rate, tilt),
        (rate.conj(), tilt.map(|c| c.conj())),
    ])
}
