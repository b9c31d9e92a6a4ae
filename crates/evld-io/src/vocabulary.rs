//! The header vocabulary: which words name which quantity, and which spellings name which unit.
//!
//! This is the one table evld reads motor-map and envelope headers with. A header cell is
//! split into a quantity name and a unit: the unit in `[..]` or `(..)` at the end
//! (`speed [1/min]`, `Eff (%)`), after a space (`M Nm`, `torque N m`), or as a suffix after `_`
//! (`speed_rpm`). The name is compared after lower-casing and folding `_`, `-`, `.` and runs of
//! spaces into one space; the unit after lower-casing and dropping spaces and the product
//! signs `·`, `⋅`, `*`, `.`, `-`. Each unit converts to SI by one factor ([`Unit::to_si`]).

use std::fmt;

/// A physical quantity a motor-map or envelope column can hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// Shaft speed.
    Speed,
    /// Shaft torque.
    Torque,
    /// Efficiency: P_mech/P_elec motoring, P_elec/|P_mech| generating.
    Efficiency,
    /// Mechanical (shaft) power.
    Power,
    /// Power loss P_elec − P_mech (motoring), |P_mech| − |P_elec| (generating).
    Loss,
    /// Electrical (input) power P_elec, instead of an efficiency or a loss: the loss is
    /// |P_elec| − |P_mech| motoring, |P_mech| − |P_elec| generating (either sign convention).
    ElectricalPower,
    /// The envelope's maximum torque at a speed.
    MaxTorque,
    /// The envelope's maximum power at a speed.
    MaxPower,
}

impl Quantity {
    /// Every quantity, in the order messages list them.
    pub const ALL: [Quantity; 8] = [
        Quantity::Speed,
        Quantity::Torque,
        Quantity::Efficiency,
        Quantity::Power,
        Quantity::Loss,
        Quantity::ElectricalPower,
        Quantity::MaxTorque,
        Quantity::MaxPower,
    ];

    /// The name used in messages and in `--columns`/`--units` (`speed`, `max_torque`).
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Speed => "speed",
            Quantity::Torque => "torque",
            Quantity::Efficiency => "efficiency",
            Quantity::Power => "power",
            Quantity::Loss => "loss",
            Quantity::ElectricalPower => "electrical_power",
            Quantity::MaxTorque => "max_torque",
            Quantity::MaxPower => "max_power",
        }
    }

    /// The quantity of a `--columns`/`--units` key (`speed`, `torque`, `efficiency`, …).
    pub fn from_key(key: &str) -> Option<Quantity> {
        let key = fold_name(key).replace(' ', "_");
        Quantity::ALL.into_iter().find(|q| q.name() == key)
    }

    /// The units this quantity may be given in.
    pub fn units(self) -> &'static [Unit] {
        match self {
            Quantity::Speed => &[Unit::Rpm, Unit::Krpm, Unit::Radps],
            Quantity::Torque | Quantity::MaxTorque => &[Unit::Nm, Unit::KNm, Unit::LbfFt, Unit::LbfIn],
            Quantity::Efficiency => &[Unit::Percent, Unit::Fraction],
            Quantity::Power | Quantity::Loss | Quantity::ElectricalPower | Quantity::MaxPower => {
                &[Unit::W, Unit::KW]
            }
        }
    }

    /// The spellings accepted for this quantity's units, for error messages.
    pub fn unit_spellings(self) -> String {
        self.units().iter().map(|u| u.spellings()).collect::<Vec<_>>().join("; ")
    }

    /// Words (folded) that name this quantity in a header.
    fn words(self) -> &'static [&'static str] {
        match self {
            Quantity::Speed => &[
                "speed",
                "n",
                "omega",
                "ω",
                "w",
                "rotational speed",
                "motor speed",
                "shaft speed",
                "rotor speed",
                "angular speed",
                "speed motor",
                "drehzahl",
            ],
            Quantity::Torque => {
                &["torque", "t", "m", "shaft torque", "motor torque", "torque motor", "trq", "drehmoment"]
            }
            Quantity::Efficiency => &[
                "efficiency",
                "eff",
                "eta",
                "η",
                "motor efficiency",
                "efficiency motor",
                "system efficiency",
                "drive efficiency",
                "wirkungsgrad",
            ],
            Quantity::Power => &[
                "power",
                "p",
                "mechanical power",
                "shaft power",
                "p mech",
                "pmech",
                "output power",
                "p out",
                "pout",
            ],
            Quantity::ElectricalPower => &[
                "electrical power",
                "electric power",
                "input power",
                "p in",
                "pin",
                "p el",
                "pel",
                "p elec",
                "pelec",
                "p dc",
                "pdc",
                "dc power",
                "inverter input power",
            ],
            Quantity::Loss => &[
                "loss",
                "losses",
                "power loss",
                "loss power",
                "p loss",
                "ploss",
                "total loss",
                "total losses",
                "verlust",
                "verluste",
            ],
            Quantity::MaxTorque => &[
                "max torque",
                "maximum torque",
                "peak torque",
                "torque max",
                "t max",
                "tmax",
                "max t",
                "limit torque",
                "torque limit",
            ],
            Quantity::MaxPower => &["max power", "maximum power", "peak power", "power max", "p max", "pmax"],
        }
    }

    /// The quantity a (folded) name stands for.
    fn of_name(folded: &str) -> Option<Quantity> {
        Quantity::ALL.into_iter().find(|q| q.words().contains(&folded))
    }
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name().replace('_', " "))
    }
}

