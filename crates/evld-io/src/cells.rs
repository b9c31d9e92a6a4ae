//! A table of cells as a worksheet or a small text file holds them, with each cell's row and
//! column, for the readers that need every cell (grids, workbooks).

use crate::csv_records::{Part, for_each_record};
use crate::dialect::{Dialect, WrittenNumber, parse_number};
use crate::error::{IoError, Location, column_letters};
use crate::workbook::{open_workbook, unreadable_sheet};
use calamine::{Data, Reader};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// One cell.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Cell {
    /// Blank.
    Empty,
    /// A number. `percent`: the cell shows it as a percentage — a text cell written `87.76%`
    /// or a worksheet cell whose number format is a percentage — and `value` is then the
    /// fraction (0.8776) it stands for.
    Number { value: f64, percent: bool },
    /// Text that is not a number.
    Text(String),
    /// Something else: a formula error, a logical value, a date.
    Other(String),
}

impl Cell {
    /// The text of a cell used as a label (header or corner).
    pub fn label(&self) -> String {
        match self {
            Cell::Empty => String::new(),
            Cell::Number { value, .. } => value.to_string(),
            Cell::Text(t) | Cell::Other(t) => t.clone(),
        }
    }

    /// True for a blank cell.
    pub fn is_empty(&self) -> bool {
        matches!(self, Cell::Empty)
    }
}

impl From<WrittenNumber> for Cell {
    fn from(n: WrittenNumber) -> Self {
        if n.percent {
            Cell::Number { value: crate::units::pct_to_frac(n.value), percent: true }
        } else {
            Cell::Number { value: n.value, percent: false }
        }
    }
}

/// The cells of one sheet (or text file), rows as the file numbers them.
#[derive(Debug, Clone)]
pub(crate) struct CellTable {
    pub path: PathBuf,
    pub sheet: Option<String>,
    /// (1-based file row, cells from the first file column).
    pub rows: Vec<(usize, Vec<Cell>)>,
}

impl CellTable {
    /// The label of 0-based file column `column`: a letter in workbooks, a number in text.
    pub fn column_label(&self, column: usize) -> String {
        if self.sheet.is_some() { column_letters(column) } else { (column + 1).to_string() }
    }

    /// The location of a cell.
    pub fn location(&self, row: usize, column: usize, name: &str) -> Location {
        let label = self.column_label(column);
        Location {
            path: self.path.clone(),
            sheet: self.sheet.clone(),
            row,
            column: if name.is_empty() { label } else { format!("{label} ({name})") },
        }
    }

    /// An error at a cell.
    pub fn bad(&self, row: usize, column: usize, name: &str, reason: impl Into<String>) -> IoError {
        IoError::BadCell { location: self.location(row, column, name), reason: reason.into() }
    }

    /// Indices (into `rows`) of the rows with something in them, in order.
    pub fn filled_rows(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.rows.len()).filter(|&i| self.rows[i].1.iter().any(|c| !c.is_empty()))
    }

    /// Index (into `rows`) of the header: the first row with two or more labels, at least one
    /// of them text, after which a row with a number follows (a units row may lie between).
    pub fn header_index(&self) -> Option<usize> {
        let filled = |cells: &[Cell]| cells.iter().filter(|c| !c.is_empty()).count();
        let has_number = |cells: &[Cell]| cells.iter().any(|c| matches!(c, Cell::Number { .. }));
        let has_text = |cells: &[Cell]| cells.iter().any(|c| matches!(c, Cell::Text(_)));
        (0..self.rows.len()).find(|&i| {
            let cells = &self.rows[i].1;
            if filled(cells) < 2 || !has_text(cells) {
                return false;
            }
            let next = self.rows[i + 1..].iter().find(|(_, c)| filled(c) > 0);
            match next {
                None => true,
                Some((_, c)) if has_number(c) => true,
                Some((_, c)) => {
                    // A units row, then numbers.
                    is_units_row(c)
                        && self.rows[i + 1..]
                            .iter()
                            .filter(|(_, c)| filled(c) > 0)
                            .nth(1)
                            .is_none_or(|(_, c)| has_number(c))
                }
            }
        })
    }
}

/// A row of unit labels (`rpm`, `Nm`, `%`) under a header.
pub(crate) fn is_units_row(cells: &[Cell]) -> bool {
    cells.iter().any(|c| !c.is_empty())
        && cells.iter().all(|c| match c {
            Cell::Empty => true,
            Cell::Text(t) => crate::dialect::is_unit_label(t),
            _ => false,
        })
}

