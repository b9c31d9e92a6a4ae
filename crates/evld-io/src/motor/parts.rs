//! One part of a map (a worksheet or a CSV file) read into raw cells, long or grid, with
//! where each value came from.

use super::wpd::{looks_like_wpd, read_wpd};
use crate::cells::{
    Cell, CellTable, is_units_row, sheet_cells, stream_xlsx_rows, text_cell, text_cells, xlsx_head,
};
use crate::csv_records::first_records;
use crate::dialect::{decode, prelude};
use crate::error::{IoError, Location};
use crate::grid::{looks_like_grid, parse_corner, read_grid};
use crate::long_table::{CellRows, ColumnSpec, LongColumns, Origin, PercentCells, read_cells, read_text};
use crate::map_columns::{Chosen, LongChoice, MapFormat, MapReadOptions, choose_map_columns};
use crate::vocabulary::{Quantity, Unit};
use evld_sim::{MAX_MAP_POINTS, MotorEnvelope};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// How the cells of one part (sheet or file) were laid out, for locating each point's cells.
#[derive(Debug, Clone)]
pub(crate) enum PartLayout {
    Long {
        speed_column: usize,
        torque_column: usize,
    },
    /// Column pairs (a digitized export): each point's speed in its cell's column, its torque
    /// right of it.
    Pairs,
    Grid {
        header_row: usize,
        axis_column: usize,
        speed_down: bool,
    },
}

/// The points of one part in their columns' units, before the map's rules are applied.
#[derive(Debug, Clone)]
pub(crate) struct RawPart {
    pub(crate) path: PathBuf,
    pub(crate) sheet: Option<String>,
    pub(crate) speed: Vec<f64>,
    pub(crate) torque: Vec<f64>,
    pub(crate) value: Vec<f64>,
    /// Units of speed, torque and the value.
    pub(crate) units: [Unit; 3],
    /// The value is an efficiency whose unit is read from the values (no unit written).
    pub(crate) value_unit_from_values: bool,
    /// `torque` holds the mechanical power P (in `units[1]`, W or kW): T = P/ω.
    pub(crate) torque_from_power: bool,
    /// The torque (or power) column's header.
    pub(crate) torque_name: String,
    pub(crate) value_quantity: Quantity,
    pub(crate) value_name: String,
    pub(crate) percent_cells: usize,
    /// (1-based row, 0-based column) of each value cell.
    pub(crate) cells: Vec<(u32, u16)>,
    /// The label of each file column.
    pub(crate) labels: Vec<String>,
    pub(crate) layout: PartLayout,
    pub(crate) blank_cells: usize,
}

#[derive(Clone, Copy)]
pub(crate) enum Which {
    Speed,
    Torque,
    Value,
}

impl RawPart {
    pub(crate) fn location(&self, i: usize, which: Which) -> Location {
        let (row, value_column) = self.cells.get(i).map_or((0, 0), |&(r, c)| (r as usize, usize::from(c)));
        let (row, column) = match (&self.layout, which) {
            // A digitized point's speed is its X cell, where its location is kept; its torque
            // the Y cell right of it.
            (_, Which::Value) | (PartLayout::Pairs, Which::Speed) => (row, value_column),
            (PartLayout::Pairs, Which::Torque) => (row, value_column + 1),
            (PartLayout::Long { speed_column, .. }, Which::Speed) => (row, *speed_column),
            (PartLayout::Long { torque_column, .. }, Which::Torque) => (row, *torque_column),
            // A grid's speeds run down its axis column or along its header row, its torques
            // the other way.
            (PartLayout::Grid { header_row, axis_column, speed_down }, which) => {
                if matches!(which, Which::Speed) == *speed_down {
                    (row, *axis_column)
                } else {
                    (*header_row, value_column)
                }
            }
        };
        let letter = if self.sheet.is_some() {
            crate::error::column_letters(column)
        } else {
            (column + 1).to_string()
        };
        let name = self.labels.get(column).map_or("", String::as_str);
        Location {
            path: self.path.clone(),
            sheet: self.sheet.clone(),
            row,
            column: if name.is_empty() { letter } else { format!("{letter} ({name})") },
        }
    }

    pub(crate) fn bad(&self, i: usize, which: Which, reason: String) -> IoError {
        IoError::BadCell { location: self.location(i, which), reason }
    }

    pub(crate) fn where_(&self) -> String {
        let sheet = self.sheet.as_ref().map(|s| format!(", sheet '{s}'")).unwrap_or_default();
        format!("{}{sheet}", self.path.display())
    }
}