/// A unit a column may be given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unit {
    /// Revolutions per minute.
    Rpm,
    /// Thousands of revolutions per minute.
    Krpm,
    /// Radians per second.
    Radps,
    /// Newton metre.
    Nm,
    /// Kilonewton metre.
    KNm,
    /// Pound-force foot (1 lbf·ft = 1.355 817 948 331 400 4 N·m).
    LbfFt,
    /// Pound-force inch (1 lbf·in = 0.112 984 829 027 616 7 N·m).
    LbfIn,
    /// Percent.
    Percent,
    /// A fraction (per unit).
    Fraction,
    /// Watt.
    W,
    /// Kilowatt.
    KW,
}

use crate::units::{NM_PER_LBF_FT, RADPS_PER_RPM};

impl Unit {
    /// The factor that takes a value in this unit to SI (rad/s, N·m, fraction, W).
    pub fn to_si(self) -> f64 {
        match self {
            Unit::Rpm => RADPS_PER_RPM,
            Unit::Krpm => 1000.0 * RADPS_PER_RPM,
            Unit::Radps | Unit::Nm | Unit::Fraction | Unit::W => 1.0,
            Unit::KNm | Unit::KW => 1000.0,
            Unit::LbfFt => NM_PER_LBF_FT,
            Unit::LbfIn => NM_PER_LBF_FT / 12.0,
            Unit::Percent => 0.01,
        }
    }

    /// A value in this unit, in SI, by the one conversion of [`crate::units`] where there is
    /// one (`rpm_to_radps`, `pct_to_frac`), so every reader converts to the same bits.
    pub fn value_to_si(self, value: f64) -> f64 {
        match self {
            Unit::Rpm => crate::units::rpm_to_radps(value),
            Unit::Krpm => crate::units::rpm_to_radps(1000.0 * value),
            Unit::Percent => crate::units::pct_to_frac(value),
            Unit::Radps | Unit::Nm | Unit::Fraction | Unit::W => value,
            Unit::KNm | Unit::KW | Unit::LbfFt | Unit::LbfIn => value * self.to_si(),
        }
    }