/// Every cell of a text table in its dialect (its records from [`crate::csv_records`]).
pub(crate) fn text_cells(path: &Path, text: &str, dialect: Dialect) -> Result<CellTable, IoError> {
    let mut rows = Vec::new();
    for_each_record(path, Part::from(text.as_bytes(), 0, 1), dialect.delimiter, |line, record| {
        let cells = record
            .iter()
            .map(|field| {
                // The text is UTF-8 and fields end at ASCII bytes: each field is UTF-8.
                let f = std::str::from_utf8(field).unwrap_or_default();
                text_cell(f.trim_start_matches('\u{feff}').trim(), dialect.decimal_comma)
            })
            .collect();
        rows.push((line, cells));
        Ok(())
    })?;
    Ok(CellTable { path: path.to_owned(), sheet: None, rows })
}

/// A text field (trimmed) as a cell.
pub(crate) fn text_cell(field: &str, decimal_comma: bool) -> Cell {
    if field.is_empty() {
        Cell::Empty
    } else {
        match parse_number(field, decimal_comma) {
            Some(n) => n.into(),
            None => Cell::Text(field.to_owned()),
        }
    }
}

/// The names of a workbook's sheets.
pub(crate) fn sheet_names(path: &Path) -> Result<Vec<String>, IoError> {
    Ok(open_workbook(path)?.sheet_names())
}

/// A number format that shows a percentage: a `%` outside quotes and escapes (`0.00%`).
fn is_percent_format(code: &str) -> bool {
    let mut quoted = false;
    let mut escaped = false;
    code.chars().any(|c| {
        let hit = c == '%' && !quoted && !escaped;
        escaped = c == '\\' && !escaped;
        if c == '"' {
            quoted = !quoted;
        }
        hit
    })
}

/// A worksheet value as a cell (`percent`: its number format shows a percentage).
fn cell_of(data: &Data, percent: bool) -> Cell {
    match data {
        Data::Empty => Cell::Empty,
        #[allow(clippy::cast_precision_loss, reason = "a cell's integer is a number like any other")]
        Data::Int(x) => Cell::Number { value: *x as f64, percent },
        Data::Float(x) => Cell::Number { value: *x, percent },
        Data::String(s) => {
            let s = s.trim();
            if s.is_empty() {
                Cell::Empty
            } else {
                match parse_number(s, false) {
                    Some(n) => n.into(),
                    None => Cell::Text(s.to_owned()),
                }
            }
        }
        Data::Error(e) => Cell::Other(format!("the formula error {e}")),
        Data::Bool(b) => Cell::Other(format!("the logical value {b}")),
        other => Cell::Other(format!("a date or duration ({other})")),
    }
}

fn too_many_rows(path: &Path, sheet: &str, max_rows: usize) -> IoError {
    IoError::Format {
        path: path.to_owned(),
        reason: format!("sheet '{sheet}' has more than the {max_rows} rows evld accepts"),
    }
}

fn empty_sheet(path: &Path, sheet: &str) -> IoError {
    IoError::Format {
        path: path.to_owned(),
        reason: format!("sheet '{sheet}' is empty: a header row and data are needed"),
    }
}

/// Every cell of a worksheet, with percent-formatted numbers marked (xlsx and xlsm: calamine
/// reads cell styles of those; other formats carry no format information here). Rows run
/// from the first used row to the last (blank ones included), each from column A to the
/// last used column.
pub(crate) fn sheet_cells(path: &Path, sheet: &str, max_rows: usize) -> Result<CellTable, IoError> {
    let mut workbook = open_workbook(path)?;
    if let calamine::Sheets::Xlsx(xlsx) = &mut workbook {
        return xlsx_cells(xlsx, path, sheet, max_rows);
    }
    range_cells(&mut workbook, path, sheet, max_rows)
}

/// A worksheet's cells through calamine's whole-sheet range (ods, xls, xlsb: no styles).
fn range_cells(
    workbook: &mut crate::source::Workbook,
    path: &Path,
    sheet: &str,
    max_rows: usize,
) -> Result<CellTable, IoError> {
    let range = workbook.worksheet_range(sheet).map_err(|e| unreadable_sheet(path, sheet, &e))?;
    let Some((start_row, start_col)) = range.start() else {
        return Err(empty_sheet(path, sheet));
    };
    let (height, _) = range.get_size();
    if height.saturating_sub(1) > max_rows {
        return Err(too_many_rows(path, sheet, max_rows));
    }
    let rows = range
        .rows()
        .enumerate()
        .map(|(r, row)| {
            let mut cells = vec![Cell::Empty; start_col as usize];
            cells.extend(row.iter().map(|data| cell_of(data, false)));
            (start_row as usize + r + 1, cells)
        })
        .collect();
    Ok(CellTable { path: path.to_owned(), sheet: Some(sheet.to_owned()), rows })
}

