//! evld's one xlsx writer: sheets of text and numbers, bold where a cell heads a row or a
//! column, in a workbook whose properties carry a fixed date (the same content gives the same
//! bytes). The fitted model's datasheets and lookup table are built as [`Sheet`]s by the
//! workflows and written here.

use crate::error::IoError;
use rust_xlsxwriter::{DocProperties, ExcelDateTime, Format, Workbook, XlsxError};
use std::path::Path;

/// One cell of a [`Sheet`].
#[derive(Debug, Clone, PartialEq)]
pub enum SheetCell {
    /// Nothing written (a shorter column beside a longer one, a point outside the envelope).
    Empty,
    /// A text.
    Text(String),
    /// A text in bold (a column's or a row's heading).
    HeadingText(String),
    /// A number.
    Number(f64),
    /// A number in bold (a breakpoint heading a row or a column).
    HeadingNumber(f64),
}

/// One sheet: its name and its rows of cells, from cell A1.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sheet {
    /// Sheet name.
    pub name: String,
    /// `rows[r][c]` is the cell at row r, column c (0-based).
    pub rows: Vec<Vec<SheetCell>>,
}

impl Sheet {
    /// An empty sheet named `name`.
    pub fn new(name: impl Into<String>) -> Self {
        Self { name: name.into(), rows: Vec::new() }
    }

    /// The cell at row `r`, column `c`, set to `cell` (the rows and columns before it made
    /// [`SheetCell::Empty`] as needed).
    pub fn set(&mut self, r: usize, c: usize, cell: SheetCell) {
        if self.rows.len() <= r {
            self.rows.resize(r + 1, Vec::new());
        }
        let row = &mut self.rows[r];
        if row.len() <= c {
            row.resize(c + 1, SheetCell::Empty);
        }
        row[c] = cell;
    }
}

/// A fitted model on a regular grid, as the thesis's `Motor_Efficiency_map` and
/// `Power_loss_map` datasheets: speeds down the first column, torques across the first row.
#[derive(Debug, Clone, PartialEq)]
pub struct GridDatasheet {
    /// Sheet name.
    pub sheet: String,
    /// Top-left cell, saying what the cells are (e.g. "efficiency [%]").
    pub corner: String,
    /// Row speeds [rpm].
    pub speeds_rpm: Vec<f64>,
    /// Column torques [N·m].
    pub torques_nm: Vec<f64>,
    /// `cells[row][column]`; `None` outside the envelope.
    pub cells: Vec<Vec<Option<f64>>>,
}

impl GridDatasheet {
    /// The datasheet as a sheet: the corner, the torques across row 1, the speeds down
    /// column A, in bold.
    pub fn sheet(&self) -> Sheet {
        let mut header = vec![SheetCell::HeadingText(self.corner.clone())];
        header.extend(self.torques_nm.iter().map(|t| SheetCell::HeadingNumber(*t)));
        let mut rows = vec![header];
        for (speed, cells) in self.speeds_rpm.iter().zip(&self.cells) {
            let mut row = vec![SheetCell::HeadingNumber(*speed)];
            row.extend(cells.iter().map(|c| c.map_or(SheetCell::Empty, SheetCell::Number)));
            rows.push(row);
        }
        Sheet { name: self.sheet.clone(), rows }
    }
}

/// Sheet column `c` (0-based) of a workbook evld writes to `path`, refused past an xlsx
/// sheet's last column (16 384 columns) rather than wrapped.
fn xlsx_column(path: &Path, c: usize) -> Result<u16, IoError> {
    match u16::try_from(c) {
        Ok(column) if c < crate::csv_records::MAX_COLUMNS => Ok(column),
        _ => Err(IoError::Workbook {
            path: path.to_owned(),
            reason: format!(
                "{} columns, more than an xlsx sheet holds ({}): take larger grid steps",
                c + 1,
                crate::csv_records::MAX_COLUMNS
            ),
        }),
    }
}

