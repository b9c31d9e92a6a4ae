//! A vehicle given as a dict (the vehicle file's tables as Python holds them): its values as
//! the TOML values they would be in the file, read by the library as the file's tables
//! ([`evld::io::VehicleSpec::from_table`]); no text is written or parsed.

use crate::EvldError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};

/// The dict `dict` as a TOML table; `at` names where it lies (`mass`) in messages.
pub fn table_of(dict: &Bound<'_, PyDict>, at: &str) -> PyResult<toml::Table> {
    let mut table = toml::Table::new();
    for (key, value) in dict.iter() {
        let Ok(key) = key.extract::<String>() else {
            return Err(EvldError::new_err(format!(
                "vehicle: a key of {} is {}, not text",
                if at.is_empty() { "the dict".to_owned() } else { format!("`{at}`") },
                key.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string())
            )));
        };
        let path = if at.is_empty() { key.clone() } else { format!("{at}.{key}") };
        table.insert(key, value_of(&value, &path)?);
    }
    Ok(table)
}

/// One value as TOML: a bool, an integer, a number, text, a table (a dict) or an array (a
/// list, tuple or one-dimensional NumPy array); a NumPy scalar as its Python value.
fn value_of(value: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    if value.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(value.extract()?));
    }
    if value.is_instance_of::<PyInt>()
        && let Ok(i) = value.extract::<i64>()
    {
        return Ok(toml::Value::Integer(i));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract()?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(value.extract()?));
    }
    if let Ok(dict) = value.cast::<PyDict>() {
        return Ok(toml::Value::Table(table_of(dict, path)?));
    }
    // A NumPy scalar (np.float64, np.int64, np.bool_): no length, an `item()` of its value.
    let is_numpy_scalar = value.hasattr("dtype")? && !value.hasattr("__len__")?;
    if is_numpy_scalar {
        let item = value.call_method0("item")?;
        if item.is_instance_of::<PyBool>()
            || item.is_instance_of::<PyInt>()
            || item.is_instance_of::<PyFloat>()
        {
            return value_of(&item, path);
        }
        return Err(not_a_value(value, path));
    }
    if let Ok(items) = value.try_iter().and_then(|i| {
        // Bytes iterate as numbers: not a vehicle value.
        if value.is_instance_of::<pyo3::types::PyBytes>() { Err(not_a_value(value, path)) } else { Ok(i) }
    }) {
        let array = items
            .enumerate()
            .map(|(i, item)| value_of(&item?, &format!("{path}[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(array));
    }
    Err(not_a_value(value, path))
}

/// The refusal of a value with no TOML form.
fn not_a_value(value: &Bound<'_, PyAny>, path: &str) -> PyErr {
    let given = value.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string());
    let kind = value.get_type().name().map_or_else(|_| "?".to_owned(), |n| n.to_string());
    EvldError::new_err(format!(
        "vehicle: `{path}` = {given} ({kind}): give a number, text, a bool, a list or a dict, as in a vehicle file"
    ))
}

/// The vehicle a dict describes, named "the vehicle dict" in messages.
pub fn spec_of(dict: &Bound<'_, PyDict>) -> PyResult<evld::io::VehicleSpec> {
    let table = table_of(dict, "")?;
    evld::io::VehicleSpec::from_table(table, std::path::Path::new("the vehicle dict"))
        .map_err(|e| crate::convert::evld_error(&evld::Error::from(e).context_of("reading the vehicle")))
}
