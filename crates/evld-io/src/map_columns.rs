//! Which columns of a long table are the speed, torque and efficiency (or loss), from the
//! header vocabulary or from the user's `--columns` and `--units`.

use crate::vocabulary::{HeaderMeaning, Quantity, Unit, read_header_cell, unit_of_named_column};

/// How repeated (speed, torque) points with different efficiencies are treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Duplicates {
    /// An error naming both rows (exact repeats are merged either way).
    #[default]
    Error,
    /// Average the efficiencies of the repeats (counted in a note).
    Mean,
}

/// How to read a motor map: what the user chose where evld cannot tell.
#[derive(Debug, Clone, Default)]
pub struct MapReadOptions {
    /// The worksheet to read (workbooks).
    pub sheet: Option<String>,
    /// Columns chosen by their header as written (`speed=SO_N_HM [1/min]`).
    pub columns: Vec<(Quantity, String)>,
    /// Units of columns (or grid axes) whose header gives none.
    pub units: Vec<(Quantity, Unit)>,
    /// Repeated points with different efficiencies.
    pub duplicates: Duplicates,
    /// The map's layout, when it is not to be detected.
    pub format: MapFormat,
}

/// A map file's layout, as told by the user (`--format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MapFormat {
    /// Detected from the file: long, grid, or a WebPlotDigitizer export.
    #[default]
    Auto,
    /// A WebPlotDigitizer "Export All Data" CSV of iso-efficiency contours.
    Wpd,
}

impl MapReadOptions {
    /// Parse `--columns "speed=NAME,torque=NAME,efficiency=NAME"`.
    pub fn parse_columns(spec: &str) -> Result<Vec<(Quantity, String)>, String> {
        spec.split(',')
            .filter(|p| !p.trim().is_empty())
            .map(|part| {
                let (key, name) = part.split_once('=').ok_or_else(|| {
                    format!("--columns: '{}' is not QUANTITY=COLUMN (e.g. speed=\"n [1/min]\")", part.trim())
                })?;
                let quantity = Quantity::from_key(key).ok_or_else(|| {
                    format!("--columns: '{}' is not a quantity: use speed, torque, efficiency, loss, power, max_torque", key.trim())
                })?;
                Ok((quantity, name.trim().trim_matches('"').trim().to_owned()))
            })
            .collect::<Result<Vec<_>, String>>()
            .and_then(|given| once_each("--columns", given))
    }

    /// Parse `--units "speed=rpm,torque=Nm,efficiency=%"`.
    pub fn parse_units(spec: &str) -> Result<Vec<(Quantity, Unit)>, String> {
        spec.split(',')
            .filter(|p| !p.trim().is_empty())
            .map(|part| {
                let (key, unit) = part
                    .split_once('=')
                    .ok_or_else(|| format!("--units: '{}' is not QUANTITY=UNIT (e.g. speed=rpm)", part.trim()))?;
                let quantity = Quantity::from_key(key).ok_or_else(|| {
                    format!("--units: '{}' is not a quantity: use speed, torque, efficiency, loss, power, max_torque", key.trim())
                })?;
                let unit = Unit::for_quantity(quantity, unit.trim()).map_err(|e| format!("--units: {e}"))?;
                Ok((quantity, unit))
            })
            .collect::<Result<Vec<_>, String>>()
            .and_then(|given| once_each("--units", given))
    }

    fn unit_given(&self, quantity: Quantity) -> Option<Unit> {
        self.units.iter().find(|(q, _)| *q == quantity).map(|&(_, u)| u)
    }
}

/// `given`, refused when it names a quantity twice (`speed=rpm,speed=rad/s`: which one?).
fn once_each<T>(flag: &str, given: Vec<(Quantity, T)>) -> Result<Vec<(Quantity, T)>, String> {
    for (i, (q, _)) in given.iter().enumerate() {
        if given[..i].iter().any(|(p, _)| p == q) {
            return Err(format!("{flag} names the {q} twice: give it once"));
        }
    }
    Ok(given)
}

