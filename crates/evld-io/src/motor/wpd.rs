//! WebPlotDigitizer's "Export All Data" CSV of a datasheet's iso-efficiency contours: a row of
//! dataset names (each contour's efficiency level as the user typed it — `96`, `96 %`,
//! `eta = 90 %`, `η=0.9` — or an envelope: `max torque`), a row of `X,Y` for every dataset,
//! then one X,Y column pair per dataset, the shorter ones padded with empty cells. X is the
//! speed and Y the torque, in the units `--units speed=…,torque=…` gives: the file has none.
//!
//! A contour counts by its length, not by how many points the user clicked on it: each point
//! is weighted by the length of contour it stands for ([`contour_length_weights`]).

use super::{MotorMapInput, PointSources};
use crate::cells::{Cell, CellTable};
use crate::error::IoError;
use crate::map_columns::MapReadOptions;
use crate::vocabulary::{Quantity, Unit};
use evld_sim::{MapPoint, MotorEnvelope};

/// True when `names` over `axes` are WebPlotDigitizer's two header rows: `axes` holds only
/// `X`, `Y` pairs (an `X` with a `Y` right of it), at least one, and `names` names every
/// pair in its `X` column.
pub(crate) fn looks_like_wpd(names: &[Cell], axes: &[Cell]) -> bool {
    let axis = |c: Option<&Cell>| match c {
        Some(Cell::Text(t)) => Some(t.trim().to_ascii_uppercase()),
        _ => None,
    };
    let mut pairs = 0;
    let mut column = 0;
    while column < axes.len() {
        match axis(axes.get(column)).as_deref() {
            None if axes[column].is_empty() => column += 1,
            Some("X") if axis(axes.get(column + 1)).as_deref() == Some("Y") => {
                if names.get(column).is_none_or(Cell::is_empty) {
                    return false;
                }
                pairs += 1;
                column += 2;
            }
            _ => return false,
        }
    }
    pairs > 0
}

/// What a dataset's name says it is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Dataset {
    /// An iso-efficiency line at this efficiency [fraction].
    Level(f64),
    /// The torque envelope.
    Envelope,
}

/// Words that may stand around a level in a dataset's name (`eta = 90 %`, `efficiency 0.9`).
const LEVEL_WORDS: [&str; 8] = ["efficiency", "level", "contour", "iso", "eff.", "eff", "eta", "η"];
/// Names of an envelope dataset (lower case, spaces and `_`/`-`/`.` as one space).
const ENVELOPE_NAMES: [&str; 9] = [
    "max torque",
    "maximum torque",
    "peak torque",
    "torque limit",
    "limit",
    "envelope",
    "t max",
    "tmax",
    "full load",
];

/// The dataset a name stands for, or why it stands for none.
fn dataset_of(name: &Cell) -> Result<Dataset, String> {
    let level = |value: f64, percent: bool| {
        let frac = if percent || value > 1.0 { value / 100.0 } else { value };
        if frac > 0.0 && frac < 1.0 {
            Ok(Dataset::Level(frac))
        } else {
            Err(format!(
                "the level {value}{} is not an efficiency in (0, 100) %",
                if percent { " %" } else { "" }
            ))
        }
    };
    let text = match name {
        // A number cell holds a level as written (96), or a per-cent cell's fraction (0.96).
        Cell::Number { value, .. } => return level(*value, false),
        other => other.label(),
    };
    let lower = text.trim().to_lowercase();
    let spaced: String = lower
        .chars()
        .map(|c| if matches!(c, '_' | '-' | '.') { ' ' } else { c })
        .collect::<String>()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    if ENVELOPE_NAMES.iter().any(|e| spaced == *e || spaced.starts_with(&format!("{e} "))) {
        return Ok(Dataset::Envelope);
    }
    let mut rest = lower.as_str();
    for word in LEVEL_WORDS {
        if let Some(after) = rest.trim_start().strip_prefix(word) {
            rest = after;
            break;
        }
    }
    let rest = rest.trim_start().trim_start_matches(['=', ':']).trim();
    // A contour split in pieces may carry the piece after its level: `90 % (2)`, `90 %-b`.
    let number_end = rest
        .char_indices()
        .find(|&(_, c)| !(c.is_ascii_digit() || c == '.' || c == ',' || c == '+'))
        .map_or(rest.len(), |(i, _)| i);
    let (number, after) = rest.split_at(number_end);
    let after = after.trim_start();
    let (percent, after) = match after.strip_prefix('%') {
        Some(a) => (true, a.trim()),
        None => (false, after.trim()),
    };
    let piece = after.is_empty()
        || after
            .trim_start_matches(['(', '[', '#', '-', '_', '/'])
            .trim_end_matches([')', ']'])
            .trim()
            .chars()
            .all(|c| c.is_ascii_alphanumeric())
            && after.chars().count() <= 4;
    // A level with a decimal point or a decimal comma (`90,5 %`): a name holds no list.
    let parsed =
        crate::dialect::parse_number(number, false).or_else(|| crate::dialect::parse_number(number, true));
    match parsed {
        Some(n) if !number.is_empty() && piece => level(n.value, percent),
        _ => Err(format!(
            "'{text}' names no efficiency level: name each contour's dataset by its level (96, 96 %, eta = 96 %, 0.96) and the envelope's 'max torque'"
        )),
    }
}

