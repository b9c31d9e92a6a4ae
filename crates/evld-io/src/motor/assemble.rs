//! A map's rules applied to its parts: units to SI, efficiency from loss, no-load points,
//! unit mistakes, duplicates.

use super::parts::{RawPart, Which};
use super::{LeftOut, NO_LOAD_TORQUE_FRACTION, PointSources};
use crate::error::{IoError, Location, number_text};
use crate::map_columns::{Duplicates, MapReadOptions, efficiency_unit_from_values, no_unit_message};
use crate::vocabulary::{Quantity, Unit};
use evld_sim::MapPoint;
use evld_sim::exact::{is_zero, same_bits};
use std::path::Path;

impl RawPart {
    /// The torque of point `i` [N·m]: its torque column in SI, or the power column over the
    /// shaft speed (T = P/ω; 0 at standstill, where the map's zero-speed rule leaves the
    /// point out).
    pub(crate) fn torque_nm(&self, i: usize) -> f64 {
        let value_si = self.units[1].value_to_si(self.torque[i]);
        if !self.torque_from_power {
            return value_si;
        }
        let shaft_speed_radps = self.units[0].value_to_si(self.speed[i]);
        if is_zero(value_si) || is_zero(shaft_speed_radps) { 0.0 } else { value_si / shaft_speed_radps }
    }
}

/// The unit of an efficiency column written without one, from its values at the points with
/// both speed and torque, with a note saying how they were read; the no-unit error when they
/// could be either.
fn efficiency_unit_of(part: &RawPart, notes: &mut Vec<String>) -> Result<Unit, IoError> {
    let loaded = (0..part.value.len())
        .filter(|&i| !is_zero(part.speed[i]) && !is_zero(part.torque[i]))
        .map(|i| part.value[i]);
    match efficiency_unit_from_values(loaded) {
        Some((unit, low, high)) => {
            let read_as = if unit == Unit::Percent { "per cent" } else { "fractions" };
            notes.push(format!(
                "{}: the efficiency column '{}' has no unit: its values {low}–{high} are read as {read_as} (write '{} [%]' or '{} [-]' to say so)",
                part.where_(),
                part.value_name,
                part.value_name,
                part.value_name
            ));
            Ok(unit)
        }
        None => Err(IoError::Format {
            path: part.path.clone(),
            reason: format!(
                "{}{}; its values are neither all fractions in (0, 1] nor all per cent in (1, 100]",
                part.sheet.as_ref().map(|s| format!("sheet '{s}': ")).unwrap_or_default(),
                no_unit_message(Quantity::Efficiency, &part.value_name)
            ),
        }),
    }
}