pub(crate) fn percent_rule(quantity: Quantity, unit: Unit) -> PercentCells {
    match (quantity, unit) {
        (Quantity::Efficiency, Unit::Percent) => PercentCells::Percent,
        (Quantity::Efficiency, _) => PercentCells::Fraction,
        _ => PercentCells::Refused,
    }
}

pub(crate) fn long_specs(header: &[String], choice: &LongChoice) -> Vec<ColumnSpec> {
    let spec = |c: Chosen, q: Quantity| ColumnSpec {
        index: c.index,
        name: header.get(c.index).cloned().unwrap_or_default(),
        percent: percent_rule(q, c.unit),
    };
    vec![
        spec(choice.speed, Quantity::Speed),
        spec(choice.torque, Quantity::Torque),
        spec(choice.value, choice.value_quantity),
    ]
}

pub(crate) fn long_part(
    path: &Path,
    sheet: Option<String>,
    header: Vec<String>,
    choice: LongChoice,
    columns: LongColumns,
) -> RawPart {
    let LongColumns { mut values, rows, percent_cells } = columns;
    let value = values.pop().unwrap_or_default();
    let torque = values.pop().unwrap_or_default();
    let speed = values.pop().unwrap_or_default();
    let value_column = choice.value.index as u16;
    RawPart {
        path: path.to_owned(),
        sheet,
        speed,
        torque,
        value,
        units: [choice.speed.unit, choice.torque.unit, choice.value.unit],
        value_unit_from_values: choice.value.unit_from_values,
        torque_from_power: choice.torque_from_power,
        torque_name: header.get(choice.torque.index).cloned().unwrap_or_default(),
        value_quantity: choice.value_quantity,
        value_name: header.get(choice.value.index).cloned().unwrap_or_default(),
        percent_cells: percent_cells.get(2).copied().unwrap_or(0),
        cells: rows.into_iter().map(|r| (r, value_column)).collect(),
        labels: header,
        layout: PartLayout::Long { speed_column: choice.speed.index, torque_column: choice.torque.index },
        blank_cells: 0,
    }
}

pub(crate) fn header_error(path: &Path, sheet: Option<&str>, header: &[String], reason: String) -> IoError {
    IoError::Header {
        path: path.to_owned(),
        sheet: sheet.map(str::to_owned),
        reason,
        found: header.iter().filter(|h| !h.is_empty()).cloned().collect(),
    }
}

/// How a part's cells were laid out.
#[derive(Debug)]
pub(crate) enum Shape {
    /// One point per row.
    Long,
    /// One axis across, the other down.
    Grid,
    /// Digitized contours (WebPlotDigitizer), with the envelope dataset's envelope if any.
    Digitized(Option<MotorEnvelope>),
}

/// The first two rows of a table with something in them.
fn first_two_rows(table: &CellTable) -> Option<(&[Cell], &[Cell])> {
    let mut filled = table.filled_rows();
    Some((table.rows[filled.next()?].1.as_slice(), table.rows[filled.next()?].1.as_slice()))
}

