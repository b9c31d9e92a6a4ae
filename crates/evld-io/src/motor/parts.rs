//! One part of a map (a worksheet or a CSV file) read into raw cells, long or grid, with
//! where each value came from.

use super::wpd::{looks_like_wpd, read_wpd};
use crate::cells::{Cell, CellTable, is_units_row, text_cell, text_cells};
use crate::csv_records::first_records;
use crate::dialect::{decode, prelude};
use crate::error::{IoError, Location};
use crate::grid::{looks_like_grid, parse_corner, read_grid};
use crate::long_table::{ColumnSpec, LongColumns, Origin, PercentCells, read_cells, read_text};
use crate::map_columns::{Chosen, LongChoice, MapFormat, MapReadOptions, choose_map_columns};
use crate::vocabulary::{Quantity, Unit};
use evld_sim::{MAX_MAP_POINTS, MotorEnvelope};
use std::path::{Path, PathBuf};

/// How the cells of one part (sheet or file) were laid out, for locating each point's cells.
#[derive(Debug, Clone)]
pub(crate) enum PartLayout {
    Long {
        speed_column: usize,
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
    Value,
}

impl RawPart {
    pub(crate) fn location(&self, i: usize, which: Which) -> Location {
        let (row, value_column) = self.cells.get(i).map_or((0, 0), |&(r, c)| (r as usize, usize::from(c)));
        let (row, column) = match (&self.layout, which) {
            // A digitized point's speed is its X cell, where its location is kept.
            (_, Which::Value) | (PartLayout::Pairs, Which::Speed) => (row, value_column),
            (PartLayout::Long { speed_column, .. }, Which::Speed) => (row, *speed_column),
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
        layout: PartLayout::Long { speed_column: choice.speed.index },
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
    let mut filled = table.rows.iter().filter(|(_, c)| c.iter().any(|c| !c.is_empty()));
    Some((filled.next()?.1.as_slice(), filled.next()?.1.as_slice()))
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
    let mut header: Vec<String> = header_cells.iter().map(Cell::label).collect();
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
    let choice = choose_map_columns(&header, options)
        .map_err(|r| header_error(&table.path, table.sheet.as_deref(), &header, r))?;
    let columns =
        read_cells(table, data_from, &long_specs(&header, &choice), (MAX_MAP_POINTS, "map points"))?;
    Ok((long_part(&table.path, table.sheet.clone(), header, choice, columns), Shape::Long))
}

/// A map from a CSV file.
pub(crate) fn part_from_csv(
    path: &Path,
    options: &MapReadOptions,
    notes: &mut Vec<String>,
) -> Result<(RawPart, Shape), IoError> {
    let bytes = std::fs::read(path).map_err(|source| IoError::Open { path: path.to_owned(), source })?;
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