/// The contour points of an export, in the file's units, each with its level and its X cell.
pub(crate) struct Contours {
    /// Speed (X) and torque (Y) of each point, in `units`.
    pub(crate) speed: Vec<f64>,
    pub(crate) torque: Vec<f64>,
    /// The level of each point's dataset [fraction].
    pub(crate) level_frac: Vec<f64>,
    /// Units of X and Y.
    pub(crate) units: [Unit; 2],
    /// (1-based row, 0-based column) of each point's X cell.
    pub(crate) cells: Vec<(u32, u16)>,
    /// Each file column's label (`90, X`).
    pub(crate) labels: Vec<String>,
    /// The envelope dataset's envelope, if there is one.
    pub(crate) envelope: Option<MotorEnvelope>,
}

/// A WebPlotDigitizer export read into its contour points (each with its level, located at
/// its X cell) and the envelope of its envelope dataset, if any.
pub(crate) fn read_wpd(
    table: &CellTable,
    options: &MapReadOptions,
    notes: &mut Vec<String>,
) -> Result<Contours, IoError> {
    let filled: Vec<usize> = table.filled_rows().take(2).collect();
    let [names_at, axes_at] = filled[..] else {
        return Err(IoError::Format {
            path: table.path.clone(),
            reason: "--format wpd: no row of dataset names over a row of X,Y pairs was found".into(),
        });
    };
    let (names_row, names) = (&table.rows[names_at].0, &table.rows[names_at].1);
    let axes = &table.rows[axes_at].1;
    if !looks_like_wpd(names, axes) {
        return Err(table.bad(
            table.rows[axes_at].0,
            0,
            "",
            "--format wpd: this row should hold X,Y for every dataset, under a row naming each dataset (WebPlotDigitizer's \"Export All Data\" CSV)",
        ));
    }
    let unit_of = |q: Quantity| options.units.iter().find(|(k, _)| *k == q).map(|(_, u)| *u);
    let (Some(speed_unit), Some(torque_unit)) = (unit_of(Quantity::Speed), unit_of(Quantity::Torque)) else {
        return Err(IoError::Format {
            path: table.path.clone(),
            reason: "a WebPlotDigitizer export (a row of dataset names over a row of X,Y pairs) has no axis units: give them with --units speed=rpm,torque=Nm (X is the speed, Y the torque, in the digitized figure's units)".into(),
        });
    };
    let mut datasets = Vec::new();
    for column in
        (0..axes.len()).filter(|&c| matches!(&axes[c], Cell::Text(t) if t.trim().eq_ignore_ascii_case("x")))
    {
        let kind = dataset_of(&names[column]).map_err(|reason| table.bad(*names_row, column, "", reason))?;
        datasets.push((column, names[column].label(), kind));
    }
    let mut labels = vec![String::new(); axes.len()];
    for (column, name, _) in &datasets {
        labels[*column] = format!("{name}, X");
        labels[column + 1] = format!("{name}, Y");
    }
    let mut part = Contours {
        speed: Vec::new(),
        torque: Vec::new(),
        level_frac: Vec::new(),
        units: [speed_unit, torque_unit],
        cells: Vec::new(),
        labels: labels.clone(),
        envelope: None,
    };
    let mut envelope_points: Vec<(f64, f64)> = Vec::new();
    let mut envelope_names: Vec<&str> = Vec::new();
    for (file_row, cells) in &table.rows[axes_at + 1..] {
        for (column, name, kind) in &datasets {
            let number = |c: usize| match cells.get(c) {
                None | Some(Cell::Empty) => Ok(None),
                Some(Cell::Number { value, percent: false }) if value.is_finite() => Ok(Some(*value)),
                Some(other) => {
                    Err(table.bad(*file_row, c, &labels[c], format!("'{}' is not a number", other.label())))
                }
            };
            let (x, y) = match (number(*column)?, number(column + 1)?) {
                (None, None) => continue,
                (Some(x), Some(y)) => (x, y),
                (Some(_), None) => {
                    return Err(table.bad(*file_row, column + 1, &labels[column + 1], "an X without its Y"));
                }
                (None, Some(_)) => {
                    return Err(table.bad(*file_row, *column, &labels[*column], "a Y without its X"));
                }
            };
            match kind {
                Dataset::Envelope => {
                    if !envelope_names.contains(&name.as_str()) {
                        envelope_names.push(name);
                    }
                    envelope_points.push((speed_unit.value_to_si(x), torque_unit.value_to_si(y)));
                }
                Dataset::Level(frac) => {
                    part.speed.push(x);
                    part.torque.push(y);
                    part.level_frac.push(*frac);
                    part.cells.push((u32::try_from(*file_row).unwrap_or(u32::MAX), *column as u16));
                }
            }
        }
    }
    let levels: Vec<f64> = datasets
        .iter()
        .filter_map(|(_, _, k)| match k {
            Dataset::Level(f) => Some(*f),
            Dataset::Envelope => None,
        })
        .collect();
    if levels.is_empty() {
        return Err(IoError::Format {
            path: table.path.clone(),
            reason: "the WebPlotDigitizer export has no iso-efficiency dataset, only an envelope".into(),
        });
    }
    let (low, high) =
        levels.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &f| (l.min(f), h.max(f)));
    let mut distinct = levels.clone();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    let plural = |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let levels_text = if distinct.len() == 1 {
        format!("level {} %", low * 100.0)
    } else {
        format!("{}, {}–{} %", plural(distinct.len(), "level", "levels"), low * 100.0, high * 100.0)
    };
    notes.push(format!(
        "{}: a WebPlotDigitizer export: {} in {} at {levels_text} (X: speed [{}], Y: torque [{}]); each point weighted by the length of contour it stands for",
        table.path.display(),
        plural(part.level_frac.len(), "contour point", "contour points"),
        plural(levels.len(), "dataset", "datasets"),
        speed_unit.symbol(),
        torque_unit.symbol(),
    ));
    part.envelope = if envelope_points.is_empty() {
        None
    } else {
        envelope_points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut speeds: Vec<f64> = Vec::with_capacity(envelope_points.len());
        let mut torques: Vec<f64> = Vec::with_capacity(envelope_points.len());
        for (w, t) in envelope_points {
            match speeds.last() {
                Some(&last) if evld_sim::exact::same_bits(last, w) => {
                    let end = torques.len() - 1;
                    torques[end] = torques[end].max(t);
                }
                _ => {
                    speeds.push(w);
                    torques.push(t);
                }
            }
        }
        notes.push(format!(
            "{}: the envelope is the dataset '{}' ({} points, sorted by speed)",
            table.path.display(),
            envelope_names.join("', '"),
            speeds.len()
        ));
        Some(
            MotorEnvelope::new(speeds, torques)
                .map_err(|source| IoError::Model { path: table.path.clone(), source })?,
        )
    };
    Ok(part)
}

