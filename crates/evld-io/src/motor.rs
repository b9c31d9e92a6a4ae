//! Motor inputs: efficiency (or loss) maps in long or grid layout, from CSV in any dialect or
//! from any worksheet (the thesis workbook among them), and torque envelopes.

use crate::cells::{Cell, CellTable, is_units_row, sheet_cells, sheet_names, text_cells};
use crate::dialect::{decode, prelude};
use crate::error::{IoError, Location};
use crate::grid::{looks_like_grid, parse_corner, read_grid};
use crate::long_table::{ColumnSpec, LongColumns, Origin, PercentCells, read_cells, read_text};
use crate::map_columns::{Chosen, Duplicates, LongChoice, MapReadOptions, choose_column, choose_map_columns};
use crate::table::is_workbook;
use crate::vocabulary::{Quantity, Unit};
use evld_sim::{EfficiencyMap, MAX_MAP_POINTS, MapPoint, MotorEnvelope, SimError};
use std::path::{Path, PathBuf};

/// Worksheet of the thesis layout with the motoring map.
pub const MAP_SHEET: &str = "map";
/// Worksheet of the thesis layout with the envelope.
pub const ENVELOPE_SHEET: &str = "mechanical behaviour";
/// Worksheet with the generating quadrant (an evld addition to the thesis layout).
pub const GENERATING_SHEET: &str = "map generating";

/// Points with |T| below this fraction of the peak torque, in a map with both quadrants, are
/// no-load points: left out and counted.
pub const NO_LOAD_TORQUE_FRACTION: f64 = 0.005;

/// How a map file was laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapLayout {
    /// Workbook with sheets `map`, `mechanical behaviour` and optionally `map generating`.
    ThesisWorkbook,
    /// CSV with one point per row.
    CsvLong,
    /// CSV grid: one axis across, the other down, values in the cells.
    CsvGrid,
    /// A worksheet with one point per row.
    WorkbookLong,
    /// A worksheet grid.
    WorkbookGrid,
}

/// Points the reader left out, by reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LeftOut {
    /// Blank grid cells (no data).
    pub blank_cells: usize,
    /// No-load points with an efficiency of exactly 0 or 100 % (zero speed or torque), or
    /// with |T| below 0.5 % of the peak torque in a map with both quadrants.
    pub no_load: usize,
    /// Exact repeats of another row, merged.
    pub duplicates_merged: usize,
    /// Repeats with different efficiencies, averaged (`Duplicates::Mean`).
    pub duplicates_averaged: usize,
    /// Generating points of a loss map whose loss is at least |P_mech| (the machine draws
    /// power while braking): no efficiency in (0, 1) expresses them.
    pub loss_above_power: usize,
}

/// A motor map as read, with where each point came from.
#[derive(Debug, Clone)]
pub struct MotorMapInput {
    /// The validated points, SI.
    pub map: EfficiencyMap,
    /// The envelope found in the same file (`mechanical behaviour` sheet), if any.
    pub envelope: Option<MotorEnvelope>,
    /// Layout detected.
    pub layout: MapLayout,
    /// Where each point came from (same order as the map), for later diagnostics.
    pub sources: PointSources,
    /// Suspicious but legal findings, one line each.
    pub warnings: Vec<String>,
    /// What the reader detected or did (dialect, encoding, skipped lines, left-out points).
    pub notes: Vec<String>,
    /// Points left out, by reason.
    pub left_out: LeftOut,
}

/// Where each map point came from, kept compact (8 bytes a point, the file and sheet names
/// once), so that a million-point map does not carry a million path copies.
#[derive(Debug, Clone, Default)]
pub struct PointSources {
    path: PathBuf,
    /// Sheet (workbooks) and the label of each column of each part read.
    parts: Vec<(Option<String>, Vec<String>)>,
    /// (1-based row, 0-based column, part) per point.
    entries: Vec<(u32, u16, u16)>,
}

