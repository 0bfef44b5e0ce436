//! Maps of stationary motions: one family's equilibrium and its linear stability over many
//! cells (each a [`Params`] and the family's coordinate), on every core.
//!
//! A cell is what [`stability_cell`] computes: the family's equilibrium ([`radial`] at `r1`,
//! [`along_track`] at `r`, [`orbit_normal`] at `omega`) and [`stability`] of it, the same
//! calls with the same arguments, so every number equals those of the serial calls exactly,
//! whatever the number of threads. A cell that has no stationary motion (no member of the
//! family, a solver that did not converge, an invalid parameter) carries the core's error as
//! its outcome; it never stops the other cells.
//!
//! [`stability_cells`] runs the cells in parallel on a rayon pool (feature `parallel`, on by
//! default; without it, one after another on the calling thread, with the same results) and
//! polls an interrupt flag before each cell.
//!
//! ```
//! use std::sync::atomic::AtomicBool;
//! use springsat::maps::{Cell, CellStatus, MapOptions, stability_cells};
//! use springsat::{EquilibriumKind, Params};
//!
//! let cells: Vec<Cell> = [1e-5, 1e-3, 1e-1]
//!     .iter()
//!     .map(|&k| Cell { params: Params { k, ..Params::default() }, at: 7_000_002.0 })
//!     .collect();
//! let out = stability_cells(EquilibriumKind::Radial, &cells, &MapOptions::default(),
//!                           &AtomicBool::new(false))?;
//! let first = out[0].as_ref().expect("not interrupted");
//! assert_eq!(CellStatus::of(first), CellStatus::NoMember); // below the family's threshold
//! assert!(out[2].as_ref().unwrap().as_ref().is_ok_and(|v| v.stable));
//! # Ok::<(), springsat::Error>(())
//! ```

use std::sync::atomic::{AtomicBool, Ordering};

use crate::equilibria::{Equilibrium, EquilibriumKind, along_track, orbit_normal, radial};
use crate::error::{Error, Result};
use crate::params::Params;
use crate::stability::{ModeRate, stability};

/// One cell of a map: the parameters and the family's coordinate `at` ([`radial`]'s `r1`
/// in m, [`along_track`]'s `r` in m, or [`orbit_normal`]'s `omega` in rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// The physical parameters of this cell.
    pub params: Params,
    /// The family's coordinate: `r1` (m), `r` (m) or `omega` (rad/s).
    pub at: f64,
}

/// What a cell with a stationary motion holds: the equilibrium's and its
/// [`crate::Stability`]'s figures, copied from them unchanged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellValues {
    /// [`Equilibrium::omega`], rad/s.
    pub omega: f64,
    /// [`Equilibrium::separation`], m.
    pub separation: f64,
    /// [`Equilibrium::extension`], m.
    pub extension: f64,
    /// [`crate::Stability::growth_rate`], 1/s.
    pub growth_rate: f64,
    /// [`crate::Stability::decay_rate`], 1/s.
    pub decay_rate: f64,
    /// [`crate::Stability::n_neutral`].
    pub n_neutral: usize,
    /// [`crate::Stability::stable`].
    pub stable: bool,
    /// [`crate::Stability::pitch`]: the in-plane libration's frequency and rate.
    pub pitch: Option<ModeRate>,
    /// [`crate::Stability::roll`]: the out-of-plane libration's.
    pub roll: Option<ModeRate>,
    /// [`crate::Stability::stretch`]: the spring's.
    pub stretch: Option<ModeRate>,
}

/// Why a cell has or has not a stationary motion, from its outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum CellStatus {
    /// The stationary motion exists and its stability was computed.
    Exists,
    /// The family has no member there ([`Error::NoEquilibrium`]).
    NoMember,
    /// A solver did not converge ([`Error::NotConverged`]).
    NotConverged,
    /// A parameter or the coordinate broke a rule ([`Error::InvalidParameter`]).
    InvalidParameter,
    /// Any other error of the core.
    Failed,
}

impl CellStatus {
    /// Every status, in the order of [`CellStatus::code`].
    pub const ALL: [CellStatus; 5] = [
        Self::Exists,
        Self::NoMember,
        Self::NotConverged,
        Self::InvalidParameter,
        Self::Failed,
    ];

