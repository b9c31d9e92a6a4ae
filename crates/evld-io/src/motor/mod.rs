//! Motor inputs: efficiency (or loss) maps in long or grid layout, from CSV in any dialect or
//! from any worksheet (the thesis workbook among them), and torque envelopes.

mod assemble;
mod envelope;
mod parts;
mod wpd;

pub use envelope::{read_envelope, read_envelope_with};

use crate::cells::sheet_names;
use crate::error::{IoError, Location};
use crate::map_columns::{Duplicates, MapReadOptions};
use crate::table::is_workbook;
use crate::vocabulary::{Quantity, Unit};
use assemble::assemble;
use envelope::read_envelope_sheet;
use evld_sim::{EfficiencyMap, MAX_MAP_POINTS, MotorEnvelope};
use parts::{PartLayout, RawPart, Shape, part_from_csv, part_from_sheet};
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
    /// Digitized iso-efficiency contours: WebPlotDigitizer's "Export All Data" CSV (a row of
    /// dataset names, the levels; a row of X,Y pairs; a column pair per dataset).
    DigitizedContours,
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
    /// How much of the map each point stands for (same order as the map), when that is not
    /// one each: a digitized contour's points by the length of contour around them.
    pub point_weights: Option<Vec<f64>>,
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
    let shape_layout = |shape: Shape, envelope: &mut Option<MotorEnvelope>, workbook: bool| match shape {
        Shape::Digitized(digitized) => {
            *envelope = digitized;
            MapLayout::DigitizedContours
        }
        Shape::Grid if workbook => MapLayout::WorkbookGrid,
        Shape::Grid => MapLayout::CsvGrid,
        Shape::Long if workbook => MapLayout::WorkbookLong,
        Shape::Long => MapLayout::CsvLong,
    };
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
            let (part, shape) = part_from_sheet(path, &sheet, options, &mut notes)?;
            parts.push(part);
            shape_layout(shape, &mut envelope, true)
        } else if let Some(map_sheet) = find(MAP_SHEET) {
            parts.push(part_from_sheet(path, &map_sheet, options, &mut notes)?.0);
            if let Some(generating) = find(GENERATING_SHEET) {
                let (mut part, _) = part_from_sheet(path, &generating, options, &mut notes)?;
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
            let (part, shape) = part_from_sheet(path, only, options, &mut notes)?;
            parts.push(part);
            shape_layout(shape, &mut envelope, true)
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
        let (part, shape) = part_from_csv(path, options, &mut notes)?;
        parts.push(part);
        shape_layout(shape, &mut envelope, false)
    };
    let mut warnings = Vec::new();
    let (points, sources, left_out) = assemble(path, &parts, options, &mut warnings, &mut notes)?;
    let map = EfficiencyMap::new(points).map_err(|e| IoError::Model { path: path.to_owned(), source: e })?;
    let mut input =
        MotorMapInput { map, envelope, layout, sources, warnings, notes, left_out, point_weights: None };
    if layout == MapLayout::DigitizedContours {
        wpd::weigh(&mut input);
    }
    Ok(input)
}

/// The label of in-memory map arrays in messages: their row *n* is the array's index *n* − 1.
pub const ARRAYS_LABEL: &str = "the map arrays";

/// A map from arrays in memory (speed [rpm], torque [N·m], efficiency as a fraction or in %),
/// under the same rules as a file's: no-load points left out, unit mistakes refused,
/// duplicates merged or refused by `duplicates`. Errors name the array and its row (index + 1).
pub fn motor_map_from_arrays(
    speed_rpm: &[f64],
    torque_nm: &[f64],
    efficiency: &[f64],
    efficiency_in_pct: bool,
    duplicates: Duplicates,
) -> Result<MotorMapInput, IoError> {
    let path = Path::new(ARRAYS_LABEL);
    let n = speed_rpm.len();
    if torque_nm.len() != n || efficiency.len() != n {
        return Err(IoError::Format {
            path: path.to_owned(),
            reason: format!(
                "speed_rpm, torque_nm and efficiency must be as long as each other: {n}, {}, {}",
                torque_nm.len(),
                efficiency.len()
            ),
        });
    }
    if n > MAX_MAP_POINTS {
        return Err(IoError::Format {
            path: path.to_owned(),
            reason: format!("{n} points: at most {MAX_MAP_POINTS} are read"),
        });
    }
    let value_name = if efficiency_in_pct { "efficiency_pct" } else { "efficiency" };
    let part = RawPart {
        path: path.to_owned(),
        sheet: None,
        speed: speed_rpm.to_vec(),
        torque: torque_nm.to_vec(),
        value: efficiency.to_vec(),
        units: [Unit::Rpm, Unit::Nm, if efficiency_in_pct { Unit::Percent } else { Unit::Fraction }],
        value_unit_from_values: false,
        torque_from_power: false,
        torque_name: "torque_nm".to_owned(),
        value_quantity: Quantity::Efficiency,
        value_name: value_name.to_owned(),
        percent_cells: 0,
        cells: (0..n).map(|i| (u32::try_from(i + 1).unwrap_or(u32::MAX), 2)).collect(),
        labels: vec!["speed_rpm".to_owned(), "torque_nm".to_owned(), value_name.to_owned()],
        layout: PartLayout::Long { speed_column: 0, torque_column: 1 },
        blank_cells: 0,
    };
    let options = MapReadOptions { duplicates, ..MapReadOptions::default() };
    let (mut warnings, mut notes) = (Vec::new(), Vec::new());
    let (points, sources, left_out) = assemble(path, &[part], &options, &mut warnings, &mut notes)?;
    let map = EfficiencyMap::new(points).map_err(|e| IoError::Model { path: path.to_owned(), source: e })?;
    Ok(MotorMapInput {
        map,
        envelope: None,
        layout: MapLayout::CsvLong,
        sources,
        warnings,
        notes,
        left_out,
        point_weights: None,
    })
}