impl PointSources {
    /// Number of points recorded.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when no point is recorded.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The location of point `index`: file, sheet, row, column of its efficiency (or loss) cell.
    pub fn get(&self, index: usize) -> Option<Location> {
        let &(row, column, part) = self.entries.get(index)?;
        let (sheet, labels) = self.parts.get(usize::from(part))?;
        let column = usize::from(column);
        let letter =
            if sheet.is_some() { crate::error::column_letters(column) } else { (column + 1).to_string() };
        let label = match labels.get(column).filter(|n| !n.is_empty()) {
            Some(name) => format!("{letter} ({name})"),
            None => letter,
        };
        Some(Location { path: self.path.clone(), sheet: sheet.clone(), row: row as usize, column: label })
    }
}

/// How the cells of one part (sheet or file) were laid out, for locating each point's cells.
#[derive(Debug, Clone)]
enum PartLayout {
    Long { speed_column: usize },
    Grid { header_row: usize, axis_column: usize, speed_down: bool },
}

/// The points of one part in their columns' units, before the map's rules are applied.
#[derive(Debug, Clone)]
struct RawPart {
    path: PathBuf,
    sheet: Option<String>,
    speed: Vec<f64>,
    torque: Vec<f64>,
    value: Vec<f64>,
    /// Units of speed, torque and the value.
    units: [Unit; 3],
    value_quantity: Quantity,
    value_name: String,
    percent_cells: usize,
    /// (1-based row, 0-based column) of each value cell.
    cells: Vec<(u32, u16)>,
    /// The label of each file column.
    labels: Vec<String>,
    layout: PartLayout,
    blank_cells: usize,
}

#[derive(Clone, Copy)]
enum Which {
    Speed,
    Value,
}

