//! A table of cells as a worksheet or a small text file holds them, with each cell's row and
//! column, for the readers that need every cell (grids, workbooks).

use crate::dialect::{Dialect, WrittenNumber, lines_from, parse_number, split_fields};
use crate::error::{IoError, Location, column_letters};
use crate::table::open_workbook;
use calamine::{Data, Reader};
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
            Cell::Text(t) => {
                let t = t.trim().trim_start_matches(['[', '(']).trim_end_matches([']', ')']);
                crate::vocabulary::Unit::parse(t).is_some()
            }
            _ => false,
        })
}

/// Every cell of a text table in its dialect.
pub(crate) fn text_cells(path: &Path, text: &str, dialect: Dialect) -> CellTable {
    let rows = lines_from(text, 0, 1)
        .map(|line| {
            let cells = split_fields(line.text, dialect.delimiter)
                .iter()
                .map(|f| {
                    let f = f.trim_start_matches('\u{feff}').trim();
                    if f.is_empty() {
                        Cell::Empty
                    } else {
                        match parse_number(f, dialect.decimal_comma) {
                            Some(n) => n.into(),
                            None => Cell::Text(f.to_owned()),
                        }
                    }
                })
                .collect();
            (line.number, cells)
        })
        .collect();
    CellTable { path: path.to_owned(), sheet: None, rows }
}

/// The names of a workbook's sheets.
pub(crate) fn sheet_names(path: &Path) -> Result<Vec<String>, IoError> {
    Ok(open_workbook(path)?.sheet_names())
}

/// Every cell of a worksheet, with percent-formatted numbers marked (xlsx and xlsm: calamine
/// reads cell styles of those; other formats carry no format information here).
pub(crate) fn sheet_cells(path: &Path, sheet: &str, max_rows: usize) -> Result<CellTable, IoError> {
    let mut workbook = open_workbook(path)?;
    let range = workbook.worksheet_range(sheet).map_err(|e| IoError::Format {
        path: path.to_owned(),
        reason: format!("sheet '{sheet}' cannot be read: {e}"),
    })?;
    let styles = workbook.worksheet_style(sheet).ok();
    let Some((start_row, start_col)) = range.start() else {
        return Err(IoError::Format {
            path: path.to_owned(),
            reason: format!("sheet '{sheet}' is empty: a header row and data are needed"),
        });
    };
    let (height, _) = range.get_size();
    if height.saturating_sub(1) > max_rows {
        return Err(IoError::Format {
            path: path.to_owned(),
            reason: format!("sheet '{sheet}' has {} rows, more than the {max_rows} evld accepts", height - 1),
        });
    }
    let is_percent = |row: u32, col: u32| {
        styles.as_ref().and_then(|s| s.get((row, col))).and_then(|s| s.number_format.as_ref()).is_some_and(
            |f| {
                // A '%' outside quotes and escapes: Excel's percentage formats ("0.00%").
                let mut quoted = false;
                let mut escaped = false;
                f.format_code.chars().any(|c| {
                    let hit = c == '%' && !quoted && !escaped;
                    escaped = c == '\\' && !escaped;
                    if c == '"' {
                        quoted = !quoted;
                    }
                    hit
                })
            },
        )
    };
    let rows = range
        .rows()
        .enumerate()
        .map(|(r, row)| {
            let file_row = start_row + r as u32;
            let mut cells = vec![Cell::Empty; start_col as usize];
            cells.extend(row.iter().enumerate().map(|(c, data)| {
                let file_col = start_col + c as u32;
                let number = |value: f64| Cell::Number { value, percent: is_percent(file_row, file_col) };
                match data {
                    Data::Empty => Cell::Empty,
                    Data::Float(x) => number(*x),
                    Data::Int(x) => number(*x as f64),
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
            }));
            (file_row as usize + 1, cells)
        })
        .collect();
    Ok(CellTable { path: path.to_owned(), sheet: Some(sheet.to_owned()), rows })
}