/// A map from a table of cells (a worksheet, or a text file in grid or digitized layout).
pub(crate) fn part_from_cells(
    table: &CellTable,
    options: &MapReadOptions,
    notes: &mut Vec<String>,
) -> Result<(RawPart, Shape), IoError> {
    let digitized = first_two_rows(table).is_some_and(|(names, axes)| looks_like_wpd(names, axes));
    if digitized || options.format == MapFormat::Wpd {
        let contours = read_wpd(table, options, notes)?;
        let part = RawPart {
            path: table.path.clone(),
            sheet: table.sheet.clone(),
            speed: contours.speed,
            torque: contours.torque,
            value: contours.level_frac,
            units: [contours.units[0], contours.units[1], Unit::Fraction],
            value_unit_from_values: false,
            torque_from_power: false,
            torque_name: "Y".to_owned(),
            value_quantity: Quantity::Efficiency,
            value_name: "the dataset's level".to_owned(),
            percent_cells: 0,
            cells: contours.cells,
            labels: contours.labels,
            layout: PartLayout::Pairs,
            blank_cells: 0,
        };
        return Ok((part, Shape::Digitized(contours.envelope)));
    }
    let header_index = table.header_index().ok_or_else(|| IoError::Format {
        path: table.path.clone(),
        reason: format!(
            "{}no header row found: a row of column names (or a grid corner and torques) followed by numbers is needed",
            table.sheet.as_ref().map(|s| format!("sheet '{s}': ")).unwrap_or_default()
        ),
    })?;
    let (_, header_cells) = &table.rows[header_index];
    if looks_like_grid(header_cells) {
        let corner_column = header_cells.iter().position(|c| !c.is_empty()).unwrap_or(0);
        let corner_text = header_cells[corner_column].label();
        let corner = parse_corner(&corner_text, &options.units)
            .map_err(|reason| table.bad(table.rows[header_index].0, corner_column, "", reason))?;
        let grid = read_grid(table, header_index, corner, MAX_MAP_POINTS)?;
        let part = RawPart {
            path: table.path.clone(),
            sheet: table.sheet.clone(),
            units: [
                if corner.down.0 == Quantity::Speed { corner.down.1 } else { corner.across.1 },
                if corner.down.0 == Quantity::Torque { corner.down.1 } else { corner.across.1 },
                corner.cells.1,
            ],
            value_unit_from_values: false,
            torque_from_power: false,
            torque_name: String::new(),
            value_quantity: corner.cells.0,
            value_name: corner_text,
            percent_cells: grid.percent_cells,
            cells: grid.cells,
            labels: grid.column_labels,
            layout: PartLayout::Grid {
                header_row: grid.header_row,
                axis_column: grid.axis_column,
                speed_down: corner.down.0 == Quantity::Speed,
            },
            blank_cells: grid.blank,
            speed: grid.speed,
            torque: grid.torque,
            value: grid.value,
        };
        return Ok((part, Shape::Grid));
    }
    let (header, data_from) = long_header(table, header_index);
    let choice = choose_map_columns(&header, options)
        .map_err(|r| header_error(&table.path, table.sheet.as_deref(), &header, r))?;
    let columns =
        read_cells(table, data_from, &long_specs(&header, &choice), (MAX_MAP_POINTS, "map points"))?;
    Ok((long_part(&table.path, table.sheet.clone(), header, choice, columns), Shape::Long))
}

/// A long table's header (a units row under it appended as ` [unit]`) and the index of its
/// first data row.
fn long_header(table: &CellTable, header_index: usize) -> (Vec<String>, usize) {
    let mut header: Vec<String> = table.rows[header_index].1.iter().map(Cell::label).collect();
    let mut data_from = header_index + 1;
    if let Some((_, next)) = table.rows.get(header_index + 1)
        && is_units_row(next)
    {
        for (name, unit) in header.iter_mut().zip(next) {
            let unit = unit.label();
            let unit = unit.trim().trim_start_matches(['[', '(']).trim_end_matches([']', ')']);
            if !unit.is_empty() {
                *name = format!("{name} [{unit}]");
            }
        }
        data_from += 1;
    }
    (header, data_from)
}

/// How many of a sheet's first rows decide whether it is a long table to stream.
const HEAD_ROWS: usize = 64;

/// A map from a worksheet. A long table in an xlsx workbook is streamed: its layout and
/// columns are read from the sheet's first rows, then its rows go one at a time into the
/// chosen columns, so a million-row sheet is never held as cells. Any other sheet — a grid,
/// digitized contours, a table whose header the first rows do not settle, rows listed out of
/// order, an ods, xls or xlsb workbook — is read whole ([`part_from_cells`]), with the same
/// results and errors.
pub(crate) fn part_from_sheet(
    path: &Path,
    sheet: &str,
    options: &MapReadOptions,
    notes: &mut Vec<String>,
) -> Result<(RawPart, Shape), IoError> {
    if let Some(part) = streamed_long_part(path, sheet, options)? {
        return Ok((part, Shape::Long));
    }
    part_from_cells(&sheet_cells(path, sheet, MAX_MAP_POINTS)?, options, notes)
}

