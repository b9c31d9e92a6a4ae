//! Efficiency-against-power curves as files: two columns, the output power as a fraction of
//! the machine's rated power (`power_fraction`, FASTSim's `pwr_out_frac`, or in percent
//! `power_pct`) and the efficiency (`efficiency` as a fraction, or `efficiency_pct`).

use crate::error::IoError;
use crate::table::{Header, SheetChoice, read_columns};
use std::path::Path;

/// Most points a curve file may have.
const MAX_CURVE_POINTS: usize = 10_000;

const FRACTION_NAMES: [&str; 4] = ["power_fraction", "power_frac", "pwr_out_frac", "fraction"];
const PERCENT_NAMES: [&str; 3] = ["power_pct", "power_fraction_pct", "pwr_out_perc"];
const EFFICIENCY_NAMES: [&str; 4] = ["efficiency", "efficiency_frac", "eff", "eta"];
const EFFICIENCY_PCT_NAMES: [&str; 2] = ["efficiency_pct", "eta_pct"];

/// A curve read from a file: power fractions (rising, from 0, or from below 0 for a signed
/// curve with its generating side) and efficiencies (fractions).
#[derive(Debug, Clone, PartialEq)]
pub struct PowerCurveFile {
    /// Output power over the rated power [-].
    pub power_fractions: Vec<f64>,
    /// Efficiency at each [fraction].
    pub efficiencies: Vec<f64>,
}

/// Read an efficiency-against-power curve (CSV or a workbook's first sheet with the columns).
///
/// # Errors
/// A file without the two columns (naming what it expects), a fraction that does not rise
/// from 0, an efficiency outside (0, 1]: each naming the row and column.
pub fn read_power_curve(path: &Path) -> Result<PowerCurveFile, IoError> {
    let scale = std::cell::Cell::new((1.0, 1.0));
    let chooser = |h: &Header| {
        let (power, power_scale) = match (h.find(&FRACTION_NAMES), h.find(&PERCENT_NAMES)) {
            (Some((i, _)), None) => (i, 1.0),
            (None, Some((i, _))) => (i, 0.01),
            (Some(_), Some(_)) => {
                return Err("both a power fraction and a power percent column: keep one".to_owned());
            }
            (None, None) => {
                return Err("no power column: expected power_fraction (output power over the rated power; FASTSim's pwr_out_frac) or power_pct".to_owned());
            }
        };
        let (efficiency, efficiency_scale) = match (h.find(&EFFICIENCY_NAMES), h.find(&EFFICIENCY_PCT_NAMES))
        {
            (Some((i, _)), None) => (i, 1.0),
            (None, Some((i, _))) => (i, 0.01),
            (Some(_), Some(_)) => {
                return Err("both an efficiency and an efficiency_pct column: keep one".to_owned());
            }
            (None, None) => {
                return Err(
                    "no efficiency column: expected efficiency (a fraction) or efficiency_pct".to_owned()
                );
            }
        };
        scale.set((power_scale, efficiency_scale));
        Ok(vec![power, efficiency])
    };
    let columns = read_columns(path, SheetChoice::FirstMatching, &chooser, MAX_CURVE_POINTS, "curve points")?;
    let (power_scale, efficiency_scale) = scale.get();
    let power_fractions: Vec<f64> = columns.values[0].iter().map(|p| p * power_scale).collect();
    let efficiencies: Vec<f64> = columns.values[1].iter().map(|e| e * efficiency_scale).collect();
    if power_fractions.len() < 2 {
        return Err(IoError::Parameter {
            path: path.to_owned(),
            reason: format!("{} curve points: a curve needs at least two", power_fractions.len()),
        });
    }
    for (r, (&p, &e)) in power_fractions.iter().zip(&efficiencies).enumerate() {
        if r == 0 && (p.is_nan() || p > 0.0) {
            return Err(columns.bad(
                r,
                0,
                format!(
                    "power fraction {p}: the curve must start at 0 (no power), or below 0 for a signed curve"
                ),
            ));
        }
        if r > 0 && p <= power_fractions[r - 1] {
            return Err(columns.bad(
                r,
                0,
                format!("power fraction {p}: must be greater than the previous row's"),
            ));
        }
        if !(e > 0.0 && e <= 1.0) {
            return Err(columns.bad(r, 1, format!("efficiency {e}: must lie in (0, 1] (a fraction; name the column efficiency_pct for percent)")));
        }
    }
    Ok(PowerCurveFile { power_fractions, efficiencies })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn file(text: &str) -> tempfile::NamedTempFile {
        let mut f = tempfile::Builder::new().suffix(".csv").tempfile().unwrap();
        f.write_all(text.as_bytes()).unwrap();
        f
    }

    #[test]
    fn reads_fractions_or_percents_and_locates_a_bad_row() {
        let c =
            read_power_curve(file("power_fraction,efficiency\n0,0.8\n0.5,0.95\n1,0.93\n").path()).unwrap();
        assert_eq!(c.power_fractions, vec![0.0, 0.5, 1.0]);
        let c = read_power_curve(file("power [%],efficiency [%]\n0,80\n100,93\n").path()).unwrap();
        assert!((c.efficiencies[1] - 0.93).abs() < 1e-15 && (c.power_fractions[1] - 1.0).abs() < 1e-15);
        let e = read_power_curve(file("power_fraction,efficiency\n0,0.8\n0.5,93\n").path())
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 3, column 2 (efficiency)") && e.contains("efficiency_pct"), "{e}");
        let e = read_power_curve(file("power_fraction,efficiency\n0.1,0.8\n0.5,0.9\n").path())
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 2, column 1") && e.contains("must start at 0"), "{e}");
        let e = read_power_curve(file("power_fraction,efficiency\n0,0.8\n0,0.9\n").path())
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 3") && e.contains("greater than the previous"), "{e}");
        let e = read_power_curve(file("p,q\n0,1\n").path()).unwrap_err().to_string();
        assert!(e.contains("no power column"), "{e}");
    }
}