/// An xlsx (xlsm) worksheet's cells in one streaming pass over its XML, each with its style:
/// no whole-sheet range of values nor of styles is held beside the table (a million-row
/// sheet's cells are read once, and too many rows stop the read as soon as they are seen).
fn xlsx_cells(
    xlsx: &mut calamine::Xlsx<crate::source::InputReader>,
    path: &Path,
    sheet: &str,
    max_rows: usize,
) -> Result<CellTable, IoError> {
    // (1-based file row, cells from column A), in the order the sheet lists them.
    let mut rows: Vec<(usize, Vec<Cell>)> = Vec::new();
    let mut width = 0;
    for_each_xlsx_row(xlsx, path, sheet, max_rows, |row, cells| {
        width = width.max(cells.len());
        rows.push((row, cells));
        Ok(ControlFlow::Continue(()))
    })?;
    // Rows as a range holds them: in order, blank rows between used ones present, every row
    // as wide as the widest. A sheet lists its rows in order, each once; one that does not
    // (hand-written XML) is put in order and its repeated rows merged.
    let in_order = rows.windows(2).all(|w| w[0].0 + 1 == w[1].0);
    let mut table = if in_order { rows } else { ordered_rows(rows) };
    let Some(&(first, _)) = table.first() else {
        return Err(empty_sheet(path, sheet));
    };
    if table.len().saturating_sub(1) > max_rows
        || table.last().is_some_and(|(last, _)| last - first > max_rows)
    {
        return Err(too_many_rows(path, sheet, max_rows));
    }
    for (_, cells) in &mut table {
        cells.resize(width, Cell::Empty);
    }
    Ok(CellTable { path: path.to_owned(), sheet: Some(sheet.to_owned()), rows: table })
}

/// Call `each` with every row of an xlsx (xlsm) worksheet that holds a cell — its 1-based file
/// row and its cells from column A, percent formats marked — in the order the sheet lists
/// them, until it breaks; rows more than `max_rows` apart stop the read with an error.
pub(crate) fn for_each_xlsx_row(
    xlsx: &mut calamine::Xlsx<crate::source::InputReader>,
    path: &Path,
    sheet: &str,
    max_rows: usize,
    mut each: impl FnMut(usize, Vec<Cell>) -> Result<ControlFlow<()>, IoError>,
) -> Result<(), IoError> {
    let unreadable = |e: calamine::XlsxError| unreadable_sheet(path, sheet, &e);
    let mut reader = xlsx.worksheet_cells_reader(sheet).map_err(unreadable)?;
    let percent_style: Vec<bool> = reader
        .styles()
        .iter()
        .map(|s| s.number_format.as_ref().is_some_and(|f| is_percent_format(&f.format_code)))
        .collect();
    let mut first_row = None;
    let mut current: Option<(usize, Vec<Cell>)> = None;
    let mut width = 0;
    while let Some((cell, style)) = reader.next_cell_with_style_id().map_err(unreadable)? {
        let data = Data::from(cell.get_value().clone());
        if matches!(data, Data::Empty) {
            continue;
        }
        let (row, column) = cell.get_position();
        let (row, column) = (row as usize + 1, column as usize);
        if current.as_ref().is_none_or(|(r, _)| *r != row) {
            if first_row.is_some_and(|first: usize| row.abs_diff(first) > max_rows) {
                return Err(too_many_rows(path, sheet, max_rows));
            }
            first_row.get_or_insert(row);
            if let Some((done, cells)) = current.replace((row, Vec::with_capacity(width))) {
                width = width.max(cells.len());
                if each(done, cells)?.is_break() {
                    return Ok(());
                }
            }
        }
        let Some((_, cells)) = current.as_mut() else { continue };
        if cells.len() <= column {
            cells.resize(column + 1, Cell::Empty);
        }
        cells[column] = cell_of(&data, percent_style.get(style).copied().unwrap_or(false));
    }
    if let Some((row, cells)) = current {
        let _ = each(row, cells)?;
    }
    Ok(())
}

/// The first `count` rows of a sheet that hold a cell, when the workbook is one evld streams
/// (xlsx, xlsm): `None` for other formats, which are read whole.
pub(crate) fn xlsx_head(path: &Path, sheet: &str, count: usize) -> Result<Option<CellTable>, IoError> {
    let mut workbook = open_workbook(path)?;
    let calamine::Sheets::Xlsx(xlsx) = &mut workbook else { return Ok(None) };
    let mut rows = Vec::with_capacity(count);
    for_each_xlsx_row(xlsx, path, sheet, usize::MAX, |row, cells| {
        rows.push((row, cells));
        Ok(if rows.len() >= count { ControlFlow::Break(()) } else { ControlFlow::Continue(()) })
    })?;
    Ok(Some(CellTable { path: path.to_owned(), sheet: Some(sheet.to_owned()), rows }))
}