/// The long table of an xlsx sheet, streamed; `None` when the sheet is not one to stream.
fn streamed_long_part(
    path: &Path,
    sheet: &str,
    options: &MapReadOptions,
) -> Result<Option<RawPart>, IoError> {
    let Some(head) = xlsx_head(path, sheet, HEAD_ROWS)? else { return Ok(None) };
    if options.format == MapFormat::Wpd || first_two_rows(&head).is_some_and(|(n, a)| looks_like_wpd(n, a)) {
        return Ok(None);
    }
    // The header must be settled by the head: a data row with a number under it there.
    let Some(header_index) = head.header_index() else { return Ok(None) };
    let (header, data_from) = long_header(&head, header_index);
    let has_number = |cells: &[Cell]| cells.iter().any(|c| matches!(c, Cell::Number { .. }));
    if looks_like_grid(&head.rows[header_index].1)
        || !head.rows[data_from.min(head.rows.len())..].iter().any(|(_, c)| has_number(c))
    {
        return Ok(None);
    }
    let Ok(choice) = choose_map_columns(&header, options) else { return Ok(None) };
    let specs = long_specs(&header, &choice);
    let first_data_row = head.rows[data_from].0;
    let origin = Origin { path, sheet: Some(sheet) };
    let mut reader = CellRows::new(origin, &specs, (MAX_MAP_POINTS, "map points"));
    let mut last_row = 0;
    let mut in_order = true;
    stream_xlsx_rows(path, sheet, MAX_MAP_POINTS, |row, cells| {
        if row <= last_row {
            in_order = false;
            return Ok(ControlFlow::Break(()));
        }
        last_row = row;
        if row >= first_data_row {
            reader.read(row, &cells)?;
        }
        Ok(ControlFlow::Continue(()))
    })?;
    if !in_order {
        return Ok(None);
    }
    Ok(Some(long_part(path, Some(sheet.to_owned()), header, choice, reader.out)))
}

