//! Chosen numeric columns of a long table (one point a row), from text in any dialect or from a
//! worksheet's cells, with each value's file row.
//!
//! Text is where a big map's reading time goes: its records come from [`crate::csv_records`]
//! in parts read in parallel, and numbers are parsed by `fast-float2` from the fields' bytes;
//! results and errors are those of a serial read (rows in file order, the first bad row of
//! the file reported).

use crate::cells::{Cell, CellTable};
use crate::csv_records::{Part, for_each_record};
use crate::dialect::{Dialect, parse_number};
use crate::error::{IoError, Location, too_many};
use std::path::Path;

/// What a percentage cell (`87.76%`, or a percent-formatted worksheet cell) means in a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PercentCells {
    /// The column is in percent: the shown number (87.76).
    Percent,
    /// The column is a fraction: the fraction (0.8776).
    Fraction,
    /// The column is not an efficiency: a percentage is an error.
    Refused,
}

/// One column to read.
#[derive(Debug, Clone)]
pub(crate) struct ColumnSpec {
    /// 0-based file column.
    pub index: usize,
    /// The header as written, for messages.
    pub name: String,
    pub percent: PercentCells,
}

/// The values read, in each column's own unit.
#[derive(Debug, Clone, Default)]
pub(crate) struct LongColumns {
    /// `values[c][r]`: spec c, record r.
    pub values: Vec<Vec<f64>>,
    /// 1-based file row of each record.
    pub rows: Vec<u32>,
    /// Per spec: how many of its cells were percentages (text `%` or a percent format).
    pub percent_cells: Vec<usize>,
}

impl LongColumns {
    fn new(columns: usize) -> Self {
        Self { values: vec![Vec::new(); columns], rows: Vec::new(), percent_cells: vec![0; columns] }
    }

    fn append(&mut self, other: LongColumns) {
        self.rows.extend(other.rows);
        for (mine, theirs) in self.values.iter_mut().zip(other.values) {
            mine.extend(theirs);
        }
        for (mine, theirs) in self.percent_cells.iter_mut().zip(other.percent_cells) {
            *mine += theirs;
        }
    }
}

/// Where the records come from, for messages.
pub(crate) struct Origin<'a> {
    pub path: &'a Path,
    pub sheet: Option<&'a str>,
}

impl Origin<'_> {
    fn bad(&self, row: usize, column_label: &str, spec: &ColumnSpec, reason: String) -> IoError {
        IoError::BadCell {
            location: Location {
                path: self.path.to_owned(),
                sheet: self.sheet.map(str::to_owned),
                row,
                column: format!("{column_label} ({})", spec.name),
            },
            reason,
        }
    }

    fn label(&self, index: usize) -> String {
        if self.sheet.is_some() { crate::error::column_letters(index) } else { (index + 1).to_string() }
    }
}

/// A cell's value in its column's unit, `None` for a blank, or why it is not usable.
fn value_of(
    number: Option<(f64, bool)>,
    text: &str,
    spec: &ColumnSpec,
) -> Result<Option<(f64, bool)>, String> {
    let Some((value, percent)) = number else {
        return if text.trim().is_empty() {
            Ok(None)
        } else {
            Err(crate::dialect::not_a_number(&spec.name, text.trim()))
        };
    };
    if !value.is_finite() {
        let written = if text.is_empty() { value.to_string() } else { text.to_owned() };
        return Err(crate::dialect::not_finite(&spec.name, value, &written));
    }
    if !percent {
        return Ok(Some((value, false)));
    }
    match spec.percent {
        PercentCells::Percent => Ok(Some((value * 100.0, true))),
        PercentCells::Fraction => Ok(Some((value, true))),
        PercentCells::Refused => Err(format!(
            "{} {}% is a percentage, but the column is not an efficiency",
            spec.name,
            value * 100.0
        )),
    }
}

/// Push one record; all cells blank: a blank row, skipped; some blank: an error.
fn push(
    out: &mut LongColumns,
    cells: &[Option<(f64, bool)>],
    row: usize,
    origin: &Origin<'_>,
    specs: &[ColumnSpec],
    max: usize,
    what: &str,
) -> Result<(), IoError> {
    if cells.iter().all(Option::is_none) {
        return Ok(());
    }
    if out.rows.len() >= max {
        return Err(too_many(origin.path, max, what));
    }
    for (c, (cell, spec)) in cells.iter().zip(specs).enumerate() {
        let Some((value, percent)) = *cell else {
            return Err(origin.bad(
                row,
                &origin.label(spec.index),
                spec,
                "empty cell (blank, or part of a merged cell) where a number is needed".to_owned(),
            ));
        };
        out.values[c].push(value);
        out.percent_cells[c] += usize::from(percent);
    }
    out.rows.push(row as u32);
    Ok(())
}

