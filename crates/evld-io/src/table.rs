//! Reading numeric columns from CSV files and worksheets, with locations for every value.

use crate::error::{IoError, Location, column_letters, too_many};
use calamine::{Data, Reader};

use crate::input::read_input_bytes;
use crate::workbook::{open_workbook, unreadable_sheet};
use std::path::{Path, PathBuf};

/// Normalise a header cell so that "Speed [km/h]", "speed_kmh" and "SPEED (km/h)" compare equal.
///
/// Lower-case; units with slashes become one word (km/h → kmh, m/s → mps, rad/s → radps,
/// N·m → nm, % → pct); every run of other characters becomes one `_`.
pub fn normalize_header(cell: &str) -> String {
    let lowered = cell.trim().to_lowercase();
    let mut s = lowered
        .replace("km/h", "kmh")
        .replace("rad/s", "radps")
        .replace("m/s", "mps")
        .replace("n·m", "nm")
        .replace("n.m", "nm")
        .replace("n*m", "nm")
        .replace('%', "pct");
    s = s.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
    let mut out = String::with_capacity(s.len());
    for part in s.split('_').filter(|p| !p.is_empty()) {
        if !out.is_empty() {
            out.push('_');
        }
        out.push_str(part);
    }
    out
}

/// Which worksheet of a workbook to read.
#[derive(Debug, Clone, Copy)]
pub(crate) enum SheetChoice {
    /// The first sheet whose header satisfies the column choice.
    FirstMatching,
}

/// Whether a path names a workbook (by extension).
pub(crate) fn is_workbook(path: &Path) -> bool {
    matches!(
        path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref(),
        Some("xlsx" | "xlsm" | "xls" | "xlsb" | "ods")
    )
}

/// The header of a table: the cells as written and normalised.
#[derive(Debug, Clone)]
pub(crate) struct Header {
    pub written: Vec<String>,
    pub normalized: Vec<String>,
}

impl Header {
    fn new(written: Vec<String>) -> Self {
        let normalized = written.iter().map(|h| normalize_header(h)).collect();
        Self { written, normalized }
    }

    /// Index of the first column whose normalised name is one of `names`, with the name matched.
    pub fn find(&self, names: &[&'static str]) -> Option<(usize, &'static str)> {
        self.normalized.iter().enumerate().find_map(|(i, h)| names.iter().find(|n| **n == h).map(|n| (i, *n)))
    }
}

/// Numeric columns read from a table, one row per record, with the source row numbers.
#[derive(Debug, Clone)]
pub(crate) struct Columns {
    pub path: PathBuf,
    pub sheet: Option<String>,
    pub header: Header,
    /// The chosen column indices (0-based, in the file).
    pub indices: Vec<usize>,
    /// `values[c][r]`: chosen column c, record r.
    pub values: Vec<Vec<f64>>,
    /// 1-based file row of each record.
    pub rows: Vec<usize>,
}

impl Columns {
    /// Location of record `record` in chosen column `column`.
    pub fn location(&self, record: usize, column: usize) -> Location {
        let file_column = self.indices.get(column).copied().unwrap_or(0);
        Location {
            path: self.path.clone(),
            sheet: self.sheet.clone(),
            row: self.rows.get(record).copied().unwrap_or(0),
            column: self.column_name(file_column),
        }
    }

    fn column_name(&self, file_column: usize) -> String {
        column_label(self.sheet.is_some(), file_column, &self.header)
    }

