//! A native call running without the GIL, seen from Python: how often it asks about pending
//! signals (Ctrl-C), and simulate's `progress=`: a tqdm bar or a callable
//! `progress(done, total)` (simulated seconds covered of the span's length), called with the
//! GIL from the calling thread at most every 0.1 s and once at the end.

use std::time::{Duration, Instant};

use pyo3::exceptions::{PyImportError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};

/// How often a native call running without the GIL asks Python about pending signals.
pub(crate) const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// The shortest time between two calls of the progress.
pub(crate) const PROGRESS_INTERVAL: Duration = Duration::from_millis(100);

/// The progress of one run.
pub(crate) struct Reporter {
    /// The callable progress(done, total), or a tqdm bar's update.
    callback: Option<Py<PyAny>>,
    /// The tqdm bar of progress=True.
    bar: Option<Py<PyAny>>,
    /// When the progress was last called.
    last_call: Option<Instant>,
    /// The last pair given by the run, and the last one delivered.
    latest: Option<(f64, f64)>,
    delivered: Option<(f64, f64)>,
    /// The exception the progress raised: the run stops and simulate raises it.
    error: Option<PyErr>,
}

impl Reporter {
    /// The reporter of `progress` (None or False: none; True: a tqdm bar; a callable).
    pub(crate) fn new(
        py: Python<'_>,
        progress: Option<&Bound<'_, PyAny>>,
        t_span: (f64, f64),
    ) -> PyResult<Self> {
        let mut reporter = Self {
            callback: None,
            bar: None,
            last_call: None,
            latest: None,
            delivered: None,
            error: None,
        };
        let Some(progress) = progress else {
            return Ok(reporter);
        };
        if let Ok(flag) = progress.cast::<PyBool>() {
            if flag.is_true() {
                let tqdm = py.import("tqdm.auto").map_err(|error| {
                    let message = PyImportError::new_err(
                        "simulate(progress=True) draws a tqdm bar, which is not installed: pip \
                         install 'springsat[progress]', or pass a callable progress(done, total)",
                    );
                    message.set_cause(py, Some(error));
                    message
                })?;
                let kwargs = PyDict::new(py);
                kwargs.set_item("total", (t_span.1 - t_span.0).abs())?;
                kwargs.set_item("unit", "s")?;
                kwargs.set_item("desc", "simulate")?;
                reporter.bar = Some(tqdm.getattr("tqdm")?.call((), Some(&kwargs))?.unbind());
            }
            return Ok(reporter);
        }
        if !progress.is_callable() {
            return Err(PyTypeError::new_err(format!(
                "`progress` must be True, False, None or a callable progress(done, total); got {}",
                progress
                    .get_type()
                    .name()
                    .map_or_else(|_| "?".to_string(), |n| n.to_string())
            )));
        }
        reporter.callback = Some(progress.clone().unbind());
        Ok(reporter)
    }

    fn active(&self) -> bool {
        self.callback.is_some() || self.bar.is_some()
    }

    /// The run's hook, without the GIL: delivers `(done, total)` if the last call is at
    /// least [`PROGRESS_INTERVAL`] old. Returns whether the run goes on.
    pub(crate) fn report(&mut self, done: f64, total: f64) -> bool {
        if !self.active() {
            return true;
        }
        if self.error.is_some() {
            return false;
        }
        self.latest = Some((done, total));
        if self
            .last_call
            .is_some_and(|last| last.elapsed() < PROGRESS_INTERVAL)
        {
            return true;
        }
        Python::attach(|py| self.deliver(py, done, total));
        self.error.is_none()
    }

    fn deliver(&mut self, py: Python<'_>, done: f64, total: f64) {
        self.last_call = Some(Instant::now());
        let result = if let Some(callback) = &self.callback {
            callback.bind(py).call1((done, total)).map(drop)
        } else if let Some(bar) = &self.bar {
            let step = done - self.delivered.map_or(0.0, |(d, _)| d);
            bar.bind(py).call_method1("update", (step,)).map(drop)
        } else {
            Ok(())
        };
        self.delivered = Some((done, total));
        if let Err(error) = result {
            self.error = Some(error);
        }
    }

    /// After the run, with the GIL: the last pair if not yet delivered, the bar closed, and
    /// the progress' exception if it raised one.
    pub(crate) fn finish(&mut self, py: Python<'_>) -> PyResult<()> {
        if self.error.is_none()
            && let Some((done, total)) = self.latest
            && self.delivered != self.latest
        {
            self.deliver(py, done, total);
        }
        if let Some(bar) = self.bar.take() {
            bar.bind(py).call_method0("close")?;
        }
        match self.error.take() {
            Some(error) => Err(error),
            None => Ok(()),
        }
    }
}
