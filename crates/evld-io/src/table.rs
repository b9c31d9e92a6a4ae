//! Reading numeric columns from CSV files and worksheets, with locations for every value.

use crate::error::{IoError, Location, column_letters, too_many};
use calamine::{Data, Reader};

use crate::source::{InputReader, Workbook, open_workbook_by_name};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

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

/// The largest an input may be [bytes]: a text file's size, or a zip-based workbook's parts
/// inflated and summed. 1000 MB by default, far above any motor map (the 1 000 000-point map
/// is 60 MB of text).
static MAX_INPUT_BYTES: AtomicU64 = AtomicU64::new(1_000_000_000);

/// Set the limit on an input's size ([`MAX_INPUT_BYTES`]; `--max-input-mb`), for every reader
/// of the process (those running in parallel too).
pub fn set_max_input_bytes(bytes: u64) {
    MAX_INPUT_BYTES.store(bytes, Ordering::Relaxed);
}

/// The limit on an input's size [bytes] ([`set_max_input_bytes`]).
pub fn max_input_bytes() -> u64 {
    MAX_INPUT_BYTES.load(Ordering::Relaxed)
}

/// Refuse, before opening it, an input that is not a regular file: a FIFO would block the
/// read forever, a device (`/dev/zero`, `/dev/urandom`) never ends, a folder is no table.
pub(crate) fn check_regular(path: &Path) -> Result<(), IoError> {
    if crate::source::held_bytes(path)?.is_some() {
        return Ok(());
    }
    let meta = std::fs::metadata(path).map_err(|source| IoError::Open { path: path.to_owned(), source })?;
    match crate::output::special_kind(&meta) {
        None => Ok(()),
        Some(kind) => Err(IoError::Format {
            path: path.to_owned(),
            reason: format!("is {kind}, not a file evld can read: give a regular file"),
        }),
    }
}

/// An input's bytes, at most [`MAX_INPUT_BYTES`] of them: a regular file only
/// ([`check_regular`]), refused before it is read when the file system says it is larger,
/// and while it is read when it grows past the limit (the size a file system reports is not
/// always the size read).
///
/// # Errors
/// [`IoError::Open`] when it cannot be read, [`IoError::Format`] for a special file or one
/// beyond the limit.
pub fn read_input_bytes(path: &Path) -> Result<Vec<u8>, IoError> {
    use std::io::Read as _;
    let open_error = |source| IoError::Open { path: path.to_owned(), source };
    if let Some(held) = crate::source::held_bytes(path)? {
        return Ok(held.as_slice().to_vec());
    }
    check_regular(path)?;
    let limit = MAX_INPUT_BYTES.load(Ordering::Relaxed);
    let too_big = |size: u64| IoError::Format {
        path: path.to_owned(),
        reason: format!(
            "the file is {}{:.1} MB, beyond the {:.0} MB limit on an input (a motor map of a million points is about 60 MB); --max-input-mb raises the limit",
            if size > limit { "" } else { "more than " },
            size as f64 / 1e6,
            limit as f64 / 1e6
        ),
    };
    let size = std::fs::metadata(path).map_err(open_error)?.len();
    if size > limit {
        return Err(too_big(size));
    }
    let file = std::fs::File::open(path).map_err(open_error)?;
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes).map_err(open_error)?;
    if bytes.len() as u64 > limit {
        return Err(too_big(limit));
    }
    Ok(bytes)
}

/// [`read_input_bytes`] as UTF-8 text (a fit.json, a vehicle file).
///
/// # Errors
/// As [`read_input_bytes`], and [`IoError::Format`] when the bytes are not UTF-8.
pub fn read_input_text(path: &Path) -> Result<String, IoError> {
    String::from_utf8(read_input_bytes(path)?).map_err(|e| IoError::Format {
        path: path.to_owned(),
        reason: format!(
            "not UTF-8 text (byte {} of the file): expected a text file (JSON, TOML)",
            e.utf8_error().valid_up_to()
        ),
    })
}