/// Apply the map's rules to every part: units to SI, efficiency from loss, no-load points
/// left out, unit mistakes refused, duplicates merged.
pub(crate) fn assemble(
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
        .flat_map(|p| (0..p.torque.len()).map(move |i| p.torque_nm(i).abs()))
        .filter(|t| t.is_finite())
        .fold(0.0, f64::max);
    for part in parts.iter().filter(|p| p.torque_from_power) {
        notes.push(format!(
            "{}: no torque column: the torque is the mechanical power '{}' over the shaft speed, T = P/ω",
            part.where_(),
            part.torque_name
        ));
    }
    let has = |negative: bool| {
        parts.iter().any(|p| p.torque.iter().any(|&t| if negative { t < 0.0 } else { t > 0.0 }))
    };
    let both_quadrants = has(true) && has(false);
    for (k, part) in parts.iter().enumerate() {
        left_out.blank_cells += part.blank_cells;
        sources.parts.push((part.sheet.clone(), part.labels.clone()));
        let [speed_unit, _, mut value_unit] = part.units;
        let is_efficiency = part.value_quantity == Quantity::Efficiency;
        if part.value_unit_from_values {
            value_unit = efficiency_unit_of(part, notes)?;
        }
        let unit_text = if value_unit == Unit::Fraction { String::new() } else { format!(" {value_unit}") };
        let mut max_value = f64::NEG_INFINITY;
        let mut max_speed = 0.0_f64;
        for i in 0..part.value.len() {
            let (n, t, v) = (part.speed[i], part.torque[i], part.value[i]);
            if n < 0.0 {
                return Err(part.bad(i, Which::Speed, format!("speed {} is negative: give motor speed as a magnitude, and generating points as negative torque", number_text(n))));
            }
            max_speed = max_speed.max(n);
            max_value = max_value.max(v);
            let shaft_speed_radps = speed_unit.value_to_si(n);
            let torque_nm = part.torque_nm(i);
            if !shaft_speed_radps.is_finite() {
                return Err(part.bad(i, Which::Speed, format!("speed {} {speed_unit} is out of range: it overflows when converted to rad/s (no motor turns that fast)", number_text(n))));
            }
            if !torque_nm.is_finite() {
                let reason = if part.torque_from_power {
                    format!(
                        "power {} {} at speed {} {speed_unit} gives a torque out of range (T = P/ω overflows)",
                        number_text(t),
                        part.units[1],
                        number_text(n)
                    )
                } else {
                    format!(
                        "torque {} {} is out of range: it overflows when converted to N·m",
                        number_text(t),
                        part.units[1]
                    )
                };
                return Err(part.bad(i, Which::Torque, reason));
            }
            let exact_zero = is_zero(n) || is_zero(t);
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
                let loss_w = if part.value_quantity == Quantity::ElectricalPower {
                    // The loss from the electrical power, P_elec − P_mech with both signed
                    // (generating: both below 0). A generating row whose P_elec is a magnitude
                    // (≥ 0 and at most |P_mech|) gives |P_mech| − |P_elec|; one that draws
                    // more than that while braking is the signed case, and is left out below
                    // as a loss above the power.
                    let mechanical_w = torque_nm * shaft_speed_radps;
                    let electrical_w = value_unit.value_to_si(v);
                    let loss_w =
                        if torque_nm < 0.0 && electrical_w >= 0.0 && electrical_w <= mechanical_w.abs() {
                            mechanical_w.abs() - electrical_w
                        } else {
                            electrical_w - mechanical_w
                        };
                    if no_load {
                        // Left out below whatever it reads: a no-load row's power is not checked.
                        loss_w.abs()
                    } else if loss_w < 0.0 {
                        let (what, than) =
                            if torque_nm > 0.0 { ("below", "motoring") } else { ("above", "generating") };
                        return Err(part.bad(i, Which::Value, format!(
                            "electrical power {v}{unit_text} is {what} the mechanical power T·ω = {} W {than}: a motor cannot give more than it takes (input and output columns swapped, or a unit off?)",
                            number_text(mechanical_w.abs())
                        )));
                    } else {
                        loss_w
                    }
                } else {
                    value_unit.value_to_si(v)
                };
                if loss_w.is_nan() || loss_w < 0.0 {
                    return Err(part.bad(i, Which::Value, format!("loss {v}{unit_text} is negative: a loss map holds P_elec − P_mech motoring and |P_mech| − |P_elec| generating, both ≥ 0")));
                }
                if no_load {
                    left_out.no_load += 1;
                    continue;
                }
                // Inverse of SEM: P_loss = P_mech·(1/η − 1) motoring, |P_mech|·(1 − η) generating;
                // no efficiency at standstill.
                let frac =
                    evld_sim::motor_efficiency_frac(torque_nm * shaft_speed_radps, loss_w).unwrap_or(0.0);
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
        if is_efficiency && value_unit == Unit::Percent {
            mixed_fractions(part)?;
        }
        if let Some(note) = unused_columns(part) {
            notes.push(note);
        }
        if part.value_quantity == Quantity::ElectricalPower {
            notes.push(format!(
                "{}: the efficiency is the mechanical over the electrical power '{}' (T·ω/P_elec motoring, P_elec/(T·ω) generating, P_elec of either sign there)",
                part.where_(),
                part.value_name
            ));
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
            format!(
                "merged {} duplicate rows (exact repeats): {} rows collapse to {} distinct point{}",
                left_out.duplicates_merged,
                points.len() + left_out.duplicates_merged,
                points.len(),
                if points.len() == 1 { "" } else { "s" }
            ),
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
pub(crate) fn merge_duplicates(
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
    let order =
        evld_sim::speed_torque_order(points.len(), |i| (points[i].shaft_speed_radps, points[i].torque_nm));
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
                differing |= !same_bits(points[j].efficiency_frac, points[first].efficiency_frac);
            }
            for &j in &order[start + 1..end] {
                keep[j] = false;
            }
            if differing {
                if mode == Duplicates::Error {
                    let second = order[start + 1..end]
                        .iter()
                        .copied()
                        .find(|&j| !same_bits(points[j].efficiency_frac, points[first].efficiency_frac))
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

/// A percent column with many cells at most 1 whose hundredfold lies among the others (0.9
/// beside 90): fractions and percent mixed, refused at the first such cell. A few low cells
/// (a no-load row written as 0.5 %) are not enough: a tenth of the cells and three at least.
fn mixed_fractions(part: &RawPart) -> Result<(), IoError> {
    let small: Vec<usize> =
        (0..part.value.len()).filter(|&i| part.value[i] > 0.0 && part.value[i] <= 1.0).collect();
    let large: Vec<f64> = part.value.iter().copied().filter(|&v| v > 1.5).collect();
    if small.len() < 3 || small.len() * 10 < part.value.len() || large.len() < 3 {
        return Ok(());
    }
    let (lo, hi) = large.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let mut scaled: Vec<f64> = small.iter().map(|&i| 100.0 * part.value[i]).collect();
    scaled.sort_by(f64::total_cmp);
    let median = scaled[scaled.len() / 2];
    if median < lo || median > hi {
        return Ok(());
    }
    Err(part.bad(
        small[0],
        Which::Value,
        format!(
            "efficiency {} %, and {} more of the {} cells at most 1, beside cells of {} %: fractions mixed with percent? write every cell in one unit",
            number_text(part.value[small[0]]),
            small.len() - 1,
            part.value.len(),
            if same_bits(lo, hi) { number_text(lo) } else { format!("{}–{}", number_text(lo), number_text(hi)) }
        ),
    ))
}

/// A note naming a long table's columns the map does not use (a dyno export's oil
/// temperature or DC voltage beside its speed, torque and efficiency), so none is dropped
/// unsaid.
fn unused_columns(part: &RawPart) -> Option<String> {
    let super::parts::PartLayout::Long { speed_column, torque_column } = part.layout else { return None };
    let value_column = part.cells.first().map(|c| usize::from(c.1));
    let unused: Vec<String> = part
        .labels
        .iter()
        .enumerate()
        .filter(|&(i, l)| {
            i != speed_column && i != torque_column && Some(i) != value_column && !l.trim().is_empty()
        })
        .map(|(_, l)| format!("'{}'", l.trim()))
        .collect();
    if unused.is_empty() {
        return None;
    }
    let listed = if unused.len() > 8 {
        format!("{}, … ({} in all)", unused[..8].join(", "), unused.len())
    } else {
        unused.join(", ")
    };
    Some(format!(
        "{}: column{} {listed} not used (a map's speed, torque and efficiency or loss are read)",
        part.where_(),
        if unused.len() == 1 { "" } else { "s" }
    ))
}