impl RawPart {
    fn location(&self, i: usize, which: Which) -> Location {
        let (row, value_column) = self.cells.get(i).map_or((0, 0), |&(r, c)| (r as usize, usize::from(c)));
        let (row, column) = match (&self.layout, which) {
            (_, Which::Value) => (row, value_column),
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

    fn bad(&self, i: usize, which: Which, reason: String) -> IoError {
        IoError::BadCell { location: self.location(i, which), reason }
    }

    fn where_(&self) -> String {
        let sheet = self.sheet.as_ref().map(|s| format!(", sheet '{s}'")).unwrap_or_default();
        format!("{}{sheet}", self.path.display())
    }
}

fn percent_rule(quantity: Quantity, unit: Unit) -> PercentCells {
    match (quantity, unit) {
        (Quantity::Efficiency, Unit::Percent) => PercentCells::Percent,
        (Quantity::Efficiency, _) => PercentCells::Fraction,
        _ => PercentCells::Refused,
    }
}

fn long_specs(header: &[String], choice: &LongChoice) -> Vec<ColumnSpec> {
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

fn long_part(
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
        value_quantity: choice.value_quantity,
        value_name: header.get(choice.value.index).cloned().unwrap_or_default(),
        percent_cells: percent_cells.get(2).copied().unwrap_or(0),
        cells: rows.into_iter().map(|r| (r, value_column)).collect(),
        labels: header,
        layout: PartLayout::Long { speed_column: choice.speed.index },
        blank_cells: 0,
    }
}

fn header_error(path: &Path, sheet: Option<&str>, header: &[String], reason: String) -> IoError {
    IoError::Header {
        path: path.to_owned(),
        sheet: sheet.map(str::to_owned),
        reason,
        found: header.iter().filter(|h| !h.is_empty()).cloned().collect(),
    }
}

/// A map from a table of cells (a worksheet, or a text file in grid layout).
fn part_from_cells(table: &CellTable, options: &MapReadOptions) -> Result<(RawPart, bool), IoError> {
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
        return Ok((part, true));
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
    Ok((long_part(&table.path, table.sheet.clone(), header, choice, columns), false))
}

/// A map from a CSV file.
fn part_from_csv(
    path: &Path,
    options: &MapReadOptions,
    notes: &mut Vec<String>,
) -> Result<(RawPart, bool), IoError> {
    let bytes = std::fs::read(path).map_err(|source| IoError::Open { path: path.to_owned(), source })?;
    let decoded = decode(path, &bytes)?;
    notes.extend(decoded.note);
    let text = decoded.text.as_ref();
    let pre = prelude(path, text)?;
    notes.extend(pre.notes.iter().cloned());
    let header_cells: Vec<Cell> = pre
        .header
        .iter()
        .map(|h| match crate::dialect::parse_number(h, pre.dialect.decimal_comma) {
            Some(n) => n.into(),
            None if h.is_empty() => Cell::Empty,
            None => Cell::Text(h.clone()),
        })
        .collect();
    if looks_like_grid(&header_cells) {
        let table = text_cells(path, text, pre.dialect);
        return part_from_cells(&table, options);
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
    Ok((long_part(path, None, pre.header, choice, columns), false))
}

/// Read a motor map with the default options (see [`read_motor_map_with`]).
pub fn read_motor_map(path: &Path) -> Result<MotorMapInput, IoError> {
    read_motor_map_with(path, &MapReadOptions::default())
}

/// Read a motor efficiency (or loss) map: CSV in any dialect, long or grid; a workbook's
/// `--sheet`, else the thesis layout (sheets `map`, `map generating`, `mechanical behaviour`)
/// when its `map` sheet is there, else the workbook's only sheet.
pub fn read_motor_map_with(path: &Path, options: &MapReadOptions) -> Result<MotorMapInput, IoError> {
    let mut notes = Vec::new();
    let mut parts = Vec::new();
    let mut envelope = None;
    let layout = if is_workbook(path) {
        let names = sheet_names(path)?;
        let find =
            |wanted: &str| names.iter().find(|n| n.trim().eq_ignore_ascii_case(wanted.trim())).cloned();
        if let Some(wanted) = &options.sheet {
            let sheet = find(wanted).ok_or_else(|| IoError::MissingSheet {
                path: path.to_owned(),
                sheet: wanted.clone(),
                available: names.clone(),
            })?;
            let (part, grid) = part_from_cells(&sheet_cells(path, &sheet, MAX_MAP_POINTS)?, options)?;
            parts.push(part);
            if grid { MapLayout::WorkbookGrid } else { MapLayout::WorkbookLong }
        } else if let Some(map_sheet) = find(MAP_SHEET) {
            parts.push(part_from_cells(&sheet_cells(path, &map_sheet, MAX_MAP_POINTS)?, options)?.0);
            if let Some(generating) = find(GENERATING_SHEET) {
                let (mut part, _) =
                    part_from_cells(&sheet_cells(path, &generating, MAX_MAP_POINTS)?, options)?;
                if !part.torque.is_empty() && part.torque.iter().all(|&t| t > 0.0) {
                    part.torque.iter_mut().for_each(|t| *t = -*t);
                    notes.push(format!(
                        "{}: every torque is positive: read as magnitudes of generating torque (negated)",
                        part.where_()
                    ));
                }
                parts.push(part);
            }
            if find(ENVELOPE_SHEET).is_some() {
                envelope = Some(read_envelope_sheet(path, options)?);
            }
            MapLayout::ThesisWorkbook
        } else if let [only] = names.as_slice() {
            let (part, grid) = part_from_cells(&sheet_cells(path, only, MAX_MAP_POINTS)?, options)?;
            parts.push(part);
            if grid { MapLayout::WorkbookGrid } else { MapLayout::WorkbookLong }
        } else {
            return Err(IoError::Format {
                path: path.to_owned(),
                reason: format!(
                    "the workbook has {} sheets and none is named '{MAP_SHEET}': choose one with --sheet NAME (sheets: {})",
                    names.len(),
                    names.join(", ")
                ),
            });
        }
    } else {
        let (part, grid) = part_from_csv(path, options, &mut notes)?;
        parts.push(part);
        if grid { MapLayout::CsvGrid } else { MapLayout::CsvLong }
    };
    let mut warnings = Vec::new();
    let (points, sources, left_out) = assemble(path, &parts, options, &mut warnings, &mut notes)?;
    let map = EfficiencyMap::new(points).map_err(|e| IoError::Model { path: path.to_owned(), source: e })?;
    Ok(MotorMapInput { map, envelope, layout, sources, warnings, notes, left_out })
}

/// Apply the map's rules to every part: units to SI, efficiency from loss, no-load points
/// left out, unit mistakes refused, duplicates merged.
fn assemble(
    path: &Path,
    parts: &[RawPart],
    options: &MapReadOptions,
    warnings: &mut Vec<String>,
    notes: &mut Vec<String>,
) -> Result<(Vec<MapPoint>, PointSources, LeftOut), IoError> {
    let mut left_out = LeftOut::default();
    let mut points = Vec::with_capacity(parts.iter().map(|p| p.value.len()).sum());
    let mut sources = PointSources {
        path: path.to_owned(),
        parts: Vec::new(),
        entries: Vec::with_capacity(points.capacity()),
    };
    let peak_torque_nm = parts
        .iter()
        .flat_map(|p| p.torque.iter().map(|&t| p.units[1].value_to_si(t).abs()))
        .fold(0.0, f64::max);
    let has = |negative: bool| {
        parts.iter().any(|p| p.torque.iter().any(|&t| if negative { t < 0.0 } else { t > 0.0 }))
    };
    let both_quadrants = has(true) && has(false);
    for (k, part) in parts.iter().enumerate() {
        left_out.blank_cells += part.blank_cells;
        sources.parts.push((part.sheet.clone(), part.labels.clone()));
        let [speed_unit, torque_unit, value_unit] = part.units;
        let is_efficiency = part.value_quantity == Quantity::Efficiency;
        let unit_text = if value_unit == Unit::Fraction { String::new() } else { format!(" {value_unit}") };
        let mut max_value = f64::NEG_INFINITY;
        let mut max_speed = 0.0_f64;
        for i in 0..part.value.len() {
            let (n, t, v) = (part.speed[i], part.torque[i], part.value[i]);
            if n < 0.0 {
                return Err(part.bad(i, Which::Speed, format!("speed {n} is negative: give motor speed as a magnitude, and generating points as negative torque")));
            }
            max_speed = max_speed.max(n);
            max_value = max_value.max(v);
            let shaft_speed_radps = speed_unit.value_to_si(n);
            let torque_nm = torque_unit.value_to_si(t);
            let exact_zero = n.abs() <= 0.0 || t.abs() <= 0.0;
            let no_load =
                exact_zero || (both_quadrants && torque_nm.abs() < NO_LOAD_TORQUE_FRACTION * peak_torque_nm);
            let efficiency_frac = if is_efficiency {
                let frac = value_unit.value_to_si(v);
                if !(0.0..=1.0).contains(&frac) {
                    let reason = if value_unit == Unit::Fraction && v > 1.0 && v < 100.0 {
                        format!(
                            "efficiency {v} is above 1 but the header declares a fraction: write the header as efficiency [%] if the values are percent"
                        )
                    } else {
                        format!(
                            "efficiency {v}{unit_text} must lie strictly between 0{unit_text} and {}{unit_text} (a unit mistake?)",
                            if value_unit == Unit::Fraction { "1" } else { "100" }
                        )
                    };
                    return Err(part.bad(i, Which::Value, reason));
                }
                let usable = frac > 0.0 && frac < 1.0;
                if no_load && (!exact_zero || !usable) {
                    left_out.no_load += 1;
                    continue;
                }
                if !usable {
                    return Err(part.bad(i, Which::Value, format!("efficiency {v}{unit_text} must lie strictly between 0{unit_text} and {}{unit_text}", if value_unit == Unit::Fraction { "1" } else { "100" })));
                }
                frac
            } else {
                let loss_w = value_unit.value_to_si(v);
                if loss_w.is_nan() || loss_w < 0.0 {
                    return Err(part.bad(i, Which::Value, format!("loss {v}{unit_text} is negative: a loss map holds P_elec − P_mech motoring and |P_mech| − |P_elec| generating, both ≥ 0")));
                }
                if no_load {
                    left_out.no_load += 1;
                    continue;
                }
                let mechanical_w = (torque_nm * shaft_speed_radps).abs();
                // Inverse of SEM: P_loss = P_mech·(1/η − 1) motoring, |P_mech|·(1 − η) generating.
                let frac = if torque_nm > 0.0 {
                    mechanical_w / (mechanical_w + loss_w)
                } else {
                    1.0 - loss_w / mechanical_w
                };
                if frac <= 0.0 {
                    left_out.loss_above_power += 1;
                    continue;
                }
                frac
            };
            points.push(MapPoint { shaft_speed_radps, torque_nm, efficiency_frac });
            let (row, column) = part.cells[i];
            sources.entries.push((row, column, k as u16));
        }
        if is_efficiency
            && value_unit == Unit::Percent
            && part.percent_cells == 0
            && !part.value.is_empty()
            && max_value <= 1.5
        {
            return Err(IoError::Format {
                path: path.to_owned(),
                reason: format!(
                    "{}every efficiency under the percent header '{}' is at most 1.5 (largest {max_value}): the cells look like fractions under a percent header; write the header as efficiency [-] (or the values in percent)",
                    part.sheet.as_ref().map(|s| format!("sheet '{s}': ")).unwrap_or_default(),
                    part.value_name
                ),
            });
        }
        if speed_unit == Unit::Rpm && max_speed > 0.0 && max_speed < 2000.0 {
            warnings.push(format!(
                "{}: the highest speed is {max_speed} rpm, low for a traction motor: are these rad/s? (write the speed's unit as [rad/s])",
                part.where_()
            ));
        }
    }
    if points.is_empty() {
        return Err(IoError::Format {
            path: path.to_owned(),
            reason: "the map has no usable points (every point is blank or at no load)".to_owned(),
        });
    }
    let (points, sources) = merge_duplicates(points, sources, options.duplicates, &mut left_out)?;
    let said = [
        (left_out.blank_cells, format!("{} blank grid cells (no data) left out", left_out.blank_cells)),
        (
            left_out.no_load,
            format!(
                "left out {} no-load points (zero speed or torque with efficiency 0 or 100 %, or |T| below {} % of the peak {peak_torque_nm:.1} N·m in a map with both quadrants)",
                left_out.no_load,
                NO_LOAD_TORQUE_FRACTION * 100.0
            ),
        ),
        (
            left_out.loss_above_power,
            format!(
                "left out {} generating points whose loss is at least their mechanical power (no efficiency expresses them)",
                left_out.loss_above_power
            ),
        ),
        (
            left_out.duplicates_merged,
            format!("merged {} duplicate rows (exact repeats)", left_out.duplicates_merged),
        ),
        (
            left_out.duplicates_averaged,
            format!(
                "averaged {} repeated points with different efficiencies (--duplicates mean)",
                left_out.duplicates_averaged
            ),
        ),
    ];
    for (count, what) in said {
        if count > 0 {
            notes.push(format!("{}: {what}", path.display()));
        }
    }
    Ok((points, sources, left_out))
}

/// Merge exact repeats of a (speed, torque, efficiency) point; repeats with different
/// efficiencies are an error naming both rows, or averaged with `Duplicates::Mean`.
fn merge_duplicates(
    points: Vec<MapPoint>,
    sources: PointSources,
    mode: Duplicates,
    left_out: &mut LeftOut,
) -> Result<(Vec<MapPoint>, PointSources), IoError> {
    let key = |p: &MapPoint| (p.shaft_speed_radps, p.torque_nm);
    let order_of = |a: &MapPoint, b: &MapPoint| {
        a.shaft_speed_radps.total_cmp(&b.shaft_speed_radps).then(a.torque_nm.total_cmp(&b.torque_nm))
    };
    let sorted = points.windows(2).all(|w| order_of(&w[0], &w[1]).is_lt());
    if sorted {
        return Ok((points, sources));
    }
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| order_of(&points[a], &points[b]).then(a.cmp(&b)));
    // For each point: the first point of its group (same speed and torque), and the group's sum.
    let mut keep = vec![true; points.len()];
    let mut merged = points.clone();
    let mut start = 0;
    while start < order.len() {
        let first = order[start];
        let mut end = start + 1;
        while end < order.len() && order_of(&points[order[end]], &points[first]).is_eq() {
            end += 1;
        }
        if end - start > 1 {
            let mut sum = 0.0;
            let mut differing = false;
            for &j in &order[start..end] {
                sum += points[j].efficiency_frac;
                differing |= points[j].efficiency_frac.total_cmp(&points[first].efficiency_frac).is_ne();
            }
            for &j in &order[start + 1..end] {
                keep[j] = false;
            }
            if differing {
                if mode == Duplicates::Error {
                    let second = order[start + 1..end]
                        .iter()
                        .copied()
                        .find(|&j| {
                            points[j].efficiency_frac.total_cmp(&points[first].efficiency_frac).is_ne()
                        })
                        .unwrap_or(order[start + 1]);
                    let (w, t) = key(&points[first]);
                    let row = |i: usize| {
                        sources.get(i).map_or_else(|| format!("point {i}"), |l| format!("row {}", l.row))
                    };
                    let location = sources.get(second).unwrap_or(Location {
                        path: sources.path.clone(),
                        sheet: None,
                        row: 0,
                        column: String::new(),
                    });
                    return Err(IoError::BadCell {
                        location,
                        reason: format!(
                            "duplicated point: same speed ({:.6} rad/s) and torque ({t} N·m) as {}, but efficiency {:.4} % against {:.4} % (give --duplicates mean to average repeats)",
                            w,
                            row(first),
                            points[second].efficiency_frac * 100.0,
                            points[first].efficiency_frac * 100.0
                        ),
                    });
                }
                merged[first].efficiency_frac = sum / (end - start) as f64;
                left_out.duplicates_averaged += end - start - 1;
            } else {
                left_out.duplicates_merged += end - start - 1;
            }
        }
        start = end;
    }
    if keep.iter().all(|&k| k) {
        return Ok((points, sources));
    }
    let PointSources { path, parts, entries } = sources;
    let (points, entries): (Vec<MapPoint>, Vec<(u32, u16, u16)>) =
        merged.into_iter().zip(entries).zip(&keep).filter(|(_, k)| **k).map(|(pe, _)| pe).unzip();
    Ok((points, PointSources { path, parts, entries }))
}

/// An envelope from a table's header and columns.
fn envelope_from(
    path: &Path,
    sheet: Option<&str>,
    header: &[String],
    read: &dyn Fn(&[ColumnSpec]) -> Result<LongColumns, IoError>,
    options: &MapReadOptions,
) -> Result<MotorEnvelope, IoError> {
    let choose = |q: Quantity, also: &[Quantity]| {
        choose_column(header, q, also, options).map_err(|r| header_error(path, sheet, header, r))
    };
    let speed = choose(Quantity::Speed, &[])?.ok_or_else(|| {
        header_error(
            path,
            sheet,
            header,
            "no speed column: expected a header such as 'speed [rpm]' or 'speed_radps'".to_owned(),
        )
    })?;
    let torque = choose(Quantity::MaxTorque, &[Quantity::Torque])?.ok_or_else(|| {
        header_error(
            path,
            sheet,
            header,
            "no max torque column: expected a header such as 'max torque [Nm]' or 'max_torque_nm'".to_owned(),
        )
    })?;
    let specs = [
        ColumnSpec { index: speed.index, name: header[speed.index].clone(), percent: PercentCells::Refused },
        ColumnSpec {
            index: torque.index,
            name: header[torque.index].clone(),
            percent: PercentCells::Refused,
        },
    ];
    let columns = read(&specs)?;
    let speeds: Vec<f64> = columns.values[0].iter().map(|&n| speed.unit.value_to_si(n)).collect();
    let torques: Vec<f64> = columns.values[1].iter().map(|&t| torque.unit.value_to_si(t)).collect();
    MotorEnvelope::new(speeds, torques).map_err(|e| match e {
        SimError::BadSample { index, quantity, rule, .. } => {
            let (column, written) = if quantity == "speed" {
                (
                    0,
                    format!(
                        "speed {} {}",
                        columns.values[0].get(index).copied().unwrap_or(f64::NAN),
                        speed.unit
                    ),
                )
            } else {
                (
                    1,
                    format!(
                        "max torque {} {}",
                        columns.values[1].get(index).copied().unwrap_or(f64::NAN),
                        torque.unit
                    ),
                )
            };
            let spec = &specs[column];
            let letter = if sheet.is_some() {
                crate::error::column_letters(spec.index)
            } else {
                (spec.index + 1).to_string()
            };
            IoError::BadCell {
                location: Location {
                    path: path.to_owned(),
                    sheet: sheet.map(str::to_owned),
                    row: columns.rows.get(index).map_or(0, |&r| r as usize),
                    column: format!("{letter} ({})", spec.name),
                },
                reason: format!("{written}: {rule}"),
            }
        }
        other => IoError::Model { path: path.to_owned(), source: other },
    })
}

fn envelope_from_cells(table: &CellTable, options: &MapReadOptions) -> Result<MotorEnvelope, IoError> {
    let header_index = table.header_index().ok_or_else(|| IoError::Format {
        path: table.path.clone(),
        reason: "no header row found: a row of column names followed by numbers is needed".to_owned(),
    })?;
    let header: Vec<String> = table.rows[header_index].1.iter().map(Cell::label).collect();
    let read = |specs: &[ColumnSpec]| {
        read_cells(table, header_index + 1, specs, (MAX_MAP_POINTS, "envelope points"))
    };
    envelope_from(&table.path, table.sheet.as_deref(), &header, &read, options)
}

fn read_envelope_sheet(path: &Path, options: &MapReadOptions) -> Result<MotorEnvelope, IoError> {
    let names = sheet_names(path)?;
    let sheet = names
        .iter()
        .find(|n| n.trim().eq_ignore_ascii_case(ENVELOPE_SHEET))
        .or(if let [only] = names.as_slice() { Some(only) } else { None })
        .ok_or_else(|| IoError::MissingSheet {
            path: path.to_owned(),
            sheet: ENVELOPE_SHEET.to_owned(),
            available: names.clone(),
        })?;
    envelope_from_cells(&sheet_cells(path, sheet, MAX_MAP_POINTS)?, options)
}

/// Read a torque envelope: a workbook's `mechanical behaviour` sheet (or its only sheet), or a
/// CSV with a speed and a max-torque column in any dialect (`speed_rpm,max_torque_nm`,
/// `speed [rad/s];max torque [Nm]`, …).
pub fn read_envelope(path: &Path) -> Result<MotorEnvelope, IoError> {
    read_envelope_with(path, &MapReadOptions::default())
}

/// [`read_envelope`] with the options' units.
pub fn read_envelope_with(path: &Path, options: &MapReadOptions) -> Result<MotorEnvelope, IoError> {
    let options = MapReadOptions { columns: Vec::new(), sheet: None, ..options.clone() };
    if is_workbook(path) {
        return read_envelope_sheet(path, &options);
    }
    let bytes = std::fs::read(path).map_err(|source| IoError::Open { path: path.to_owned(), source })?;
    let decoded = decode(path, &bytes)?;
    let text = decoded.text.as_ref();
    let pre = prelude(path, text)?;
    let origin = Origin { path, sheet: None };
    let read = |specs: &[ColumnSpec]| {
        read_text(
            &origin,
            text,
            (pre.data_start, pre.data_line),
            pre.dialect,
            specs,
            (MAX_MAP_POINTS, "envelope points"),
        )
    };
    envelope_from(path, None, &pre.header, &read, &options)
}
