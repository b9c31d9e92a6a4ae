//! Motor inputs: efficiency maps (thesis workbook, CSV long, CSV grid) and torque envelopes.

use crate::cycle::locate;
use crate::error::{IoError, Location};
use crate::table::{
    Columns, Header, LineCounter, SheetChoice, is_workbook, line_end_of, normalize_header, read_columns,
    read_sheet,
};
use crate::units::{pct_to_frac, rpm_to_radps};
use evld_sim::{EfficiencyMap, MAX_MAP_POINTS, MapPoint, MotorEnvelope, SimError};
use std::path::Path;

/// Worksheet of the thesis layout with the motoring map.
pub const MAP_SHEET: &str = "map";
/// Worksheet of the thesis layout with the envelope.
pub const ENVELOPE_SHEET: &str = "mechanical behaviour";
/// Worksheet with the generating quadrant (an evld addition to the thesis layout).
pub const GENERATING_SHEET: &str = "map generating";

/// How a map file was laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapLayout {
    /// Workbook with sheets `map`, `mechanical behaviour` and optionally `map generating`.
    ThesisWorkbook,
    /// CSV with one point per row.
    CsvLong,
    /// CSV grid: torques across, speeds down, efficiencies in the cells.
    CsvGrid,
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
}

/// Where each map point came from, kept compact (8 bytes a point, the file and sheet names
/// once), so that a million-point map does not carry a million path copies.
#[derive(Debug, Clone, Default)]
pub struct PointSources {
    path: std::path::PathBuf,
    /// Sheet (workbooks) and written header of each part read.
    parts: Vec<(Option<String>, Vec<String>)>,
    /// (1-based row, 0-based column, part) per point.
    entries: Vec<(u32, u16, u16)>,
}

impl PointSources {
    fn new(path: &Path) -> Self {
        Self { path: path.to_owned(), parts: Vec::new(), entries: Vec::new() }
    }

    fn add_part(&mut self, sheet: Option<String>, header: Vec<String>) -> u16 {
        self.parts.push((sheet, header));
        (self.parts.len() - 1) as u16
    }

    /// Number of points recorded.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when no point is recorded.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The location of point `index`: file, sheet, row, column.
    pub fn get(&self, index: usize) -> Option<Location> {
        let &(row, column, part) = self.entries.get(index)?;
        let (sheet, header) = self.parts.get(usize::from(part))?;
        let column = usize::from(column);
        let label = match (sheet.is_some(), header.get(column)) {
            (true, Some(name)) => format!("{} ({name})", crate::error::column_letters(column)),
            (false, Some(name)) => format!("{} ({name})", column + 1),
            (_, None) => (column + 1).to_string(),
        };
        Some(Location { path: self.path.clone(), sheet: sheet.clone(), row: row as usize, column: label })
    }
}

#[derive(Clone, Copy, PartialEq)]
enum EfficiencyUnit {
    Percent,
    Fraction,
}

#[derive(Clone, Copy, PartialEq)]
enum SpeedUnit {
    Rpm,
    Radps,
}

fn choose_map(header: &Header) -> Result<(Vec<usize>, SpeedUnit, EfficiencyUnit), String> {
    let speed = header.find(&["speed_rpm", "speed_radps", "n_rpm", "omega_radps"]).ok_or_else(|| {
        if header.find(&["speed", "n", "omega"]).is_some() {
            "the speed column has no unit: name it speed_rpm or speed_radps".to_owned()
        } else {
            "no speed column: expected speed_rpm (or speed_radps)".to_owned()
        }
    })?;
    let torque = header.find(&["torque_nm", "t_nm"]).ok_or_else(|| {
        if header.find(&["torque", "t"]).is_some() {
            "the torque column has no unit: name it torque_nm".to_owned()
        } else {
            "no torque column: expected torque_nm".to_owned()
        }
    })?;
    let efficiency = header
        .find(&["efficiency_pct", "efficiency", "efficiency_frac", "eta_pct", "eta", "eta_frac"])
        .ok_or_else(|| {
            "no efficiency column: expected efficiency_pct (percent) or efficiency (fraction)".to_owned()
        })?;
    let speed_unit = if speed.1.ends_with("rpm") { SpeedUnit::Rpm } else { SpeedUnit::Radps };
    let efficiency_unit =
        if efficiency.1.ends_with("pct") { EfficiencyUnit::Percent } else { EfficiencyUnit::Fraction };
    Ok((vec![speed.0, torque.0, efficiency.0], speed_unit, efficiency_unit))
}