/// The weight of each point of a digitized map: the length of contour it stands for, half
/// the distance to its nearest neighbour on each side along its own contour (its dataset),
/// in axes scaled to the points' top speed and peak |torque|, normalised to a mean of 1.
///
/// "Each side": the nearest neighbour, and the nearest of the points that lie on the other
/// side of the point from it (an obtuse angle between the two); an end of a contour has none
/// there and stands for half a gap. So a curve clicked at N points carries its length
/// whatever N, two clicks on one spot are one point (the reader merges exact repeats), and the
/// order the points were clicked or exported in does not matter.
pub(crate) fn contour_length_weights(points: &[MapPoint], sources: &PointSources) -> Vec<f64> {
    let top_speed = points.iter().map(|p| p.shaft_speed_radps).fold(0.0, f64::max);
    let peak_torque = points.iter().map(|p| p.torque_nm.abs()).fold(0.0, f64::max);
    let scaled = |p: &MapPoint| {
        (
            p.shaft_speed_radps / top_speed.max(f64::MIN_POSITIVE),
            p.torque_nm / peak_torque.max(f64::MIN_POSITIVE),
        )
    };
    let mut weights = vec![0.0; points.len()];
    for members in &datasets(sources, points.len()) {
        let xy: Vec<(f64, f64)> = members.iter().map(|&i| scaled(&points[i])).collect();
        for (a, &i) in members.iter().enumerate() {
            let p = xy[a];
            let offset = |b: usize| (xy[b].0 - p.0, xy[b].1 - p.1);
            let length = |d: (f64, f64)| d.0.hypot(d.1);
            let nearest = (0..xy.len())
                .filter(|&b| b != a)
                .min_by(|&b, &c| length(offset(b)).total_cmp(&length(offset(c))));
            let Some(first) = nearest else {
                weights[i] = 0.0;
                continue;
            };
            let toward = offset(first);
            let other_side = (0..xy.len())
                .filter(|&b| b != a && b != first)
                .filter(|&b| {
                    let d = offset(b);
                    d.0 * toward.0 + d.1 * toward.1 < 0.0
                })
                .map(|b| length(offset(b)))
                .min_by(f64::total_cmp);
            weights[i] = 0.5 * (length(toward) + other_side.unwrap_or(0.0));
        }
    }
    // A contour of one point stands for no length: it gets the median weight instead.
    let mut positive: Vec<f64> = weights.iter().copied().filter(|w| *w > 0.0).collect();
    positive.sort_by(f64::total_cmp);
    let median = positive.get(positive.len() / 2).copied().unwrap_or(1.0);
    for w in &mut weights {
        if *w <= 0.0 {
            *w = median;
        }
    }
    let mean = weights.iter().sum::<f64>() / weights.len().max(1) as f64;
    for w in &mut weights {
        *w /= mean;
    }
    weights
}