    /// The symbol messages use.
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::Rpm => "rpm",
            Unit::Krpm => "krpm",
            Unit::Radps => "rad/s",
            Unit::Nm => "N·m",
            Unit::KNm => "kN·m",
            Unit::LbfFt => "lbf·ft",
            Unit::LbfIn => "lbf·in",
            Unit::Percent => "%",
            Unit::Fraction => "-",
            Unit::W => "W",
            Unit::KW => "kW",
        }
    }

    /// Spellings accepted, for messages.
    fn spellings(self) -> &'static str {
        match self {
            Unit::Rpm => "rpm, 1/min, min^-1, r/min, rev/min, U/min",
            Unit::Krpm => "krpm, 1000 rpm, 1000/min",
            Unit::Radps => "rad/s, radps",
            Unit::Nm => "Nm, N·m, N m, N-m, N.m",
            Unit::KNm => "kNm, kN·m",
            Unit::LbfFt => "lbf·ft, lb-ft, lb·ft, ft·lbf, ft-lb",
            Unit::LbfIn => "lbf·in, lb-in, in·lbf",
            Unit::Percent => "%, pct, percent",
            Unit::Fraction => "-, fraction, frac, p.u.",
            Unit::W => "W",
            Unit::KW => "kW",
        }
    }

    /// The unit a written spelling stands for (any quantity).
    pub fn parse(written: &str) -> Option<Unit> {
        let raw = written.trim().to_lowercase();
        if matches!(raw.as_str(), "-" | "–" | "1" | "p.u." | "pu") {
            return Some(Unit::Fraction);
        }
        let folded: String = raw
            .chars()
            .filter(|c| !c.is_whitespace() && !matches!(c, '·' | '⋅' | '•' | '*' | '.' | '-' | '^' | '_'))
            .collect();
        let unit = match folded.as_str() {
            "rpm" | "1/min" | "min1" | "min⁻¹" | "r/min" | "rev/min" | "u/min" | "upm" | "revmin" => {
                Unit::Rpm
            }
            "krpm" | "1000rpm" | "1000/min" | "krev/min" => Unit::Krpm,
            "rad/s" | "radps" | "rad/sec" | "rads1" | "rads⁻¹" => Unit::Radps,
            "nm" | "newtonmeter" | "newtonmetre" | "newtonmeters" | "newtonmetres" => Unit::Nm,
            "knm" => Unit::KNm,
            "lbft" | "lbfft" | "ftlb" | "ftlbf" | "lbsft" | "ftlbs" => Unit::LbfFt,
            "lbin" | "lbfin" | "inlb" | "inlbf" => Unit::LbfIn,
            "%" | "pct" | "percent" => Unit::Percent,
            "fraction" | "frac" => Unit::Fraction,
            "w" | "watt" | "watts" => Unit::W,
            "kw" | "kilowatt" | "kilowatts" => Unit::KW,
            _ => return None,
        };
        Some(unit)
    }

    /// The unit of a `--units` value for `quantity`, or why not.
    pub fn for_quantity(quantity: Quantity, written: &str) -> Result<Unit, String> {
        match Unit::parse(written) {
            Some(u) if quantity.units().contains(&u) => Ok(u),
            _ => Err(format!(
                "'{written}' is not a unit of {quantity}: write one of {}",
                quantity.unit_spellings()
            )),
        }
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

/// What one header cell says.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum HeaderMeaning {
    /// A known quantity in a known unit.
    Known(Quantity, Unit),
    /// A known quantity without a unit.
    NoUnit(Quantity),
    /// A known quantity whose written unit is not one of its units.
    UnknownUnit(Quantity, String),
    /// Not a quantity evld reads (another column of a wide export, or a label).
    Other,
}