/// A map from a CSV file.
pub(crate) fn part_from_csv(
    path: &Path,
    options: &MapReadOptions,
    notes: &mut Vec<String>,
) -> Result<(RawPart, Shape), IoError> {
    let bytes = crate::input::read_input_bytes(path)?;
    let decoded = decode(path, &bytes)?;
    notes.extend(decoded.note);
    let text = decoded.text.as_ref();
    let pre = prelude(path, text)?;
    notes.extend(pre.notes.iter().cloned());
    let header_cells: Vec<Cell> =
        pre.header.iter().map(|h| text_cell(h, pre.dialect.decimal_comma)).collect();
    // WebPlotDigitizer's two header rows: the file's first two records.
    let first = first_records(path, text.as_bytes(), pre.dialect.delimiter, 2)?;
    let cells_of = |record: &Vec<String>| -> Vec<Cell> {
        record.iter().map(|f| text_cell(f, pre.dialect.decimal_comma)).collect()
    };
    let digitized = match first.as_slice() {
        [names, axes] => looks_like_wpd(&cells_of(names), &cells_of(axes)),
        _ => false,
    };
    if digitized || options.format == MapFormat::Wpd || looks_like_grid(&header_cells) {
        let table = text_cells(path, text, pre.dialect)?;
        return part_from_cells(&table, options, notes);
    }
    let choice =
        choose_map_columns(&pre.header, options).map_err(|r| header_error(path, None, &pre.header, r))?;
    let origin = Origin { path, sheet: None };
    let columns = read_text(
        &origin,
        text,
        (pre.data_start, pre.data_line),
        pre.dialect,
        &long_specs(&pre.header, &choice),
        (MAX_MAP_POINTS, "map points"),
    )?;
    Ok((long_part(path, None, pre.header, choice, columns), Shape::Long))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A part with its header's trailing blank labels dropped (a sheet read whole pads every
    /// row to the widest; a streamed header row ends at its last cell).
    fn normalized(part: Result<(RawPart, Shape), IoError>) -> String {
        match part {
            Ok((mut part, shape)) => {
                while part.labels.last().is_some_and(String::is_empty) {
                    part.labels.pop();
                }
                format!("{part:?} {shape:?}")
            }
            Err(e) => e.to_string(),
        }
    }

    fn whole(path: &Path, sheet: &str) -> String {
        let table = sheet_cells(path, sheet, MAX_MAP_POINTS);
        normalized(table.and_then(|t| part_from_cells(&t, &MapReadOptions::default(), &mut Vec::new())))
    }

    fn streamed(path: &Path, sheet: &str) -> String {
        normalized(part_from_sheet(path, sheet, &MapReadOptions::default(), &mut Vec::new()))
    }

    /// A streamed long sheet gives the part, or the error, of the sheet read whole: with title
    /// rows above the header, a units row, percent formats, blank rows and a wider row, a bad
    /// cell; sheets it must not stream (a grid, a header the first rows do not settle) fall back.
    #[test]
    fn a_streamed_long_sheet_is_the_sheet_read_whole() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("made.xlsx");
        let mut wb = rust_xlsxwriter::Workbook::new();
        let pct = rust_xlsxwriter::Format::new().set_num_format("0.0%");
        let ws = wb.add_worksheet().set_name("long").unwrap();
        ws.write_string(0, 0, "Motor map, bench 4").unwrap();
        for (c, h) in ["speed", "torque", "efficiency"].iter().enumerate() {
            ws.write_string(2, c as u16 + 1, *h).unwrap();
        }
        for (c, u) in ["rpm", "Nm", "%"].iter().enumerate() {
            ws.write_string(3, c as u16 + 1, *u).unwrap();
        }
        for r in 0..200_u32 {
            let row = 4 + r + r / 50; // a blank row every 50
            ws.write_number(row, 1, 500.0 * f64::from(1 + r / 10)).unwrap();
            ws.write_number(row, 2, 5.0 * f64::from(1 + r % 10)).unwrap();
            ws.write_number_with_format(row, 3, 0.80 + 0.001 * f64::from(r % 97), &pct).unwrap();
        }
        ws.write_string(300, 5, "a note further right").unwrap();
        let bad = wb.add_worksheet().set_name("bad").unwrap();
        for (c, h) in ["speed_rpm", "torque_nm", "efficiency_pct"].iter().enumerate() {
            bad.write_string(0, c as u16, *h).unwrap();
        }
        for r in 1..100_u32 {
            bad.write_number(r, 0, f64::from(r) * 100.0).unwrap();
            if r == 77 {
                bad.write_string(r, 1, "ten").unwrap();
            } else {
                bad.write_number(r, 1, 10.0).unwrap();
            }
            bad.write_number(r, 2, 90.0).unwrap();
        }
        let late = wb.add_worksheet().set_name("late").unwrap();
        for r in 0..HEAD_ROWS as u32 + 5 {
            late.write_string(r, 0, format!("note {r}")).unwrap();
        }
        for (c, h) in ["speed_rpm", "torque_nm", "efficiency_pct"].iter().enumerate() {
            late.write_string(HEAD_ROWS as u32 + 5, c as u16, *h).unwrap();
        }
        for r in 0..20_u32 {
            late.write_number(HEAD_ROWS as u32 + 6 + r, 0, 1000.0 + 100.0 * f64::from(r)).unwrap();
            late.write_number(HEAD_ROWS as u32 + 6 + r, 1, 10.0 + f64::from(r % 4)).unwrap();
            late.write_number(HEAD_ROWS as u32 + 6 + r, 2, 90.0).unwrap();
        }
        let grid = wb.add_worksheet().set_name("grid").unwrap();
        grid.write_string(0, 0, "efficiency [%] speed [rpm] \\ torque [Nm]").unwrap();
        for c in 1..4_u16 {
            grid.write_number(0, c, 10.0 * f64::from(c)).unwrap();
        }
        for r in 1..4_u32 {
            grid.write_number(r, 0, 1000.0 * f64::from(r)).unwrap();
            for c in 1..4_u16 {
                grid.write_number(r, c, 85.0 + f64::from(c)).unwrap();
            }
        }
        wb.save(&path).unwrap();
        for sheet in ["long", "bad", "late", "grid"] {
            assert_eq!(streamed(&path, sheet), whole(&path, sheet), "sheet {sheet}");
        }
        // The long sheets were streamed (not read whole by the fall-back), the others not.
        let options = MapReadOptions::default();
        assert!(streamed_long_part(&path, "long", &options).unwrap().is_some());
        assert!(streamed_long_part(&path, "bad", &options).is_err());
        assert!(
            streamed(&path, "bad").contains("row 78, column B (torque_nm)"),
            "{}",
            streamed(&path, "bad")
        );
        assert!(streamed_long_part(&path, "late", &options).unwrap().is_none());
        assert!(streamed_long_part(&path, "grid", &options).unwrap().is_none());
        // The bundled workbooks.
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        for file in ["data/motors/s3m3_standin.xlsx", "data/motors/public/advisor_mc_pm25_long.xlsx"] {
            let path = root.join(file);
            let mut streamed_sheets = 0;
            for sheet in crate::cells::sheet_names(&path).unwrap() {
                assert_eq!(streamed(&path, &sheet), whole(&path, &sheet), "{file} '{sheet}'");
                streamed_sheets +=
                    usize::from(streamed_long_part(&path, &sheet, &options).is_ok_and(|p| p.is_some()));
            }
            assert!(streamed_sheets > 0, "{file}");
        }
    }
}