/// Convert read columns (speed, torque, efficiency) to SI points, checking each cell.
fn points_from(
    columns: &Columns,
    speed_unit: SpeedUnit,
    efficiency_unit: EfficiencyUnit,
    points: &mut Vec<MapPoint>,
    sources: &mut PointSources,
    warnings: &mut Vec<String>,
) -> Result<(), IoError> {
    let part = sources.add_part(columns.sheet.clone(), columns.header.written.clone());
    let speed_column = columns.indices.first().copied().unwrap_or(0) as u16;
    let [speeds, torques, efficiencies] = columns.values.as_slice() else {
        return Err(IoError::Format {
            path: columns.path.clone(),
            reason: "internal: three columns expected".into(),
        });
    };
    let mut all_at_most_one = true;
    let mut max_speed = 0.0_f64;
    for (r, ((&n, &t), &e)) in speeds.iter().zip(torques).zip(efficiencies).enumerate() {
        if n < 0.0 {
            return Err(columns.bad(r, 0, format!("speed {n} is negative: give motor speed as a magnitude, and generating points as negative torque")));
        }
        let efficiency_frac = match efficiency_unit {
            EfficiencyUnit::Percent => {
                if e <= 0.0 || e >= 100.0 {
                    return Err(columns.bad(
                        r,
                        2,
                        format!("efficiency {e} % must lie strictly between 0 % and 100 %"),
                    ));
                }
                pct_to_frac(e)
            }
            EfficiencyUnit::Fraction => {
                if e > 1.0 && e < 100.0 {
                    return Err(columns.bad(r, 2, format!("efficiency {e} is above 1 but the header declares a fraction: name the column efficiency_pct if the values are percent")));
                }
                if e <= 0.0 || e >= 1.0 {
                    return Err(columns.bad(
                        r,
                        2,
                        format!("efficiency {e} must lie strictly between 0 and 1 (a fraction)"),
                    ));
                }
                e
            }
        };
        all_at_most_one &= e <= 1.0;
        max_speed = max_speed.max(n);
        let shaft_speed_radps = match speed_unit {
            SpeedUnit::Rpm => rpm_to_radps(n),
            SpeedUnit::Radps => n,
        };
        points.push(MapPoint { shaft_speed_radps, torque_nm: t, efficiency_frac });
        sources.entries.push((columns.rows.get(r).copied().unwrap_or(0) as u32, speed_column, part));
    }
    let sheet = columns.sheet.as_ref().map(|s| format!(", sheet '{s}'")).unwrap_or_default();
    if efficiency_unit == EfficiencyUnit::Percent && all_at_most_one && !speeds.is_empty() {
        warnings.push(format!(
            "{}{sheet}: every efficiency is at most 1 under a percent header: are these fractions? (name the column efficiency)",
            columns.path.display()
        ));
    }
    if speed_unit == SpeedUnit::Rpm && max_speed > 0.0 && max_speed < 2000.0 {
        warnings.push(format!(
            "{}{sheet}: the highest speed is {max_speed} rpm, low for a traction motor: are these rad/s? (name the column speed_radps)",
            columns.path.display()
        ));
    }
    Ok(())
}

/// Read a motor efficiency map in any of the three layouts (see [`MapLayout`]).
pub fn read_motor_map(path: &Path) -> Result<MotorMapInput, IoError> {
    let mut points = Vec::new();
    let mut sources = PointSources::new(path);
    let mut warnings = Vec::new();
    let (layout, envelope) = if is_workbook(path) {
        for sheet in [MAP_SHEET, GENERATING_SHEET] {
            let units = std::cell::Cell::new((SpeedUnit::Rpm, EfficiencyUnit::Percent));
            let chooser = |h: &Header| {
                choose_map(h).map(|(c, s, e)| {
                    units.set((s, e));
                    c
                })
            };
            match read_sheet(path, SheetChoice::Named(sheet), &chooser, MAX_MAP_POINTS, "map points") {
                Ok(columns) => {
                    let (s, e) = units.get();
                    points_from(&columns, s, e, &mut points, &mut sources, &mut warnings)?;
                }
                Err(IoError::MissingSheet { .. }) if sheet == GENERATING_SHEET => {}
                Err(e) => return Err(e),
            }
        }
        let envelope = match read_envelope_sheet(path) {
            Ok(e) => Some(e),
            Err(IoError::MissingSheet { .. }) => None,
            Err(e) => return Err(e),
        };
        (MapLayout::ThesisWorkbook, envelope)
    } else if csv_is_grid(path)? {
        read_grid(path, &mut points, &mut sources, &mut warnings)?;
        (MapLayout::CsvGrid, None)
    } else {
        let units = std::cell::Cell::new((SpeedUnit::Rpm, EfficiencyUnit::Percent));
        let chooser = |h: &Header| {
            choose_map(h).map(|(c, s, e)| {
                units.set((s, e));
                c
            })
        };
        let columns = read_columns(path, SheetChoice::FirstMatching, &chooser, MAX_MAP_POINTS, "map points")?;
        let (s, e) = units.get();
        points_from(&columns, s, e, &mut points, &mut sources, &mut warnings)?;
        (MapLayout::CsvLong, None)
    };
    if points.is_empty() {
        return Err(IoError::Format { path: path.to_owned(), reason: "the map has no points".to_owned() });
    }
    let map = EfficiencyMap::new(points).map_err(|e| map_error(path, &sources, e))?;
    Ok(MotorMapInput { map, envelope, layout, sources, warnings })
}