/// Fold a quantity name: lower case, `_ - .` and whitespace runs as one space.
fn fold_name(name: &str) -> String {
    name.to_lowercase()
        .split(|c: char| c.is_whitespace() || matches!(c, '_' | '-' | '.' | ':'))
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// Split a header cell into (name, unit text): `[..]` or `(..)` at the end, else a unit
/// after the last space or `_`, else no unit.
pub fn split_unit(cell: &str) -> (String, Option<String>) {
    let cell = cell.trim().trim_start_matches('\u{feff}').trim();
    for (open, close) in [('[', ']'), ('(', ')'), ('{', '}')] {
        if let Some(body) = cell.strip_suffix(close)
            && let Some(at) = body.rfind(open)
        {
            return (body[..at].trim().to_owned(), Some(body[at + open.len_utf8()..].trim().to_owned()));
        }
    }
    // "speed rpm", "torque N m", "speed_rpm", "max_torque_nm": try the last one or two words.
    let words: Vec<&str> =
        cell.split(|c: char| c.is_whitespace() || c == '_').filter(|w| !w.is_empty()).collect();
    for take in [2usize, 1] {
        if words.len() > take {
            let unit = words[words.len() - take..].join(" ");
            if Unit::parse(&unit).is_some() {
                return (words[..words.len() - take].join(" "), Some(unit));
            }
        }
    }
    (cell.to_owned(), None)
}

/// Read one header cell with the vocabulary.
pub fn read_header_cell(cell: &str) -> HeaderMeaning {
    let (name, unit) = split_unit(cell);
    let Some(quantity) = Quantity::of_name(&fold_name(&name)) else {
        // `speed_rps`: a quantity word, then a suffix that is not one of its units.
        let folded = fold_name(&name);
        if let Some((head, tail)) = folded.rsplit_once(' ')
            && let Some(quantity) = Quantity::of_name(head)
            && unit.is_none()
        {
            let suffix = name.trim().rsplit(|c: char| c.is_whitespace() || c == '_').next().unwrap_or(tail);
            return if is_unit_of_something_else(suffix) {
                HeaderMeaning::Other
            } else {
                HeaderMeaning::UnknownUnit(quantity, suffix.to_owned())
            };
        }
        return HeaderMeaning::Other;
    };
    match unit {
        None => HeaderMeaning::NoUnit(quantity),
        // `t [s]`, `T [°C]`, `n [-]` of a count: a unit of another quantity, so another column.
        Some(written) if is_unit_of_something_else(&written) => HeaderMeaning::Other,
        Some(written) => match Unit::parse(&written) {
            Some(u) if quantity.units().contains(&u) => HeaderMeaning::Known(quantity, u),
            _ => HeaderMeaning::UnknownUnit(quantity, written),
        },
    }
}

/// Units of quantities a motor map does not read (time, temperature, voltage, current, …):
/// a column `t [s]` is a time, not a torque.
fn is_unit_of_something_else(written: &str) -> bool {
    let folded: String = written.trim().to_lowercase().chars().filter(|c| !c.is_whitespace()).collect();
    matches!(
        folded.as_str(),
        "s" | "sec"
            | "ms"
            | "h"
            | "°c"
            | "degc"
            | "c"
            | "k"
            | "°f"
            | "v"
            | "a"
            | "hz"
            | "bar"
            | "kg"
            | "l/min"
            | "nm³/h"
    )
}

/// The unit written in a header cell chosen by `--columns` (its name need not be a quantity
/// word): the `[..]`/`(..)`/suffix unit, if it is one of `quantity`'s.
pub fn unit_of_named_column(quantity: Quantity, cell: &str) -> Result<Option<Unit>, String> {
    match split_unit(cell).1 {
        None => Ok(None),
        Some(written) => match Unit::parse(&written) {
            Some(u) if quantity.units().contains(&u) => Ok(Some(u)),
            _ => Err(format!(
                "column '{cell}': '{written}' is not a unit of {quantity}: write one of {}",
                quantity.unit_spellings()
            )),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use HeaderMeaning::Known;
    use Quantity::{Efficiency, ElectricalPower, Loss, MaxPower, MaxTorque, Power, Speed, Torque};
    use Unit::{Fraction, KNm, KW, Krpm, LbfFt, LbfIn, Nm, Percent, Radps, Rpm, W};

    #[test]
    fn the_vocabulary_reads_real_header_spellings() {
        let table: &[(&str, Quantity, Unit)] = &[
            ("speed_rpm", Speed, Rpm),
            ("speed [krpm]", Speed, Krpm),
            ("n [1000 rpm]", Speed, Krpm),
            ("speed [rpm]", Speed, Rpm),
            ("Speed (rpm)", Speed, Rpm),
            ("SPEED [RPM]", Speed, Rpm),
            ("n [1/min]", Speed, Rpm),
            ("N [1/min]", Speed, Rpm),
            ("n [min^-1]", Speed, Rpm),
            ("n [min-1]", Speed, Rpm),
            ("n (min⁻¹)", Speed, Rpm),
            ("speed [r/min]", Speed, Rpm),
            ("speed [rev/min]", Speed, Rpm),
            ("Drehzahl [U/min]", Speed, Rpm),
            ("motor speed [rpm]", Speed, Rpm),
            ("Motor Speed (rpm)", Speed, Rpm),
            ("shaft speed rpm", Speed, Rpm),
            ("rotational speed [1/min]", Speed, Rpm),
            ("speed_radps", Speed, Radps),
            ("speed [rad/s]", Speed, Radps),
            ("omega [rad/s]", Speed, Radps),
            ("ω [rad/s]", Speed, Radps),
            ("w (rad/sec)", Speed, Radps),
            ("torque_nm", Torque, Nm),
            ("Torque [Nm]", Torque, Nm),
            ("torque [N·m]", Torque, Nm),
            ("torque [N m]", Torque, Nm),
            ("Torque (N-m)", Torque, Nm),
            ("T [N.m]", Torque, Nm),
            ("M [Nm]", Torque, Nm),
            ("M Nm", Torque, Nm),
            ("shaft torque [N*m]", Torque, Nm),
            ("torque N m", Torque, Nm),
            ("torque [kN·m]", Torque, KNm),
            ("torque [kNm]", Torque, KNm),
            ("torque [lb-ft]", Torque, LbfFt),
            ("torque [lb·ft]", Torque, LbfFt),
            ("torque (ft·lbf)", Torque, LbfFt),
            ("torque [lbf·ft]", Torque, LbfFt),
            ("torque [lbf-in]", Torque, LbfIn),
            ("efficiency_pct", Efficiency, Percent),
            ("efficiency [%]", Efficiency, Percent),
            ("Eff (%)", Efficiency, Percent),
            ("η [%]", Efficiency, Percent),
            ("eta [-]", Efficiency, Fraction),
            ("efficiency [-]", Efficiency, Fraction),
            ("efficiency_frac", Efficiency, Fraction),
            ("Efficiency (fraction)", Efficiency, Fraction),
            ("eta_pct", Efficiency, Percent),
            ("motor efficiency [percent]", Efficiency, Percent),
            ("power [kW]", Power, KW),
            ("P_out [W]", Power, W),
            ("electrical power [kW]", ElectricalPower, KW),
            ("P_in [W]", ElectricalPower, W),
            ("P_elec (kW)", ElectricalPower, KW),
            ("DC power [W]", ElectricalPower, W),
            ("mechanical power [W]", Power, W),
            ("loss [W]", Loss, W),
            ("Power loss (kW)", Loss, KW),
            ("total losses [W]", Loss, W),
            ("max_torque_nm", MaxTorque, Nm),
            ("max torque [Nm]", MaxTorque, Nm),
            ("Maximum Torque (N·m)", MaxTorque, Nm),
            ("peak torque [lb-ft]", MaxTorque, LbfFt),
            ("max power [W]", MaxPower, W),
            ("max power [kW]", MaxPower, KW),
        ];
        assert!(table.len() >= 40);
        for &(cell, quantity, unit) in table {
            assert_eq!(read_header_cell(cell), Known(quantity, unit), "{cell}");
        }
    }

    #[test]
    fn missing_and_unknown_units_and_other_columns_are_told_apart() {
        assert_eq!(read_header_cell("speed"), HeaderMeaning::NoUnit(Speed));
        assert_eq!(read_header_cell("efficiency"), HeaderMeaning::NoUnit(Efficiency));
        assert_eq!(read_header_cell("speed [rps]"), HeaderMeaning::UnknownUnit(Speed, "rps".into()));
        assert_eq!(read_header_cell("torque [%]"), HeaderMeaning::UnknownUnit(Torque, "%".into()));
        assert_eq!(read_header_cell("speed_rps"), HeaderMeaning::UnknownUnit(Speed, "rps".into()));
        assert_eq!(read_header_cell("SO_N_HM [1/min]"), HeaderMeaning::Other);
        assert_eq!(read_header_cell("efficiency at max torque [%]"), HeaderMeaning::Other);
        assert_eq!(read_header_cell("Temp_Oil [°C]"), HeaderMeaning::Other);
        assert_eq!(read_header_cell("t [s]"), HeaderMeaning::Other);
        assert_eq!(read_header_cell("T [°C]"), HeaderMeaning::Other);
    }

    #[test]
    fn units_convert_to_si_exactly() {
        assert!((Rpm.to_si() * 30.0 - std::f64::consts::PI).abs() < 1e-15);
        assert!((LbfFt.to_si() - 1.355_817_948_331_400_4).abs() < 1e-15);
        assert!((LbfIn.to_si() * 12.0 - LbfFt.to_si()).abs() < 1e-15);
        assert!((Percent.to_si() - 0.01).abs() < 1e-18);
        assert_eq!(Unit::for_quantity(Torque, "lb-ft"), Ok(LbfFt));
        assert!(Unit::for_quantity(Torque, "rpm").unwrap_err().contains("Nm, N·m"));
        assert_eq!(Quantity::from_key("max torque"), Some(MaxTorque));
        assert_eq!(Quantity::from_key("Efficiency"), Some(Efficiency));
    }
}