/// A chosen column: its 0-based index, its unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Chosen {
    pub index: usize,
    pub unit: Unit,
    /// An efficiency column whose header and `--units` give no unit: the unit is read from
    /// its values ([`efficiency_unit_from_values`]); `unit` is a placeholder until then.
    pub unit_from_values: bool,
}

/// Compare header names as a user would type them: case and runs of spaces aside.
fn same_name(a: &str, b: &str) -> bool {
    let fold = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ").to_lowercase();
    fold(a) == fold(b)
}

/// Choose the column of `quantity` (alternatives: `also`, read when no column of `quantity`
/// is found, e.g. torque for an envelope's max torque). `Ok(None)`: no such column.
pub(crate) fn choose_column(
    header: &[String],
    quantity: Quantity,
    also: &[Quantity],
    options: &MapReadOptions,
) -> Result<Option<Chosen>, String> {
    if let Some((_, name)) = options.columns.iter().find(|(q, _)| *q == quantity) {
        let index = header.iter().position(|h| same_name(h, name)).ok_or_else(|| {
            format!("--columns names '{name}' for the {quantity}, but no header cell is '{name}'")
        })?;
        let written = unit_of_named_column(quantity, &header[index])?;
        let (unit, unit_from_values) = resolve_unit(quantity, &header[index], written, options)?;
        return Ok(Some(Chosen { index, unit, unit_from_values }));
    }
    for &q in std::iter::once(&quantity).chain(also) {
        let meanings: Vec<(usize, HeaderMeaning)> = header
            .iter()
            .enumerate()
            .map(|(i, h)| (i, read_header_cell(h)))
            .filter(|(_, m)| match m {
                HeaderMeaning::Known(k, _) | HeaderMeaning::NoUnit(k) | HeaderMeaning::UnknownUnit(k, _) => {
                    *k == q
                }
                HeaderMeaning::Other => false,
            })
            .collect();
        match meanings.as_slice() {
            [] => {}
            [(index, meaning)] => {
                let written = match meaning {
                    HeaderMeaning::Known(_, u) => Some(*u),
                    HeaderMeaning::UnknownUnit(_, text) => {
                        return Err(format!(
                            "the {q} column '{}' is in '{text}', not a unit evld reads: write one of {}",
                            header[*index],
                            q.unit_spellings()
                        ));
                    }
                    _ => None,
                };
                let (unit, unit_from_values) = resolve_unit(q, &header[*index], written, options)?;
                return Ok(Some(Chosen { index: *index, unit, unit_from_values }));
            }
            several => {
                let names: Vec<String> = several.iter().map(|(i, _)| format!("'{}'", header[*i])).collect();
                return Err(format!(
                    "{} columns could be the {q}: {}; choose one with --columns \"{}={}\"",
                    several.len(),
                    names.join(", "),
                    quantity.name(),
                    header[several[0].0]
                ));
            }
        }
    }
    Ok(None)
}

/// The unit of a chosen column, and whether it is to be read from the values (an efficiency
/// column without one: fractions and per cent cannot be confused once the values are seen).
fn resolve_unit(
    quantity: Quantity,
    column: &str,
    written: Option<Unit>,
    options: &MapReadOptions,
) -> Result<(Unit, bool), String> {
    match (written, options.unit_given(quantity)) {
        (Some(w), Some(g)) if w != g => {
            Err(format!("--units says the {quantity} is in {g}, but its column '{column}' says {w}"))
        }
        (Some(u), _) | (None, Some(u)) => Ok((u, false)),
        (None, None) if quantity == Quantity::Efficiency => Ok((Unit::Fraction, true)),
        (None, None) => Err(no_unit_message(quantity, column)),
    }
}

/// The error for a column whose header and `--units` give no unit.
pub(crate) fn no_unit_message(quantity: Quantity, column: &str) -> String {
    format!(
        "the {quantity} column '{column}' has no unit: write it as '{column} [unit]' ({}) or give --units {}=UNIT",
        quantity.unit_spellings(),
        quantity.name()
    )
}