/// Read `specs` from the data lines of `text` (from byte `data_start`, file line `data_line`),
/// its parts in parallel ([`crate::csv_records`]).
pub(crate) fn read_text(
    origin: &Origin<'_>,
    text: &str,
    (data_start, data_line): (usize, usize),
    dialect: Dialect,
    specs: &[ColumnSpec],
    (max, what): (usize, &str),
) -> Result<LongColumns, IoError> {
    let parts: Vec<Result<LongColumns, IoError>> = {
        use rayon::prelude::*;
        Part::from(text.as_bytes(), data_start, data_line)
            .cut()
            .into_par_iter()
            .map(|part| read_part(origin, part, dialect, specs, (max, what)))
            .collect()
    };
    let mut out = LongColumns::new(specs.len());
    for part in parts {
        let part = part?;
        if out.rows.len() + part.rows.len() > max {
            return Err(too_many(origin.path, max, what));
        }
        out.append(part);
    }
    Ok(out)
}

fn read_part(
    origin: &Origin<'_>,
    part: Part<'_>,
    dialect: Dialect,
    specs: &[ColumnSpec],
    (max, what): (usize, &str),
) -> Result<LongColumns, IoError> {
    let mut out = LongColumns::new(specs.len());
    let expected_rows = crate::csv_records::count_byte(part.bytes, part.line_end) + 1;
    out.rows.reserve(expected_rows);
    for v in &mut out.values {
        v.reserve(expected_rows);
    }
    let mut cells: Vec<Option<(f64, bool)>> = vec![None; specs.len()];
    for_each_record(origin.path, part, dialect.delimiter, |line, record| {
        for (k, spec) in specs.iter().enumerate() {
            let field = record.get(spec.index).unwrap_or_default();
            // The usual cell, a plain number: parsed from its bytes, nothing else looked at
            // (but for a `.` in a decimal-comma file: `1.000` there is one thousand, refused).
            let number = match fast_float2::parse::<f64, _>(field) {
                Ok(value) if !(dialect.decimal_comma && field.contains(&b'.')) => Some((value, false)),
                _ => std::str::from_utf8(field)
                    .ok()
                    .and_then(|f| parse_number(f, dialect.decimal_comma))
                    .map(|n| {
                        if n.percent { (crate::units::pct_to_frac(n.value), true) } else { (n.value, false) }
                    }),
            };
            // The cell's text for a message: one that is no number, or beyond a double's range.
            let text = if number.is_some_and(|n| n.0.is_finite()) {
                ""
            } else {
                std::str::from_utf8(field).unwrap_or("?")
            };
            cells[k] = value_of(number, text, spec)
                .map_err(|reason| origin.bad(line, &origin.label(spec.index), spec, reason))?;
        }
        push(&mut out, &cells, line, origin, specs, max, what)
    })?;
    Ok(out)
}

/// Read `specs` from the rows of a cell table after the header (index `data_from` on).
pub(crate) fn read_cells(
    table: &CellTable,
    data_from: usize,
    specs: &[ColumnSpec],
    limit: (usize, &str),
) -> Result<LongColumns, IoError> {
    let origin = Origin { path: &table.path, sheet: table.sheet.as_deref() };
    let mut reader = CellRows::new(origin, specs, limit);
    for (row, row_cells) in table.rows.iter().skip(data_from) {
        reader.read(*row, row_cells)?;
    }
    Ok(reader.out)
}

/// Records read from rows of cells one at a time (a table's, or a streamed sheet's).
pub(crate) struct CellRows<'a> {
    origin: Origin<'a>,
    specs: &'a [ColumnSpec],
    limit: (usize, &'a str),
    cells: Vec<Option<(f64, bool)>>,
    pub out: LongColumns,
}

impl<'a> CellRows<'a> {
    pub fn new(origin: Origin<'a>, specs: &'a [ColumnSpec], limit: (usize, &'a str)) -> Self {
        Self { origin, specs, limit, cells: vec![None; specs.len()], out: LongColumns::new(specs.len()) }
    }

    /// Read file row `row`'s cells.
    pub fn read(&mut self, row: usize, row_cells: &[Cell]) -> Result<(), IoError> {
        let origin = &self.origin;
        for (k, spec) in self.specs.iter().enumerate() {
            let cell = row_cells.get(spec.index).unwrap_or(&Cell::Empty);
            let read = match cell {
                Cell::Empty => Ok(None),
                Cell::Number { value, percent } => value_of(Some((*value, *percent)), "", spec),
                Cell::Text(t) => value_of(None, t, spec),
                Cell::Other(what) => Err(format!("{}: the cell holds {what}, not a number", spec.name)),
            };
            self.cells[k] =
                read.map_err(|reason| origin.bad(row, &origin.label(spec.index), spec, reason))?;
        }
        let (max, what) = self.limit;
        push(&mut self.out, &self.cells, row, origin, self.specs, max, what)
    }
}
