//! Python bindings of springsat: the native module `springsat._springsat`, re-exported by
//! the Python package `springsat` (`python/springsat/__init__.py`).
//!
//! The bindings are thin: each function extracts and validates its arguments, calls the
//! core crate, and converts the result. Errors of the core become Python exceptions in one
//! place, [`errors`]. No numerics live here.

pub mod arrays;
pub mod dense;
pub mod ensemble;
pub mod equilibria;
pub mod errors;
pub mod events;
pub mod frames;
pub mod invariants;
pub mod maps;
pub mod names;
pub mod numbers;
pub mod options;
pub mod params;
pub mod pickling;
pub mod progress;
pub mod relative;
pub mod simulate;
pub mod solution;

use pyo3::prelude::*;

/// Native core of springsat. Import `springsat`, not this module: the package re-exports
/// everything here with its documentation.
#[pymodule]
pub mod _springsat {
    use pyo3::prelude::*;

    #[pymodule_export]
    use crate::dense::PyDenseTrajectory;
    #[pymodule_export]
    use crate::ensemble::{check_ensemble, simd_path, simd_paths, simulate_chunk};
    #[pymodule_export]
    use crate::equilibria::{
        PyEquilibrium, PyRadialRoot, PyRadialThreshold, PyStability, along_track, orbit_normal,
        radial, radial_roots, radial_threshold, stability,
    };
    #[pymodule_export]
    use crate::errors::{
        InvalidParameterError, InvalidSettingError, InvalidStateError, NoEquilibriumError,
        NotConvergedError, SpringsatError,
    };
    #[pymodule_export]
    use crate::frames::{from_relative, to_inertial, to_relative, to_rotating};
    #[pymodule_export]
    use crate::invariants::{angular_momentum, dissipation_rate, energy, jacobi_integral};
    #[pymodule_export]
    use crate::maps::stability_cells_py;
    #[pymodule_export]
    use crate::params::PyParams;
    #[pymodule_export]
    use crate::relative::PyRelativeState;
    #[pymodule_export]
    use crate::simulate::simulate;
    #[pymodule_export]
    use crate::solution::{PyEvent, PySolution};

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", super::core_version())?;
        // The physical parameters' table, (name, unit, doc, rule, default) each, and the
        // docstring of Params written from it.
        m.add("_PARAMETERS", crate::params::table())?;
        m.getattr("Params")?
            .setattr("__doc__", crate::params::class_doc())?;
        // The names of the cell statuses of a stability map, indexed by their codes.
        let names = springsat::maps::CellStatus::ALL.map(springsat::maps::CellStatus::as_str);
        m.add("_CELL_STATUS_NAMES", names.to_vec())?;
        // The names of a mode's rate status in a stability map, indexed by their codes.
        m.add(
            "_RATE_STATUS_NAMES",
            crate::equilibria::RATE_STATUS_NAMES.to_vec(),
        )?;
        Ok(())
    }
}

/// The version of the core crate these bindings wrap.
pub fn core_version() -> &'static str {
    springsat::VERSION
}
