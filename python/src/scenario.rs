//! `isac.Scenario`: a scenario (embedded name, TOML file or TOML text) with
//! its `--set` overrides, validated by isac-scenario on every change.

use crate::{scenario_err, to_json};
use isac_scenario::{catalog, Overrides};
use pyo3::prelude::*;
use std::path::PathBuf;

/// A validated scenario and the overrides applied to it, in order.
#[pyclass(module = "isac._isac", frozen)]
#[derive(Clone)]
pub struct Scenario {
    /// The argument `isac run` would take: a file path or an embedded name;
    /// for text, `<name>.toml` (the file it is written to for a run).
    pub(crate) arg: String,
    /// The TOML text (before overrides).
    pub(crate) text: String,
    /// True when the scenario was given as text (no file to hand a run).
    pub(crate) inline: bool,
    /// The `--set key=value` texts, in order.
    pub(crate) overrides: Vec<String>,
    pub(crate) inner: isac_scenario::Scenario,
}

/// A `--set` value as text: Python strings as they are, booleans as TOML
/// `true` / `false`, numbers and anything else by `str()`.
fn value_text(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(b) = v.extract::<bool>() {
        if v.is_instance_of::<pyo3::types::PyBool>() {
            return Ok(if b { "true" } else { "false" }.to_string());
        }
    }
    Ok(v.str()?.to_string())
}

impl Scenario {
    fn build(arg: String, text: String, inline: bool, overrides: Vec<String>) -> PyResult<Self> {
        let parsed = Overrides::parse(&overrides).map_err(scenario_err)?;
        let inner =
            isac_scenario::Scenario::from_toml_str(&text, &arg, &parsed).map_err(scenario_err)?;
        Ok(Scenario {
            arg,
            text,
            inline,
            overrides,
            inner,
        })
    }

    /// The overrides, parsed (they validated when set).
    pub(crate) fn parsed_overrides(&self) -> PyResult<Overrides> {
        Overrides::parse(&self.overrides).map_err(scenario_err)
    }

    /// The scenario argument for a run and, for a text scenario, its text
    /// (the run reads it from there and records `text:NAME.toml`).
    pub(crate) fn run_source(&self) -> (String, Option<String>) {
        (self.arg.clone(), self.inline.then(|| self.text.clone()))
    }
}

#[pymethods]
impl Scenario {
    /// Load an embedded scenario by name (`paper-3uav`) or a TOML file by path.
    #[staticmethod]
    fn load(arg: PathBuf) -> PyResult<Self> {
        let arg = arg.display().to_string();
        let text = catalog::scenario_text(&arg).map_err(scenario_err)?;
        Scenario::build(arg, text, false, Vec::new())
    }

    /// A scenario from TOML text; `name` is its name (the file stem a run records).
    #[staticmethod]
    #[pyo3(signature = (text, name = "inline"))]
    fn from_toml(text: &str, name: &str) -> PyResult<Self> {
        if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "name `{name}`: must be a plain file stem (no path separators)"
            )));
        }
        Scenario::build(format!("{name}.toml"), text.to_string(), true, Vec::new())
    }

    /// This scenario with `key = value` set, as `isac run --set key=value`
    /// (the errors are `--set`'s, naming the field).
    fn with_set(&self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        let mut overrides = self.overrides.clone();
        overrides.push(format!("{key}={}", value_text(value)?));
        Scenario::build(self.arg.clone(), self.text.clone(), self.inline, overrides)
    }

    /// Its name (the file stem).
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The TOML text, before overrides.
    #[getter]
    fn text(&self) -> String {
        self.text.clone()
    }

    /// The `--set` overrides, as `key=value` texts in order.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.overrides.clone()
    }

    /// Where it was read from: a path, `embedded:NAME`, or `text:NAME.toml`.
    #[getter]
    fn origin(&self) -> String {
        if self.inline {
            format!("text:{}", self.arg)
        } else {
            catalog::origin(&self.arg)
        }
    }

    /// Number of CPIs of a run.
    #[getter]
    fn cpi_count(&self) -> u64 {
        self.inner.cpi_count
    }

    /// Sensor time of CPI `cpi` (the time its report and tracks carry), s.
    fn cpi_time_s(&self, cpi: u64) -> f64 {
        self.inner.cpi_time_s(cpi)
    }

    /// The tracker's settings in force (preset and overrides applied), as JSON.
    fn tracker_json(&self) -> PyResult<String> {
        to_json(&self.inner.tracker)
    }

    fn __repr__(&self) -> String {
        let set = if self.overrides.is_empty() {
            String::new()
        } else {
            format!(", set={:?}", self.overrides)
        };
        format!("Scenario({:?}{set})", self.origin())
    }
}