/// Call `each` with every row of an xlsx (xlsm) worksheet ([`for_each_xlsx_row`]).
pub(crate) fn stream_xlsx_rows(
    path: &Path,
    sheet: &str,
    max_rows: usize,
    each: impl FnMut(usize, Vec<Cell>) -> Result<ControlFlow<()>, IoError>,
) -> Result<(), IoError> {
    let mut workbook = open_workbook(path)?;
    let calamine::Sheets::Xlsx(xlsx) = &mut workbook else {
        return Err(IoError::Format {
            path: path.to_owned(),
            reason: format!("sheet '{sheet}': only xlsx and xlsm sheets are streamed"),
        });
    };
    for_each_xlsx_row(xlsx, path, sheet, max_rows, each)
}

/// Rows sorted by their number, a row listed twice merged, and the blank rows between used
/// ones inserted.
fn ordered_rows(mut rows: Vec<(usize, Vec<Cell>)>) -> Vec<(usize, Vec<Cell>)> {
    rows.sort_by_key(|(r, _)| *r);
    let mut table: Vec<(usize, Vec<Cell>)> = Vec::with_capacity(rows.len());
    for (row, cells) in rows {
        match table.last_mut() {
            Some((last, merged)) if *last == row => {
                merged.resize(merged.len().max(cells.len()), Cell::Empty);
                for (k, c) in cells.into_iter().enumerate() {
                    if !c.is_empty() {
                        merged[k] = c;
                    }
                }
            }
            _ => {
                if let Some(&(last, _)) = table.last() {
                    table.extend((last + 1..row).map(|blank| (blank, Vec::new())));
                }
                table.push((row, cells));
            }
        }
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The streaming xlsx read gives the whole-range read's table (values and layout; the
    /// range read carries no percent formats), on workbooks with gaps, offsets and formats.
    #[test]
    fn the_streaming_xlsx_read_is_the_range_read() {
        let dir = tempfile::tempdir().unwrap();
        let made = dir.path().join("gaps.xlsx");
        let mut wb = rust_xlsxwriter::Workbook::new();
        let ws = wb.add_worksheet().set_name("m").unwrap();
        let pct = rust_xlsxwriter::Format::new().set_num_format("0.00%");
        ws.write_string(2, 2, "speed [rpm]").unwrap();
        ws.write_string(2, 3, "efficiency [%]").unwrap();
        ws.write_number(3, 2, 1000.0).unwrap();
        ws.write_number_with_format(3, 3, 0.9, &pct).unwrap();
        ws.write_number(6, 4, 7.0).unwrap(); // a blank row between, a wider row
        ws.write_string(7, 2, "  ").unwrap();
        wb.save(&made).unwrap();
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut files = vec![(made, "m".to_owned())];
        files.push((root.join("data/motors/s3m3_standin.xlsx"), "map".into()));
        files.push((root.join("data/motors/s3m3_standin.xlsx"), "mechanical behaviour".into()));
        files.push((root.join("data/motors/public/advisor_mc_pm25_long.xlsx"), "Sheet1".into()));
        let unformatted = |t: &CellTable| -> Vec<(usize, Vec<Cell>)> {
            t.rows
                .iter()
                .map(|(r, cells)| {
                    let plain = cells
                        .iter()
                        .map(|c| match c {
                            Cell::Number { value, .. } => Cell::Number { value: *value, percent: false },
                            other => other.clone(),
                        })
                        .collect();
                    (*r, plain)
                })
                .collect()
        };
        for (path, sheet) in files {
            let streamed = sheet_cells(&path, &sheet, 2_000_000).unwrap();
            let mut workbook = open_workbook(&path).unwrap();
            let ranged = range_cells(&mut workbook, &path, &sheet, 2_000_000).unwrap();
            assert_eq!(unformatted(&streamed), unformatted(&ranged), "{} {sheet}", path.display());
            if sheet == "m" {
                assert_eq!(streamed.rows[1].1[3], Cell::Number { value: 0.9, percent: true });
                assert_eq!(streamed.rows.iter().map(|(r, _)| *r).collect::<Vec<_>>(), vec![3, 4, 5, 6, 7, 8]);
            }
        }
        // Too many rows stop the read; rows listed out of order are put in order and merged.
        let too_many = sheet_cells(&root.join("data/motors/s3m3_standin.xlsx"), "map", 10).unwrap_err();
        assert!(too_many.to_string().contains("more than the 10 rows"), "{too_many}");
        let n = |v: f64| Cell::Number { value: v, percent: false };
        let rows = ordered_rows(vec![(5, vec![n(1.0)]), (3, vec![n(2.0)]), (5, vec![Cell::Empty, n(3.0)])]);
        assert_eq!(rows, vec![(3, vec![n(2.0)]), (4, vec![]), (5, vec![n(1.0), n(3.0)])]);
    }
}