/// Refuse a zip-based workbook (xlsx, xlsm, xlsb, ods) whose parts inflate beyond the limit,
/// from the sizes its central directory declares, before anything is decompressed. A file
/// that is not a zip archive (xls) passes to its reader.
fn check_inflated_size(path: &Path) -> Result<(), IoError> {
    let limit = MAX_INPUT_BYTES.load(Ordering::Relaxed);
    let Ok(mut archive) = zip::ZipArchive::new(InputReader::open(path)?) else { return Ok(()) };
    let (mut total, mut largest) = (0_u64, (0_u64, String::new()));
    for i in 0..archive.len() {
        let Ok(part) = archive.by_index_raw(i) else { continue };
        let name = part.name().map_or_else(|_| format!("part {i}"), std::borrow::Cow::into_owned);
        total = total.saturating_add(part.size());
        if part.size() > largest.0 {
            largest = (part.size(), name.clone());
        }
        // Numbers compress about 5–20 to 1; a part that inflates 100-fold to over 50 MB holds
        // the same bytes over and over (five million identical rows, one enormous cell).
        let ratio = part.size() / part.compressed_size().max(1);
        if part.size() > 50_000_000 && ratio > 100 {
            return Err(IoError::Format {
                path: path.to_owned(),
                reason: format!(
                    "its part {} inflates {ratio}-fold, from {:.1} MB to {:.0} MB: a zip bomb or a sheet of one row repeated, not a motor map",
                    name,
                    part.compressed_size() as f64 / 1e6,
                    part.size() as f64 / 1e6
                ),
            });
        }
    }
    if total > limit {
        return Err(IoError::Format {
            path: path.to_owned(),
            reason: format!(
                "the workbook inflates to {:.1} MB ({} alone to {:.1} MB), beyond the {:.0} MB limit: a zip bomb, or a sheet far larger than a motor map; --max-input-mb raises the limit",
                total as f64 / 1e6,
                largest.1,
                largest.0 as f64 / 1e6,
                limit as f64 / 1e6
            ),
        });
    }
    Ok(())
}

/// A worksheet calamine could not read. A part that inflates past the size the workbook's
/// zip directory declares for it (a forged size hiding a zip bomb from
/// [`check_inflated_size`]) is stopped by the zip reader at that size; the message says so
/// in words instead of as the zip crate's I/O error.
pub(crate) fn unreadable_sheet(path: &Path, sheet: &str, error: &dyn std::fmt::Display) -> IoError {
    let text = error.to_string();
    let reason = if text.contains("larger than its declared uncompressed size") {
        format!(
            "sheet '{sheet}' cannot be read: it inflates beyond the size the workbook's zip directory declares for it (a forged or damaged workbook; reading stopped at the declared size)"
        )
    } else {
        format!("sheet '{sheet}' cannot be read: {text}")
    };
    IoError::Format { path: path.to_owned(), reason }
}

/// Open a workbook, with errors that say what the file is not.
pub(crate) fn open_workbook(path: &Path) -> Result<Workbook, IoError> {
    if !crate::source::is_held(path)
        && let Err(source) = std::fs::metadata(path)
    {
        return Err(IoError::Open { path: path.to_owned(), source });
    }
    check_regular(path)?;
    check_inflated_size(path)?;
    open_workbook_by_name(path)?.map_err(|e| {
        let named = path.extension().map(|x| x.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
        let reason = match workbook_kind(path) {
            // A workbook of one kind under another's name (an .ods saved as .xlsx).
            Some(kind) if kind != named => {
                format!("the file is an {} workbook named .{named}: rename it .{kind}", kind.to_uppercase())
            }
            // A text file (a CSV saved under a workbook's name): say so.
            _ if looks_like_text(path) => format!(
                "the file is text, not a workbook (no zip or OLE container): if it is a table of values, name it .csv (it was read as .{named})"
            ),
            _ => format!("not a readable spreadsheet (xlsx, xlsm, xls, xlsb or ods): {e}"),
        };
        IoError::Format { path: path.to_owned(), reason }
    })
}

/// Whether the file's first 4 KiB are UTF-8 text without NUL bytes (a workbook is a zip or an
/// OLE container: binary from its first bytes).
fn looks_like_text(path: &Path) -> bool {
    use std::io::Read as _;
    let mut head = Vec::with_capacity(4096);
    let Ok(reader) = InputReader::open(path) else { return false };
    if reader.take(4096).read_to_end(&mut head).is_err() || head.is_empty() {
        return false;
    }
    // The last character may be cut by the 4 KiB limit.
    let valid = match std::str::from_utf8(&head) {
        Ok(_) => true,
        Err(e) => e.error_len().is_none(),
    };
    valid && !head.contains(&0)
}

/// The kind of a zip-based workbook by its parts (`xlsx`, `xlsb`, `ods`), whatever its name.
fn workbook_kind(path: &Path) -> Option<&'static str> {
    let archive = zip::ZipArchive::new(InputReader::open(path).ok()?).ok()?;
    let has = |name: &str| archive.file_names().any(|n| n.is_ok_and(|n| n == name));
    if has("content.xml") && has("mimetype") {
        Some("ods")
    } else if has("xl/workbook.bin") {
        Some("xlsb")
    } else if has("xl/workbook.xml") {
        Some("xlsx")
    } else {
        None
    }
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
