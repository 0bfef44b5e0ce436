//! Python bindings of springsat (the pyo3 module `springsat._springsat`).
//!
//! The bindings land with the Python issue; until then this crate only keeps
//! the workspace layout of `docs/DESIGN.md` in place.

/// The version of the core crate these bindings wrap.
pub fn core_version() -> &'static str {
    springsat::VERSION
}