fn map_error(path: &Path, sources: &PointSources, error: SimError) -> IoError {
    match error {
        SimError::DuplicatePoint {
            first,
            second,
            first_efficiency_pct,
            second_efficiency_pct,
            torque_nm,
            ..
        } => {
            let at =
                |i: usize| sources.get(i).map_or_else(|| format!("point {i}"), |l| format!("row {}", l.row));
            let location = sources.get(second).unwrap_or(Location {
                path: path.to_owned(),
                sheet: None,
                row: 0,
                column: String::new(),
            });
            IoError::BadCell {
                location,
                reason: format!(
                    "duplicated point: same speed and torque ({torque_nm} N·m) as {}, but efficiency {second_efficiency_pct:.4} % against {first_efficiency_pct:.4} %",
                    at(first)
                ),
            }
        }
        other => IoError::Model { path: path.to_owned(), source: other },
    }
}

fn csv_is_grid(path: &Path) -> Result<bool, IoError> {
    use std::io::{BufRead, Read};
    let file = std::fs::File::open(path).map_err(|source| IoError::Open { path: path.to_owned(), source })?;
    let mut first = String::new();
    std::io::BufReader::new(file).take(1 << 20).read_line(&mut first).map_err(|e| IoError::Format {
        path: path.to_owned(),
        reason: format!("not a text (CSV) file: {e}"),
    })?;
    let top_left = first.split(',').next().unwrap_or("");
    Ok(normalize_header(top_left.trim_start_matches('\u{feff}')).starts_with("efficiency"))
}

/// CSV grid: top-left cell `efficiency_pct` (or `efficiency` for fractions); the rest of the
/// first row are torques [N·m], the rest of the first column speeds [rpm]; empty cells are
/// points outside the envelope.
fn read_grid(
    path: &Path,
    points: &mut Vec<MapPoint>,
    sources: &mut PointSources,
    warnings: &mut Vec<String>,
) -> Result<(), IoError> {
    let bytes = std::fs::read(path).map_err(|source| IoError::Open { path: path.to_owned(), source })?;
    let mut lines = LineCounter::new(&bytes, 1, line_end_of(&bytes));
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(bytes.as_slice());
    let mut records = reader.records();
    let csv_error = |e: csv::Error| IoError::Format {
        path: path.to_owned(),
        reason: format!("not a readable CSV file: {e}"),
    };
    let header = records.next().transpose().map_err(csv_error)?.unwrap_or_default();
    let top_left = normalize_header(header.get(0).unwrap_or("").trim_start_matches('\u{feff}'));
    let unit = if top_left.contains("pct") { EfficiencyUnit::Percent } else { EfficiencyUnit::Fraction };
    let cell_error = |row: usize, col: usize, reason: String| IoError::BadCell {
        location: Location { path: path.to_owned(), sheet: None, row, column: (col + 1).to_string() },
        reason,
    };
    let number = |text: &str, row: usize, col: usize, what: &str| -> Result<f64, IoError> {
        let v: f64 =
            text.parse().map_err(|_| cell_error(row, col, format!("{what} \"{text}\" is not a number")))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(cell_error(row, col, format!("{what} {v} is not a finite number")))
        }
    };
    let mut torques = Vec::new();
    for (c, cell) in header.iter().enumerate().skip(1) {
        if cell.is_empty() {
            return Err(cell_error(1, c, "empty torque cell in the header row".to_owned()));
        }
        torques.push(number(cell, 1, c, "torque [N·m]")?);
    }
    if torques.is_empty() {
        return Err(IoError::Header {
            path: path.to_owned(),
            sheet: None,
            reason: "a grid map needs torques [N·m] across the first row".to_owned(),
            found: header.iter().map(str::to_owned).collect(),
        });
    }
    let mut speed_col = Vec::new();
    let mut torque_col = Vec::new();
    let mut efficiency_col = Vec::new();
    let mut rows = Vec::new();
    let mut cols = Vec::new();
    for record in records {
        let record = record.map_err(csv_error)?;
        let row = lines.line_of(record.position().map_or(0, csv::Position::byte));
        if record.iter().all(str::is_empty) {
            continue;
        }
        let speed = number(record.get(0).unwrap_or(""), row, 0, "speed [rpm]")?;
        for (c, cell) in record.iter().enumerate().skip(1) {
            if cell.is_empty() {
                continue;
            }
            let Some(&torque) = torques.get(c - 1) else {
                return Err(cell_error(
                    row,
                    c,
                    "value in a column with no torque in the header row".to_owned(),
                ));
            };
            if speed_col.len() >= MAX_MAP_POINTS {
                return Err(IoError::Format {
                    path: path.to_owned(),
                    reason: format!(
                        "more than {MAX_MAP_POINTS} map points: evld refuses inputs above this limit"
                    ),
                });
            }
            speed_col.push(speed);
            torque_col.push(torque);
            efficiency_col.push(number(cell, row, c, "efficiency")?);
            rows.push(row);
            cols.push(c);
        }
    }
    // Reuse the long-format checks through a Columns view; cell locations come from (rows, cols).
    let columns = Columns {
        path: path.to_owned(),
        sheet: None,
        header: Header {
            written: vec!["speed_rpm".into(), "torque_nm".into(), top_left.clone()],
            normalized: vec![],
        },
        indices: vec![0, 1, 2],
        values: vec![speed_col, torque_col, efficiency_col],
        rows: rows.clone(),
    };
    let before = sources.entries.len();
    points_from(&columns, SpeedUnit::Rpm, unit, points, sources, warnings).map_err(|e| match e {
        IoError::BadCell { location, reason } => {
            // Point the error at the grid cell rather than the synthetic column.
            let index = rows.iter().position(|&r| r == location.row).unwrap_or(0);
            let col = cols.get(index).copied().unwrap_or(0);
            cell_error(location.row, col, reason)
        }
        other => other,
    })?;
    // Grid points sit in the cell's own column; the part has no header names.
    if let Some(last) = sources.parts.last_mut() {
        last.1.clear();
    }
    for (entry, &c) in sources.entries.iter_mut().skip(before).zip(&cols) {
        entry.1 = c as u16;
    }
    Ok(())
}