impl MotorMapInput {
    /// A digitized map's contours: the indices of each dataset's points (into the map), in the
    /// order they were digitized; empty for any other layout.
    pub fn digitized_contours(&self) -> Vec<Vec<usize>> {
        if self.layout != super::MapLayout::DigitizedContours {
            return Vec::new();
        }
        datasets(&self.sources, self.map.points().len())
    }
}

/// The indices of the first `count` points grouped by the dataset (part and X column) each
/// was read from, datasets in file order.
fn datasets(sources: &PointSources, count: usize) -> Vec<Vec<usize>> {
    let mut by_dataset: std::collections::BTreeMap<(u16, u16), Vec<usize>> =
        std::collections::BTreeMap::new();
    for (i, &(_, column, part)) in sources.entries.iter().enumerate().take(count) {
        by_dataset.entry((part, column)).or_default().push(i);
    }
    by_dataset.into_values().collect()
}

/// The map's points weighted by their contours' lengths, when it was digitized.
pub(crate) fn weigh(input: &mut MotorMapInput) {
    input.point_weights = Some(contour_length_weights(input.map.points(), &input.sources));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn name(text: &str) -> Result<Dataset, String> {
        let cell = match crate::dialect::parse_number(text, false) {
            Some(n) => n.into(),
            None => Cell::Text(text.to_owned()),
        };
        dataset_of(&cell)
    }

    #[test]
    fn levels_are_read_however_they_are_named() {
        for (text, frac) in [
            ("96", 0.96),
            ("96 %", 0.96),
            ("96%", 0.96),
            ("0.96", 0.96),
            ("eta = 90 %", 0.90),
            ("η=0.9", 0.90),
            ("Eta: 85", 0.85),
            ("Efficiency 85%", 0.85),
            ("eff. 92.5 %", 0.925),
            ("90 % (2)", 0.90),
            ("88b", 0.88),
            ("90,5 %", 0.905),
        ] {
            match name(text) {
                Ok(Dataset::Level(f)) => assert!((f - frac).abs() < 1e-12, "{text}: {f}"),
                other => panic!("{text}: {other:?}"),
            }
        }
        for text in ["max torque", "Max. Torque", "T_max", "Peak torque [Nm]", "envelope", "Full load"] {
            assert_eq!(name(text), Ok(Dataset::Envelope), "{text}");
        }
        for text in ["Dataset 1", "120", "0", "1", "eta", "90 % at 300 V", ""] {
            assert!(name(text).is_err(), "{text}: {:?}", name(text));
        }
    }

    #[test]
    fn the_two_header_rows_are_recognised_and_nothing_else() {
        let cells = |row: &[&str]| -> Vec<Cell> {
            row.iter().map(|t| if t.is_empty() { Cell::Empty } else { Cell::Text((*t).to_owned()) }).collect()
        };
        assert!(looks_like_wpd(&cells(&["90", "", "85", ""]), &cells(&["X", "Y", "X", "Y"])));
        assert!(looks_like_wpd(&cells(&["90", "", "85", "", ""]), &cells(&["x", "y", "x", "y", ""])));
        assert!(!looks_like_wpd(&cells(&["90", "", ""]), &cells(&["X", "Y", "X"])));
        assert!(!looks_like_wpd(&cells(&["", "", "85", ""]), &cells(&["X", "Y", "X", "Y"])));
        assert!(!looks_like_wpd(&cells(&["speed", "torque", "eff"]), &cells(&["rpm", "Nm", "%"])));
        assert!(!looks_like_wpd(&cells(&["90", ""]), &cells(&["Y", "X"])));
    }

    /// Points on one line, `n` of them: every weight before normalising is the spacing
    /// (half at the two ends), whatever order they are given in.
    #[test]
    fn a_contours_weight_is_its_length_whatever_its_clicks_and_their_order() {
        let sources_of = |columns: &[u16]| PointSources {
            path: "t.csv".into(),
            parts: vec![(None, Vec::new())],
            entries: columns.iter().map(|&c| (3, c, 0)).collect(),
        };
        let line = |n: usize, column: u16, at: f64| -> Vec<(MapPoint, u16)> {
            (0..n)
                .map(|i| {
                    let s = i as f64 / (n - 1) as f64;
                    let p = MapPoint {
                        shaft_speed_radps: 100.0 + 400.0 * s,
                        torque_nm: at,
                        efficiency_frac: 0.9,
                    };
                    (p, column)
                })
                .collect()
        };
        // Two contours of equal length, one clicked at 5 points and one at 41, shuffled.
        let mut all = line(5, 0, 20.0);
        all.extend(line(41, 2, 50.0));
        all.swap(0, 30);
        all.swap(3, 17);
        let points: Vec<MapPoint> = all.iter().map(|(p, _)| *p).collect();
        let columns: Vec<u16> = all.iter().map(|(_, c)| *c).collect();
        let weights = contour_length_weights(&points, &sources_of(&columns));
        let total = |column: u16| -> f64 {
            weights.iter().zip(&columns).filter(|(_, c)| **c == column).map(|(w, _)| w).sum()
        };
        assert!((total(0) - total(2)).abs() < 1e-12 * total(0), "{} against {}", total(0), total(2));
        assert!((weights.iter().sum::<f64>() - points.len() as f64).abs() < 1e-9);
    }
}