    /// A cell error at `record`, chosen `column`.
    pub fn bad(&self, record: usize, column: usize, reason: impl Into<String>) -> IoError {
        IoError::BadCell { location: self.location(record, column), reason: reason.into() }
    }
}

fn column_label(workbook: bool, file_column: usize, header: &Header) -> String {
    let name = header.written.get(file_column).map_or("", String::as_str);
    if workbook {
        format!("{} ({name})", column_letters(file_column))
    } else {
        format!("{} ({name})", file_column + 1)
    }
}

/// A column chooser: from the header, the file columns to read (in order), or why it cannot.
pub(crate) type Chooser<'a> = &'a dyn Fn(&Header) -> Result<Vec<usize>, String>;

/// One raw cell, before it is known to be a number.
enum Raw<'a> {
    Number(f64),
    Text(&'a str),
    Empty,
    Other(String),
}

fn parse_cell(raw: Raw<'_>, quantity: &str, decimal_comma: bool) -> Result<Option<f64>, String> {
    let value = match raw {
        Raw::Empty => return Ok(None),
        Raw::Number(x) => x,
        Raw::Text(t) => {
            let t = t.trim();
            if t.is_empty() {
                return Ok(None);
            }
            match crate::dialect::parse_number(t, decimal_comma) {
                Some(n) if !n.value.is_finite() => {
                    return Err(crate::dialect::not_finite(quantity, n.value, t));
                }
                Some(n) if !n.percent => n.value,
                Some(_) => return Err(format!("{quantity} \"{t}\" is a percentage, not a {quantity}")),
                None => return Err(crate::dialect::not_a_number(quantity, t)),
            }
        }
        Raw::Other(what) => return Err(format!("{quantity}: the cell holds {what}, not a number")),
    };
    if value.is_finite() {
        Ok(Some(value))
    } else {
        Err(crate::dialect::not_finite(quantity, value, &value.to_string()))
    }
}

/// Push one record: all chosen cells empty → skipped (a blank row); some empty → error.
fn push_record(
    cells: &mut Vec<Result<Option<f64>, String>>,
    row: usize,
    out: &mut Columns,
    max_records: usize,
    what: &str,
) -> Result<(), IoError> {
    if cells.iter().all(|c| matches!(c, Ok(None))) {
        return Ok(());
    }
    if out.rows.len() >= max_records {
        return Err(too_many(&out.path, max_records, what));
    }
    let record = out.rows.len();
    out.rows.push(row);
    for (c, cell) in cells.drain(..).enumerate() {
        match cell {
            Ok(Some(v)) => out.values[c].push(v),
            Ok(None) => {
                return Err(out.bad(
                    record,
                    c,
                    "empty cell (blank, or part of a merged cell) where a number is needed",
                ));
            }
            Err(reason) => return Err(out.bad(record, c, reason)),
        }
    }
    Ok(())
}

/// Read the chosen numeric columns of a CSV file (header in its first record).
///
/// Its records come from [`crate::csv_records`], a large file's parts read in parallel;
/// results and errors are those of a serial read: rows keep their file order and line
/// numbers, and the first bad row in the file is the one reported.
pub(crate) fn read_csv(
    path: &Path,
    choose: Chooser<'_>,
    max_records: usize,
    what: &str,
) -> Result<Columns, IoError> {
    csv_columns(path, &read_input_bytes(path)?, choose, max_records, what)
}

/// [`read_csv`] of a text table's bytes already in memory (a file read, or data compiled in);
/// `path` names it in messages.
pub(crate) fn csv_columns(
    path: &Path,
    bytes: &[u8],
    choose: Chooser<'_>,
    max_records: usize,
    what: &str,
) -> Result<Columns, IoError> {
    // The dialect as for maps: encoding, delimiter, decimal comma, title lines, a units row.
    let decoded = crate::dialect::decode(path, bytes)?;
    let text = decoded.text.as_ref();
    let pre = crate::dialect::prelude(path, text)?;
    let data = crate::csv_records::Part::from(text.as_bytes(), pre.data_start, pre.data_line);
    let header = Header::new(pre.header);
    let indices = choose(&header).map_err(|reason| IoError::Header {
        path: path.to_owned(),
        sheet: None,
        reason,
        found: header.written.clone(),
    })?;
    let template = Columns {
        path: path.to_owned(),
        sheet: None,
        header,
        values: vec![Vec::new(); indices.len()],
        indices,
        rows: Vec::new(),
    };
    let parts: Vec<Result<Columns, IoError>> = {
        use rayon::prelude::*;
        data.cut()
            .into_par_iter()
            .map(|part| read_csv_rows(part, pre.dialect, template.clone(), max_records, what))
            .collect()
    };
    let mut out: Option<Columns> = None;
    for part in parts {
        let part = part?;
        match &mut out {
            None => out = Some(part),
            Some(all) => {
                if all.rows.len() + part.rows.len() > max_records {
                    return Err(too_many(path, max_records, what));
                }
                all.rows.extend(part.rows);
                for (column, values) in all.values.iter_mut().zip(part.values) {
                    column.extend(values);
                }
            }
        }
    }
    Ok(out.unwrap_or(template))
}

/// Parse the data records of `part` into `out`.
fn read_csv_rows(
    part: crate::csv_records::Part<'_>,
    dialect: crate::dialect::Dialect,
    mut out: Columns,
    max_records: usize,
    what: &str,
) -> Result<Columns, IoError> {
    let names: Vec<String> =
        out.indices.iter().map(|&i| out.header.written.get(i).cloned().unwrap_or_default()).collect();
    let mut cells: Vec<Result<Option<f64>, String>> = Vec::with_capacity(out.indices.len());
    let path = out.path.clone();
    crate::csv_records::for_each_record(&path, part, dialect.delimiter, |row, record| {
        // Numbers are ASCII, so only a cell that is not a number needs its text checked.
        cells.clear();
        for (&i, name) in out.indices.iter().zip(&names) {
            let cell = match record.get(i) {
                None => Raw::Empty,
                Some(bytes) => match std::str::from_utf8(bytes) {
                    Ok(text) => Raw::Text(text),
                    Err(_) => Raw::Other("text that is not UTF-8".to_owned()),
                },
            };
            cells.push(parse_cell(cell, name, dialect.decimal_comma));
        }
        push_record(&mut cells, row, &mut out, max_records, what)
    })?;
    Ok(out)
}

/// Read the chosen numeric columns of a worksheet (header in its first used row).
pub(crate) fn read_sheet(
    path: &Path,
    sheet: SheetChoice,
    choose: Chooser<'_>,
    max_records: usize,
    what: &str,
) -> Result<Columns, IoError> {
    let mut workbook = open_workbook(path)?;
    let names = workbook.sheet_names();
    let candidates: Vec<String> = match sheet {
        SheetChoice::FirstMatching => names.clone(),
    };
    let mut first_problem: Option<IoError> = None;
    for name in &candidates {
        let range = workbook.worksheet_range(name).map_err(|e| unreadable_sheet(path, name, &e))?;
        let Some((start_row, start_col)) = range.start() else {
            first_problem.get_or_insert(IoError::Format {
                path: path.to_owned(),
                reason: format!("sheet '{name}' is empty: a header row and data are needed"),
            });
            continue;
        };
        let (height, width) = range.get_size();
        if height.saturating_sub(1) > max_records {
            return Err(IoError::Format {
                path: path.to_owned(),
                reason: format!(
                    "sheet '{name}' has {} rows, more than the {max_records} {what} evld accepts",
                    height - 1
                ),
            });
        }
        let mut rows = range.rows();
        let header_cells: Vec<String> = rows
            .next()
            .map(|r| {
                r.iter()
                    .map(|c| match c {
                        Data::Empty => String::new(),
                        other => other.to_string(),
                    })
                    .collect()
            })
            .unwrap_or_default();
        // Header indices are relative to the range; file columns add start_col.
        let mut padded = vec![String::new(); start_col as usize];
        padded.extend(header_cells);
        padded.resize(start_col as usize + width, String::new());
        let header = Header::new(padded);
        let indices = match choose(&header) {
            Ok(i) => i,
            Err(reason) => {
                first_problem.get_or_insert(IoError::Header {
                    path: path.to_owned(),
                    sheet: Some(name.clone()),
                    reason,
                    found: header.written.iter().filter(|h| !h.is_empty()).cloned().collect(),
                });
                continue;
            }
        };
        let mut out = Columns {
            path: path.to_owned(),
            sheet: Some(name.clone()),
            header,
            values: vec![Vec::new(); indices.len()],
            indices,
            rows: Vec::new(),
        };
        let column_names: Vec<String> =
            out.indices.iter().map(|&i| out.header.written.get(i).cloned().unwrap_or_default()).collect();
        for (offset, row) in rows.enumerate() {
            let file_row = start_row as usize + offset + 2;
            let mut cells = out
                .indices
                .iter()
                .zip(&column_names)
                .map(|(&i, quantity)| {
                    let raw = match i.checked_sub(start_col as usize).and_then(|j| row.get(j)) {
                        None | Some(Data::Empty) => Raw::Empty,
                        Some(Data::Float(x)) => Raw::Number(*x),
                        Some(Data::Int(x)) => Raw::Number(*x as f64),
                        Some(Data::String(s)) => Raw::Text(s.as_str()),
                        Some(Data::Error(e)) => Raw::Other(format!("the formula error {e}")),
                        Some(Data::Bool(b)) => Raw::Other(format!("the logical value {b}")),
                        Some(other) => Raw::Other(format!("a date or duration ({other})")),
                    };
                    parse_cell(raw, quantity, false)
                })
                .collect();
            push_record(&mut cells, file_row, &mut out, max_records, what)?;
        }
        return Ok(out);
    }
    Err(first_problem.unwrap_or(IoError::Format {
        path: path.to_owned(),
        reason: "the workbook has no sheets".to_owned(),
    }))
}

/// Read from a CSV file or, for workbooks, from a sheet.
pub(crate) fn read_columns(
    path: &Path,
    sheet: SheetChoice,
    choose: Chooser<'_>,
    max_records: usize,
    what: &str,
) -> Result<Columns, IoError> {
    if is_workbook(path) {
        read_sheet(path, sheet, choose, max_records, what)
    } else {
        read_csv(path, choose, max_records, what)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_normalise_units() {
        assert_eq!(normalize_header("Speed [km/h]"), "speed_kmh");
        assert_eq!(normalize_header(" time (s) "), "time_s");
        assert_eq!(normalize_header("Torque [N·m]"), "torque_nm");
        assert_eq!(normalize_header("Efficiency [%]"), "efficiency_pct");
        assert_eq!(normalize_header("speed_rpm"), "speed_rpm");
        assert_eq!(normalize_header("Max Torque [Nm]"), "max_torque_nm");
        assert_eq!(normalize_header("speed [m/s]"), "speed_mps");
        assert_eq!(normalize_header("Speed [rad/s]"), "speed_radps");
    }
}