fn choose_envelope(header: &Header) -> Result<(Vec<usize>, SpeedUnit), String> {
    let speed = header
        .find(&["speed_rpm", "speed_radps"])
        .ok_or_else(|| "no speed column: expected speed_rpm (or speed_radps)".to_owned())?;
    let torque = header
        .find(&["max_torque_nm", "torque_nm", "maximum_torque_nm"])
        .ok_or_else(|| "no torque column: expected max_torque_nm".to_owned())?;
    let unit = if speed.1.ends_with("rpm") { SpeedUnit::Rpm } else { SpeedUnit::Radps };
    Ok((vec![speed.0, torque.0], unit))
}

fn envelope_from(columns: &Columns, unit: SpeedUnit) -> Result<MotorEnvelope, IoError> {
    let [speeds, torques] = columns.values.as_slice() else {
        return Err(IoError::Format {
            path: columns.path.clone(),
            reason: "internal: two columns expected".into(),
        });
    };
    let speeds_radps = speeds
        .iter()
        .map(|&n| match unit {
            SpeedUnit::Rpm => rpm_to_radps(n),
            SpeedUnit::Radps => n,
        })
        .collect();
    MotorEnvelope::new(speeds_radps, torques.clone()).map_err(|e| locate(columns, e))
}

fn read_envelope_sheet(path: &Path) -> Result<MotorEnvelope, IoError> {
    let unit = std::cell::Cell::new(SpeedUnit::Rpm);
    let chooser = |h: &Header| {
        choose_envelope(h).map(|(c, u)| {
            unit.set(u);
            c
        })
    };
    let columns =
        read_sheet(path, SheetChoice::Named(ENVELOPE_SHEET), &chooser, MAX_MAP_POINTS, "envelope points")?;
    envelope_from(&columns, unit.get())
}

/// Read a torque envelope: a workbook's `mechanical behaviour` sheet, or CSV
/// `speed_rpm,max_torque_nm`.
pub fn read_envelope(path: &Path) -> Result<MotorEnvelope, IoError> {
    if is_workbook(path) {
        return read_envelope_sheet(path);
    }
    let unit = std::cell::Cell::new(SpeedUnit::Rpm);
    let chooser = |h: &Header| {
        choose_envelope(h).map(|(c, u)| {
            unit.set(u);
            c
        })
    };
    let columns =
        read_columns(path, SheetChoice::FirstMatching, &chooser, MAX_MAP_POINTS, "envelope points")?;
    envelope_from(&columns, unit.get())
}
