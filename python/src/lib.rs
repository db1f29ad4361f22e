//! `isac._isac`: the native half of the `isac` Python package.
//!
//! A thin binding: every function calls the same public entry point the
//! `isac` binary calls (scenario loading and `--set` overrides of
//! isac-scenario, the run engine of isac-pipeline, the run-directory reader
//! of isac-record, the campaign of isac-experiment) and hands records to
//! Python as JSON text in the run directory's own schemas. The pure-Python
//! half (`python/isac/`) turns them into DataFrames and numpy arrays.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

mod runs;
mod scenario;
mod stages;

create_exception!(
    _isac,
    ScenarioError,
    PyValueError,
    "A scenario or `--set` override that cannot be used; `field` names the field (or None)."
);

/// A Python `ScenarioError` carrying the message `isac --set` prints and,
/// where the error names one, the field as `field`.
pub(crate) fn scenario_err(e: isac_scenario::ScenarioError) -> PyErr {
    let field = field_of(&e);
    let err = ScenarioError::new_err(e.to_string());
    Python::with_gil(|py| {
        // Setting an attribute on a fresh exception instance cannot fail.
        let _ = err.value(py).setattr("field", field);
    });
    err
}

/// The field a scenario error names: its own, the one an override wrote
/// (a field error it caused), or the key of a malformed override.
fn field_of(e: &isac_scenario::ScenarioError) -> Option<String> {
    use isac_scenario::ScenarioError as E;
    match e {
        E::Field { field, .. } => Some(field.clone()),
        E::FromOverride { inner, arg } => field_of(inner)
            .or_else(|| Some(arg.split('=').next().unwrap_or_default().trim().to_string())),
        E::Override { arg, .. } => {
            Some(arg.split('=').next().unwrap_or_default().trim().to_string())
        }
        _ => None,
    }
}

/// Any other failure of the chain, with its whole cause chain on one line.
pub(crate) fn chain_err(e: anyhow::Error) -> PyErr {
    match e.downcast::<isac_scenario::ScenarioError>() {
        Ok(s) => scenario_err(s),
        Err(e) => PyRuntimeError::new_err(format!("{e:#}")),
    }
}

/// JSON text of a value (the run directory's schema).
pub(crate) fn to_json<T: serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// A value from JSON text; `what` names it in the error.
pub(crate) fn from_json<T: serde::de::DeserializeOwned>(text: &str, what: &str) -> PyResult<T> {
    serde_json::from_str(text).map_err(|e| PyValueError::new_err(format!("{what}: {e}")))
}

/// The embedded scenarios: `(name, description)` pairs, as `isac scenarios` lists them.
#[pyfunction]
fn scenarios() -> Vec<(String, String)> {
    isac_scenario::catalog::EMBEDDED
        .iter()
        .map(|e| (e.name.to_string(), isac_scenario::catalog::description(e)))
        .collect()
}

#[pymodule]
fn _isac(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add_function(wrap_pyfunction!(scenarios, m)?)?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<stages::Channel>()?;
    m.add_class::<stages::Phy>()?;
    m.add_class::<stages::Tracker>()?;
    m.add_function(wrap_pyfunction!(runs::run, m)?)?;
    m.add_function(wrap_pyfunction!(runs::read_run, m)?)?;
    m.add_function(wrap_pyfunction!(runs::rd_map, m)?)?;
    m.add_function(wrap_pyfunction!(runs::score, m)?)?;
    m.add_function(wrap_pyfunction!(runs::campaign, m)?)?;
    Ok(())
}