    /// The status of a cell's outcome.
    pub fn of(outcome: &Result<CellValues>) -> Self {
        match outcome {
            Ok(_) => Self::Exists,
            Err(Error::NoEquilibrium { .. }) => Self::NoMember,
            Err(Error::NotConverged { .. }) => Self::NotConverged,
            Err(Error::InvalidParameter { .. }) => Self::InvalidParameter,
            Err(_) => Self::Failed,
        }
    }

    /// A small integer for arrays: 0 exists, 1 no member, 2 not converged, 3 invalid
    /// parameter, 4 failed (the index in [`CellStatus::ALL`]).
    pub fn code(self) -> u8 {
        match self {
            Self::Exists => 0,
            Self::NoMember => 1,
            Self::NotConverged => 2,
            Self::InvalidParameter => 3,
            Self::Failed => 4,
        }
    }

    /// The status's name, as in Python: `exists`, `no_member`, `not_converged`,
    /// `invalid_parameter`, `failed`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Exists => "exists",
            Self::NoMember => "no_member",
            Self::NotConverged => "not_converged",
            Self::InvalidParameter => "invalid_parameter",
            Self::Failed => "failed",
        }
    }
}

/// Settings shared by every cell of [`stability_cells`]: [`MapOptions::default`] (every
/// core), changed by setting its public fields or by the chained `with_*` setters
/// (`MapOptions::default().with_threads(2)`; a struct literal cannot build it outside this
/// crate, so that later fields are no breaking change).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct MapOptions {
    /// Threads of the pool: `None` for rayon's global pool (every core), `Some(n)` for a
    /// pool of `n >= 2` threads, `Some(1)` for the calling thread alone; `Some(0)` is an
    /// error naming `threads`. Ignored without the `parallel` feature (the cells then run on
    /// the calling thread).
    pub threads: Option<usize>,
}

impl MapOptions {
    /// These options with the thread count, [`MapOptions::threads`] (a value or `None`).
    #[must_use]
    pub fn with_threads(mut self, threads: impl Into<Option<usize>>) -> Self {
        self.threads = threads.into();
        self
    }
}

/// The family's equilibrium at the coordinate `at`: [`radial`] (`r1`, m), [`along_track`]
/// (`r`, m) or [`orbit_normal`] (`omega`, rad/s).
///
/// # Errors
/// Those of the family's function: [`Error::NoEquilibrium`] where the family has no member
/// at `at`, [`Error::NotConverged`], [`Error::InvalidParameter`] for `params` or `at`.
pub fn family_equilibrium(
    family: EquilibriumKind,
    params: &Params,
    at: f64,
) -> Result<Equilibrium> {
    match family {
        EquilibriumKind::Radial => radial(params, at),
        EquilibriumKind::AlongTrack => along_track(params, at),
        EquilibriumKind::OrbitNormal => orbit_normal(params, at),
    }
}

/// The name of the family's coordinate: `r1`, `r` or `omega`.
pub fn coordinate_name(family: EquilibriumKind) -> &'static str {
    match family {
        EquilibriumKind::Radial => "r1",
        EquilibriumKind::AlongTrack => "r",
        EquilibriumKind::OrbitNormal => "omega",
    }
}

/// One cell: [`family_equilibrium`] and [`stability`] of it, with their errors.
///
/// # Examples
/// ```
/// use springsat::maps::stability_cell;
/// use springsat::{EquilibriumKind, Params, RateStatus};
///
/// let p = Params { mu: 1e-3, ..Params::default() };
/// let cell = stability_cell(EquilibriumKind::Radial, &p, 7_000_002.0)?;
/// assert!(cell.stable && cell.decay_rate > 0.0); // friction damps the radial motion
/// let pitch = cell.pitch.expect("the radial motion has a pitch");
/// assert_eq!(pitch.status, RateStatus::Determined);
/// let orbits = cell.omega / (2.0 * std::f64::consts::PI * pitch.decay_rate.unwrap());
/// println!("the pitch libration's amplitude falls by e in {orbits:.0} orbits");
/// // A damper along the line exerts no force on the out-of-plane libration.
/// assert_eq!(cell.roll.unwrap().status, RateStatus::ExactlyNeutral);
/// # Ok::<(), springsat::Error>(())
/// ```
///
/// # Errors
/// The errors of [`family_equilibrium`] and of [`stability`]: [`Error::NoEquilibrium`] where
/// the family has no member, [`Error::NotConverged`], [`Error::InvalidParameter`].
pub fn stability_cell(family: EquilibriumKind, params: &Params, at: f64) -> Result<CellValues> {
    let eq = family_equilibrium(family, params, at)?;
    let s = stability(params, &eq)?;
    Ok(CellValues {
        omega: eq.omega(),
        separation: eq.separation(),
        extension: eq.extension(),
        growth_rate: s.growth_rate,
        decay_rate: s.decay_rate,
        n_neutral: s.n_neutral,
        stable: s.stable,
        pitch: s.pitch,
        roll: s.roll,
        stretch: s.stretch,
    })
}

