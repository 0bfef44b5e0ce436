//! The one place where core errors become Python exceptions.
//!
//! Every exception derives from `springsat.SpringsatError`, itself a `ValueError`, so that
//! `except ValueError` and `except springsat.SpringsatError` both catch them; the subclasses
//! say which rule was broken. The message is the core error's `Display`, which names the
//! offending input. Memory that could not be allocated is not a bad input: it is Python's
//! own `MemoryError`, with the core's message (what could not be allocated, in bytes).

use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::{PyMemoryError, PyValueError};

create_exception!(
    springsat,
    SpringsatError,
    PyValueError,
    "Base class of every error raised by springsat (a ValueError). The message names the input that broke a rule."
);
create_exception!(
    springsat,
    InvalidParameterError,
    SpringsatError,
    "A physical parameter (GM, a mass, k, l, mu, the planet's radius) broke a rule."
);
create_exception!(
    springsat,
    InvalidStateError,
    SpringsatError,
    "A state (positions and velocities) broke a rule: not finite, points coinciding, below the surface."
);
create_exception!(
    springsat,
    InvalidSettingError,
    SpringsatError,
    "A setting (a tolerance, a time span, a rate, a method option) broke a rule."
);
create_exception!(
    springsat,
    NoEquilibriumError,
    SpringsatError,
    "The stationary motion asked for does not exist for these inputs."
);
create_exception!(
    springsat,
    NotConvergedError,
    SpringsatError,
    "An iterative solver of springsat did not converge."
);

/// A core error on its way into Python (a newtype because of the orphan rule).
#[derive(Debug)]
pub struct CoreError(pub springsat::Error);

impl From<springsat::Error> for CoreError {
    fn from(error: springsat::Error) -> Self {
        Self(error)
    }
}

impl From<CoreError> for PyErr {
    fn from(error: CoreError) -> Self {
        use springsat::Error;
        let message = error.0.to_string();
        match error.0 {
            Error::InvalidParameter { .. } => InvalidParameterError::new_err(message),
            Error::InvalidState { .. } => InvalidStateError::new_err(message),
            Error::InvalidSetting { .. } => InvalidSettingError::new_err(message),
            Error::NoEquilibrium { .. } => NoEquilibriumError::new_err(message),
            Error::NotConverged { .. } => NotConvergedError::new_err(message),
            Error::OutOfMemory { .. } => PyMemoryError::new_err(message),
            // The core's error enum is non-exhaustive: a new kind still reaches Python, as
            // the base class, until it gets a class of its own here.
            _ => SpringsatError::new_err(message),
        }
    }
}

/// An invalid setting given to a binding (a rate or a time that must be finite, ...),
/// reported through the same mapping as the core's own errors.
pub fn invalid_setting(name: &'static str, rule: impl Into<String>) -> PyErr {
    CoreError(springsat::Error::InvalidSetting {
        name,
        rule: rule.into(),
    })
    .into()
}

#[cfg(test)]
mod tests {
    use super::*;
    use pyo3::Python;

    #[test]
    fn out_of_memory_is_a_memory_error_with_the_cores_message() {
        Python::initialize();
        Python::attach(|py| {
            let core = springsat::Error::OutOfMemory {
                what: "the trajectory's relative states and extensions",
                bytes: 1 << 40,
            };
            let text = core.to_string();
            let error: PyErr = CoreError(core).into();
            assert!(error.is_instance_of::<PyMemoryError>(py));
            assert!(!error.is_instance_of::<SpringsatError>(py));
            assert_eq!(error.value(py).to_string(), text);
        });
    }
}