/// An xlsx sheet's row `r` (0-based), refused past its last row (1 048 576 rows).
fn xlsx_row(path: &Path, r: usize) -> Result<u32, IoError> {
    const MAX_ROWS: usize = 1 << 20;
    match u32::try_from(r) {
        Ok(row) if r < MAX_ROWS => Ok(row),
        _ => Err(IoError::Workbook {
            path: path.to_owned(),
            reason: format!(
                "{} rows, more than an xlsx sheet holds ({MAX_ROWS}): take larger grid steps",
                r + 1
            ),
        }),
    }
}

/// A workbook whose properties carry a fixed date, so that the same content gives the same
/// bytes.
pub(crate) fn reproducible_workbook() -> Result<Workbook, XlsxError> {
    let mut workbook = Workbook::new();
    let created = ExcelDateTime::from_ymd(2019, 10, 1)?;
    workbook
        .set_properties(&DocProperties::new().set_creation_datetime(&created).set_comment("written by evld"));
    Ok(workbook)
}

/// Serialise `sheets` as one workbook, in their order; `path` is for messages.
///
/// # Errors
/// [`IoError::Workbook`] when a sheet is wider or longer than xlsx allows, or a name is not a
/// sheet name.
pub fn sheets_xlsx(path: &Path, sheets: &[Sheet]) -> Result<Vec<u8>, IoError> {
    let err = |e: XlsxError| IoError::Workbook { path: path.to_owned(), reason: e.to_string() };
    let mut workbook = reproducible_workbook().map_err(err)?;
    let bold = Format::new().set_bold();
    for sheet in sheets {
        let out = workbook.add_worksheet();
        out.set_name(&sheet.name).map_err(err)?;
        for (r, row) in sheet.rows.iter().enumerate() {
            let xr = xlsx_row(path, r)?;
            for (c, cell) in row.iter().enumerate() {
                if matches!(cell, SheetCell::Empty) {
                    continue;
                }
                let xc = xlsx_column(path, c)?;
                match cell {
                    SheetCell::Empty => {}
                    SheetCell::Text(s) => out.write_string(xr, xc, s).map(|_| ()).map_err(err)?,
                    SheetCell::HeadingText(s) => {
                        out.write_string_with_format(xr, xc, s, &bold).map(|_| ()).map_err(err)?;
                    }
                    SheetCell::Number(x) => out.write_number(xr, xc, *x).map(|_| ()).map_err(err)?,
                    SheetCell::HeadingNumber(x) => {
                        out.write_number_with_format(xr, xc, *x, &bold).map(|_| ()).map_err(err)?;
                    }
                }
            }
        }
    }
    workbook.save_to_buffer().map_err(err)
}

/// Serialise grid datasheets as one workbook (one sheet each); `path` is for messages.
///
/// # Errors
/// As [`sheets_xlsx`].
pub fn grid_xlsx(path: &Path, sheets: &[GridDatasheet]) -> Result<Vec<u8>, IoError> {
    sheets_xlsx(path, &sheets.iter().map(GridDatasheet::sheet).collect::<Vec<_>>())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sheet_wider_than_xlsx_is_refused_naming_the_file() {
        let mut sheet = Sheet::new("wide");
        sheet.set(0, crate::csv_records::MAX_COLUMNS, SheetCell::Number(1.0));
        let e = sheets_xlsx(Path::new("out.xlsx"), &[sheet]).unwrap_err().to_string();
        assert!(e.contains("out.xlsx") && e.contains("16385 columns"), "{e}");
    }

    #[test]
    fn the_same_sheets_give_the_same_bytes_and_empty_cells_are_not_written() {
        let mut a = Sheet::new("s");
        a.set(0, 0, SheetCell::HeadingText("x".into()));
        a.set(2, 1, SheetCell::Number(0.5));
        let mut b = a.clone();
        b.set(1, 3, SheetCell::Empty);
        let path = Path::new("t.xlsx");
        assert_eq!(sheets_xlsx(path, &[a]).unwrap(), sheets_xlsx(path, &[b]).unwrap());
    }
}
