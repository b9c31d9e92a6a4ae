//! A table a notebook holds (a pandas or polars DataFrame, a dict of arrays, an N×3 array),
//! handed over by the Python package as its column names and columns and read as the CSV
//! file it would be saved as ([`evld::io::source::memory_table_csv`]): the same header
//! vocabulary, units rows, unit inference and notes as a file, and errors that name its row
//! (the names are row 1, as in the file pandas read) and column.

use crate::convert::evld_error;
use evld::io::source::{MemoryColumn, memory_table_csv, with_input_bytes};
use evld::io::{MapReadOptions, MotorMapInput};
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use std::path::Path;

/// One column from Python: float64 numbers, or text cells (`None` empty).
#[derive(FromPyObject)]
pub enum Column<'py> {
    /// Numbers (NaN an empty cell).
    Numbers(PyReadonlyArray1<'py, f64>),
    /// Text cells.
    Text(Vec<Option<String>>),
}

/// A table from Python: (column names, columns).
pub type Table<'py> = (Vec<String>, Vec<Column<'py>>);

/// Read `table`, named `name` in messages, with `read` (a reader of evld-io given the path
/// that names the table's bytes).
fn read_table<T>(
    py: Python<'_>,
    name: &str,
    table: &Table<'_>,
    what: &str,
    read: impl FnOnce(&Path) -> Result<T, evld::io::IoError> + Send,
) -> PyResult<T>
where
    T: Send,
{
    let held = [held_table(name, table, what)?];
    let fail = |e: evld::io::IoError| evld_error(&evld::Error::from(e).context_of(what));
    py.detach(|| with_held(&held, || read(&held[0].0))).map_err(fail)
}

/// `table`'s bytes as the CSV file it would be saved as, named `name` ([`with_held`] reads
/// them by that name).
pub fn held_table(
    name: &str,
    table: &Table<'_>,
    what: &str,
) -> PyResult<(std::path::PathBuf, std::sync::Arc<[u8]>)> {
    let path = Path::new(name);
    let (names, columns) = table;
    let columns: Vec<MemoryColumn<'_>> = columns
        .iter()
        .map(|c| match c {
            Column::Numbers(a) => a.as_slice().map(MemoryColumn::Numbers),
            Column::Text(t) => Ok(MemoryColumn::Text(t)),
        })
        .collect::<Result<_, _>>()?;
    let bytes = memory_table_csv(path, names, &columns)
        .map_err(|e| evld_error(&evld::Error::from(e).context_of(what)))?;
    Ok((path.to_owned(), bytes))
}

/// Run `f` with every one of `held` read by its name ([`with_input_bytes`]).
pub fn with_held<R>(held: &[(std::path::PathBuf, std::sync::Arc<[u8]>)], f: impl FnOnce() -> R) -> R {
    match held.split_first() {
        None => f(),
        Some(((name, bytes), rest)) => with_input_bytes(name, bytes.clone(), || with_held(rest, f)),
    }
}

/// A motor map from a table, read as a file of that table would be.
pub fn map_from_table(
    py: Python<'_>,
    name: &str,
    table: &Table<'_>,
    options: &MapReadOptions,
) -> PyResult<MotorMapInput> {
    read_table(py, name, table, "reading the motor map", |path| evld::io::read_motor_map_with(path, options))
}

/// A torque envelope from a table, read as a file of that table would be.
pub fn envelope_from_table(
    py: Python<'_>,
    name: &str,
    table: &Table<'_>,
    options: &MapReadOptions,
) -> PyResult<evld::sim::MotorEnvelope> {
    let options = MapReadOptions { sheet: None, ..options.clone() };
    read_table(py, name, table, "reading the torque envelope", |path| {
        evld::io::read_envelope_with(path, &options)
    })
}