/// The unit of an efficiency column without one, from its values (those of points with both
/// speed and torque, as the no-load points may hold 0): fractions when every value lies in
/// (0, 1], per cent when every value lies in (1, 100] and one exceeds 1.5; `None` otherwise
/// (the column then needs its unit written).
pub(crate) fn efficiency_unit_from_values(values: impl Iterator<Item = f64>) -> Option<(Unit, f64, f64)> {
    let (mut low, mut high, mut any) = (f64::INFINITY, f64::NEG_INFINITY, false);
    for v in values {
        if !v.is_finite() {
            return None;
        }
        (low, high, any) = (low.min(v), high.max(v), true);
    }
    if !any {
        return None;
    }
    if low > 0.0 && high <= 1.0 {
        Some((Unit::Fraction, low, high))
    } else if low > 1.0 && high <= 100.0 && high > 1.5 {
        Some((Unit::Percent, low, high))
    } else {
        None
    }
}

/// The columns of a long motor map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct LongChoice {
    pub speed: Chosen,
    pub torque: Chosen,
    /// Efficiency, or loss when the map gives no efficiency.
    pub value: Chosen,
    pub value_quantity: Quantity,
    /// The torque column holds the mechanical power P (no torque column): T = P/ω.
    pub torque_from_power: bool,
}