/// Every cell's outcome, in the order of `cells`: `Some` of [`stability_cell`]'s result, or
/// `None` for a cell not computed because `interrupt` was set (it is read before each cell;
/// the cells already under way finish). Runs on `options.threads` threads (module
/// documentation); the outcomes do not depend on the thread count.
///
/// # Examples
/// The radial family along `r1` at one stiffness, on two threads; a cell interrupted before
/// it started is `None`.
/// ```
/// use std::sync::atomic::AtomicBool;
/// use springsat::maps::{Cell, MapOptions, stability_cells};
/// use springsat::{EquilibriumKind, Params, radial};
///
/// let p = Params { k: 0.01, mu: 1e-3, ..Params::default() };
/// let at = |i: u32| 7.0e6 + 1.0e6 * f64::from(i); // r1, m
/// let cells: Vec<Cell> = (0..8).map(|i| Cell { params: p, at: at(i) }).collect();
/// let options = MapOptions::default().with_threads(2);
/// let out = stability_cells(EquilibriumKind::Radial, &cells, &options, &AtomicBool::new(false))?;
/// let last = out[7].as_ref().expect("not interrupted").as_ref().expect("a radial motion");
/// assert_eq!(last.separation, radial(&p, 1.4e7)?.separation()); // the serial call's bits
///
/// let stop = AtomicBool::new(true);
/// let stopped = stability_cells(EquilibriumKind::Radial, &cells, &options, &stop)?;
/// assert!(stopped.iter().all(Option::is_none));
/// # Ok::<(), springsat::Error>(())
/// ```
///
/// # Errors
/// [`Error::InvalidSetting`] naming `threads` for `Some(0)` or a pool that cannot be built.
/// A cell's own failure is its outcome, never an `Err` of the call.
pub fn stability_cells(
    family: EquilibriumKind,
    cells: &[Cell],
    options: &MapOptions,
    interrupt: &AtomicBool,
) -> Result<Vec<Option<Result<CellValues>>>> {
    if options.threads == Some(0) {
        return Err(Error::InvalidSetting {
            name: "threads",
            rule: "must be at least 1 (None: every core)".into(),
        });
    }
    let one = |cell: &Cell| {
        if interrupt.load(Ordering::Relaxed) {
            None
        } else {
            Some(stability_cell(family, &cell.params, cell.at))
        }
    };
    run(cells, options, one)
}

#[cfg(feature = "parallel")]
fn run<F>(cells: &[Cell], options: &MapOptions, one: F) -> Result<Vec<Option<Result<CellValues>>>>
where
    F: Fn(&Cell) -> Option<Result<CellValues>> + Sync,
{
    use rayon::prelude::*;
    let all = || cells.par_iter().map(&one).collect();
    match options.threads {
        None => Ok(all()),
        // One thread: the calling one, without a pool.
        Some(1) => Ok(cells.iter().map(one).collect()),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| Error::InvalidSetting {
                    name: "threads",
                    rule: format!("a pool of {n} threads could not be built: {e}"),
                })?;
            Ok(pool.install(all))
        }
    }
}

#[cfg(not(feature = "parallel"))]
fn run<F>(cells: &[Cell], _options: &MapOptions, one: F) -> Result<Vec<Option<Result<CellValues>>>>
where
    F: Fn(&Cell) -> Option<Result<CellValues>> + Sync,
{
    Ok(cells.iter().map(one).collect())
}
