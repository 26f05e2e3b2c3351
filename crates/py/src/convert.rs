//! Adapters between Python values and the engine's TOML / JSON values.
//!
//! A config reaches the engine as TOML text: the `config` argument (a dict, nested dicts being
//! sections, or a path to a TOML file) is turned into a TOML table, the keyword overrides are
//! merged into it field by field, and the table is serialised back to text for
//! `scenario::run` / `config::load_toml`, which apply presets, defaults and validation.

use crate::errors::config_error;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// Converts a Python value to a TOML value; `path` names the field in error messages.
/// `None` inside a dict or list is rejected here (callers drop `None` entries first).
pub(crate) fn to_toml(py: Python<'_>, obj: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return match obj.extract::<i64>() {
            Ok(i) => Ok(toml::Value::Integer(i)),
            Err(_) => {
                Err(config_error(py, Some(path), format!("integer for `{path}` does not fit in 64 bits")))
            }
        };
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(toml::Value::Table(dict_to_table(py, d, path)?));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, item) in obj.try_iter()?.enumerate() {
            out.push(to_toml(py, &item?, &format!("{path}[{i}]"))?);
        }
        return Ok(toml::Value::Array(out));
    }
    if obj.is_none() {
        return Err(config_error(
            py,
            Some(path),
            format!("`{path}`: None is only allowed as a keyword override"),
        ));
    }
    // numpy scalars and other numbers: integers via __index__, reals via __float__.
    if obj.hasattr("__index__")?
        && let Ok(i) = obj.extract::<i64>()
    {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = obj.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(seq) = obj.call_method0("tolist") {
        return to_toml(py, &seq, path);
    }
    let tname = obj.get_type().name()?.to_string();
    Err(config_error(py, Some(path), format!("`{path}`: cannot use a value of type {tname} in a config")))
}

/// A dict of str keys to a TOML table (entries whose value is None are skipped).
fn dict_to_table(py: Python<'_>, d: &Bound<'_, PyDict>, path: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| config_error(py, Some(path), format!("config keys must be str (in `{path}`)")))?;
        if v.is_none() {
            continue;
        }
        let sub = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
        t.insert(key, to_toml(py, &v, &sub)?);
    }
    Ok(t)
}

/// Sets (`Some`) or removes (`None`) the field at `parts` in `table`, creating sections.
fn set_path(table: &mut toml::Table, parts: &[&str], v: Option<toml::Value>) {
    let (last, init) = parts.split_last().expect("non-empty path");
    let mut cur = table;
    for p in init {
        let entry = cur.entry(p.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        cur = entry.as_table_mut().expect("table");
    }
    match v {
        Some(v) => {
            cur.insert(last.to_string(), v);
        }
        None => {
            cur.remove(*last);
        }
    }
}

/// Flattens one override into (dotted path, value) leaves; a dict merges field by field.
fn flatten_override(
    py: Python<'_>,
    path: &str,
    v: &Bound<'_, PyAny>,
    out: &mut Vec<(String, Option<toml::Value>)>,
) -> PyResult<()> {
    if let Ok(d) = v.cast::<PyDict>() {
        for (k, sub) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                config_error(py, Some(path), format!("config keys must be str (in `{path}`)"))
            })?;
            flatten_override(py, &format!("{path}.{key}"), &sub, out)?;
        }
        return Ok(());
    }
    let value = if v.is_none() { None } else { Some(to_toml(py, v, path)?) };
    out.push((path.to_string(), value));
    Ok(())
}

/// Normalises a keyword name to a dotted path: `control__torque_band_nm` → `control.torque_band_nm`.
pub(crate) fn dotted(key: &str) -> String {
    key.replace("__", ".")
}

/// Builds the TOML text handed to the engine from the `config` argument and the overrides.
pub(crate) fn config_text(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let mut table = match config {
        None => toml::Table::new(),
        Some(c) if c.is_none() => toml::Table::new(),
        Some(c) => {
            if let Ok(d) = c.cast::<PyDict>() {
                dict_to_table(py, d, "")?
            } else if c.is_instance_of::<PyString>() || c.hasattr("__fspath__")? {
                let path: std::path::PathBuf = c.extract()?;
                let text = std::fs::read_to_string(&path).map_err(|e| {
                    // OSError(errno, strerror, filename) is FileNotFoundError, PermissionError, …
                    // by errno, and its message names the file and what was being done.
                    let what =
                        evtraction::EngineError::Io { path: path.clone(), action: "read config", source: e };
                    let errno = match &what {
                        evtraction::EngineError::Io { source, .. } => source.raw_os_error().unwrap_or(0),
                        _ => 0,
                    };
                    pyo3::exceptions::PyOSError::new_err((
                        errno,
                        what.to_string(),
                        path.display().to_string(),
                    ))
                })?;
                text.parse::<toml::Table>().map_err(|e| {
                    config_error(py, None, format!("config parse error in {}: {e}", path.display()))
                })?
            } else {
                let tname = c.get_type().name()?.to_string();
                return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                    "config must be a dict, a path to a TOML file or None, not {tname}"
                )));
            }
        }
    };
    if let Some(ov) = overrides {
        let mut leaves = Vec::new();
        for (k, v) in ov.iter() {
            let key = dotted(&k.extract::<String>()?);
            if key.split('.').any(str::is_empty) {
                return Err(config_error(py, Some(&key), format!("malformed field name `{key}`")));
            }
            flatten_override(py, &key, &v, &mut leaves)?;
        }
        for (path, v) in leaves {
            let parts: Vec<&str> = path.split('.').collect();
            set_path(&mut table, &parts, v);
        }
    }
    toml::to_string(&table)
        .map_err(|e| config_error(py, None, format!("config cannot be written as TOML: {e}")))
}

/// Converts a JSON value (metrics) to Python objects.
pub(crate) fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value as J;
    Ok(match v {
        J::Null => py.None().into_bound(py),
        J::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        J::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        J::String(s) => PyString::new(py, s).into_any(),
        J::Array(a) => {
            let items = a.iter().map(|x| json_to_py(py, x)).collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        J::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

#[cfg(test)]
mod tests {
    use super::{dotted, set_path};

    #[test]
    fn dotted_names_and_merging() {
        assert_eq!(dotted("control__smc__c_per_s"), "control.smc.c_per_s");
        assert_eq!(dotted("control.torque_band_nm"), "control.torque_band_nm");
        let mut t: toml::Table =
            "[control]\nflux_estimator = \"pure\"\ntorque_band_nm = 0.5\n".parse().unwrap();
        set_path(&mut t, &["control", "flux_estimator", "kind"], Some(toml::Value::from("hybrid")));
        set_path(&mut t, &["control", "torque_band_nm"], None);
        set_path(&mut t, &["output", "decimation"], Some(toml::Value::Integer(1)));
        let s = toml::to_string(&t).unwrap();
        let back: toml::Table = s.parse().unwrap();
        assert_eq!(back["control"]["flux_estimator"]["kind"].as_str(), Some("hybrid"));
        assert!(back["control"].get("torque_band_nm").is_none());
        assert_eq!(back["output"]["decimation"].as_integer(), Some(1));
    }
}