/// Choose a long map's columns; the error lists what is needed.
pub(crate) fn choose_map_columns(header: &[String], options: &MapReadOptions) -> Result<LongChoice, String> {
    let found = |q: Quantity| matches!(choose_column(header, q, &[], options), Ok(Some(_)));
    if let Ok(Some(c)) = choose_column(header, Quantity::MaxTorque, &[], options)
        && !found(Quantity::Efficiency)
        && !found(Quantity::Loss)
        && !found(Quantity::ElectricalPower)
    {
        return Err(format!(
            "this looks like a torque envelope, not a map: it has the max torque column '{}' and no efficiency or loss column; give it with --envelope, and the map as MAP",
            header[c.index]
        ));
    }
    let speed = choose_column(header, Quantity::Speed, &[], options)?
        .ok_or("no speed column: expected a header such as 'speed [rpm]', 'n [1/min]', 'speed_radps' (or choose one with --columns speed=NAME)")?;
    let (torque, torque_from_power) = match choose_column(header, Quantity::Torque, &[], options)? {
        Some(c) => (c, false),
        None => match choose_column(header, Quantity::Power, &[], options)? {
            Some(c) => (c, true),
            None => return Err("no torque column (nor a mechanical power column): expected a header such as 'torque [Nm]', 'M [Nm]', 'torque_nm' or 'power [kW]' (or choose one with --columns torque=NAME)".to_owned()),
        },
    };
    let (value, value_quantity) = match choose_column(header, Quantity::Efficiency, &[], options)? {
        Some(c) => (c, Quantity::Efficiency),
        None => match choose_column(header, Quantity::Loss, &[], options)? {
            Some(c) => (c, Quantity::Loss),
            None => match choose_column(header, Quantity::ElectricalPower, &[], options)? {
                Some(c) => (c, Quantity::ElectricalPower),
                None => {
                    return Err("no efficiency column (nor a loss or electrical power column): expected a header such as 'efficiency [%]', 'eta [-]', 'Eff (%)', 'loss [W]' or 'electrical power [kW]' (or choose one with --columns efficiency=NAME)".to_owned());
                }
            },
        },
    };
    Ok(LongChoice { speed, torque, value, value_quantity, torque_from_power })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bare efficiency header's unit is read from its values, and only where they cannot be
    /// the other unit.
    #[test]
    fn a_bare_efficiency_unit_is_read_from_unambiguous_values() {
        let unit = |v: &[f64]| efficiency_unit_from_values(v.iter().copied()).map(|(u, _, _)| u);
        assert_eq!(unit(&[0.59, 0.96, 1.0]), Some(Unit::Fraction));
        assert_eq!(unit(&[59.0, 96.0]), Some(Unit::Percent));
        assert_eq!(unit(&[1.2, 1.4]), None, "1.2–1.4 % or a mistake: not guessed");
        assert_eq!(unit(&[0.5, 90.0]), None, "fractions and per cent mixed");
        assert_eq!(unit(&[0.0, 0.9]), None, "0 is no efficiency of a loaded point");
        assert_eq!(unit(&[90.0, 101.0]), None);
        assert_eq!(unit(&[]), None);
        let h = header(&["speed [rpm]", "torque [Nm]", "efficiency"]);
        let c = choose_map_columns(&h, &MapReadOptions::default()).unwrap();
        assert!(c.value.unit_from_values);
        let given = MapReadOptions {
            units: vec![(Quantity::Efficiency, Unit::Percent)],
            ..MapReadOptions::default()
        };
        let c = choose_map_columns(&h, &given).unwrap();
        assert!(!c.value.unit_from_values && c.value.unit == Unit::Percent);
    }

    fn header(cells: &[&str]) -> Vec<String> {
        cells.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn columns_are_chosen_by_vocabulary_or_by_name() {
        let h = header(&[
            "t [s]",
            "SO_N_HM [1/min]",
            "M_HMmess [Nm]",
            "Eff_Motor_PA [%]",
            "n [1/min]",
            "M [Nm]",
            "eta [%]",
        ]);
        let c = choose_map_columns(&h, &MapReadOptions::default()).unwrap();
        assert_eq!((c.speed.index, c.torque.index, c.value.index), (4, 5, 6));
        let options = MapReadOptions {
            columns: MapReadOptions::parse_columns(
                "speed=SO_N_HM [1/min],torque=M_HMmess [Nm],efficiency=Eff_Motor_PA [%]",
            )
            .unwrap(),
            ..MapReadOptions::default()
        };
        let c = choose_map_columns(&h, &options).unwrap();
        assert_eq!((c.speed.index, c.torque.index, c.value.index), (1, 2, 3));
        assert_eq!(c.speed.unit, Unit::Rpm);
    }

    #[test]
    fn ambiguity_and_missing_units_are_errors_that_say_what_to_write() {
        let h = header(&["speed [rpm]", "motor speed [rpm]", "torque [Nm]", "efficiency [%]"]);
        let e = choose_map_columns(&h, &MapReadOptions::default()).unwrap_err();
        assert!(
            e.contains("2 columns could be the speed") && e.contains("--columns \"speed=speed [rpm]\""),
            "{e}"
        );
        let h = header(&["speed", "torque [Nm]", "efficiency [%]"]);
        let e = choose_map_columns(&h, &MapReadOptions::default()).unwrap_err();
        assert!(e.contains("has no unit") && e.contains("--units speed=UNIT"), "{e}");
        let options = MapReadOptions {
            units: MapReadOptions::parse_units("speed=rad/s").unwrap(),
            ..MapReadOptions::default()
        };
        assert_eq!(choose_map_columns(&h, &options).unwrap().speed.unit, Unit::Radps);
        let h = header(&["speed [rps]", "torque [Nm]", "efficiency [%]"]);
        let e = choose_map_columns(&h, &MapReadOptions::default()).unwrap_err();
        assert!(e.contains("'rps', not a unit") && e.contains("1/min"), "{e}");
        let h = header(&["speed [rpm]", "torque [Nm]", "loss [kW]"]);
        let c = choose_map_columns(&h, &MapReadOptions::default()).unwrap();
        assert_eq!((c.value_quantity, c.value.unit), (Quantity::Loss, Unit::KW));
        assert!(MapReadOptions::parse_units("torque=rpm").unwrap_err().contains("not a unit of torque"));
        assert!(MapReadOptions::parse_columns("velocity=v").unwrap_err().contains("not a quantity"));
    }
}
