//! The unknowns every car of a test list shares — the accessory load, the wall-to-battery
//! (charger) efficiency and a scale on the motor's losses — their bounds, the bundled values
//! and the file `--save-calibration` writes. [`super::shared_fit`] fits them to a list:
//!
//! A run's AC energy per distance is exactly (W_shaft + s·W_loss + P_acc·t)/η (the drive
//! does not depend on the losses; the list's pack is ideal), so with x = (1/η, s/η, P_acc/η)
//! the model is linear: y ≈ x₁·W_shaft + x₂·W_loss + x₃·t, and the bounds η ∈ [0.75, 1],
//! s ∈ [0.25, 4], P_acc ∈ [0, 2000 W] are six linear inequalities in x. Σ ((ŷ − y)/y)² is
//! minimised under them by the calibration's constrained least squares (clarabel, polished
//! exactly on its active set).

use crate::error::{Result, refuse};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The shared unknowns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// Constant accessory load [W].
    pub accessory_power_w: f64,
    /// Wall-to-battery efficiency, the charger and the pack's losses [fraction].
    pub charger_efficiency_frac: f64,
    /// Scale on the motor's losses [-].
    pub motor_loss_scale: f64,
}

/// The bounds of the fit.
pub const CHARGER_EFFICIENCY_RANGE: (f64, f64) = (0.75, 1.0);
/// The bounds of the motor-loss scale.
pub const LOSS_SCALE_RANGE: (f64, f64) = (0.25, 4.0);
/// The bounds of the accessory load [W].
pub const ACCESSORY_RANGE_W: (f64, f64) = (0.0, 2000.0);

/// The bundled defaults (fitted to EPA's 2022 list without the five held-out makes).
pub const BUNDLED_CALIBRATION: &str = "bundled:certify/calibration.toml";

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CalibrationFile {
    calibration: Calibration,
    #[serde(default)]
    #[allow(dead_code, reason = "read so that a saved file's provenance is accepted")]
    provenance: Option<toml::Table>,
}

impl Calibration {
    /// Nothing added: no accessory, an ideal charger, the motor's own losses.
    pub const NONE: Self =
        Self { accessory_power_w: 0.0, charger_efficiency_frac: 1.0, motor_loss_scale: 1.0 };

    /// The bundled defaults.
    ///
    /// # Errors
    /// Never for the bundled file (a test reads it).
    pub fn bundled() -> Result<Self> {
        let path = crate::bundled::bundled(BUNDLED_CALIBRATION);
        Self::parse(&evld_io::read_input_text(&path)?, &path)
    }

    /// Read a calibration saved by `--save-calibration`.
    ///
    /// # Errors
    /// An unreadable file, or values out of the fit's bounds.
    pub fn read(path: &Path) -> Result<Self> {
        let text = evld_io::read_input_text(path)?;
        Self::parse(&text, path)
    }

    fn parse(text: &str, path: &Path) -> Result<Self> {
        let file: CalibrationFile = toml::from_str(text)
            .map_err(|e| crate::Error::Invalid(format!("{}: {}", path.display(), e.message().trim_end())))?;
        let c = file.calibration;
        let inside = |v: f64, (lo, hi): (f64, f64)| v.is_finite() && v >= lo && v <= hi;
        if !(inside(c.accessory_power_w, ACCESSORY_RANGE_W)
            && inside(c.charger_efficiency_frac, CHARGER_EFFICIENCY_RANGE)
            && inside(c.motor_loss_scale, LOSS_SCALE_RANGE))
        {
            refuse!(
                "{}: accessory_power_w = {}, charger_efficiency_frac = {}, motor_loss_scale = {}: each must lie in its bounds ({:?} W, {:?}, {:?})",
                path.display(),
                c.accessory_power_w,
                c.charger_efficiency_frac,
                c.motor_loss_scale,
                ACCESSORY_RANGE_W,
                CHARGER_EFFICIENCY_RANGE,
                LOSS_SCALE_RANGE
            );
        }
        Ok(c)
    }

    /// The file `--save-calibration` writes: the values and where they came from.
    pub fn to_toml(&self, provenance: &str) -> String {
        format!(
            "# evld certify --calibrate: the unknowns shared by every car of a test list.\n\
             [calibration]\naccessory_power_w = {}\ncharger_efficiency_frac = {}\nmotor_loss_scale = {}\n\n\
             [provenance]\nsource = {}\n",
            self.accessory_power_w,
            self.charger_efficiency_frac,
            self.motor_loss_scale,
            toml::Value::String(provenance.to_owned())
        )
    }

    pub(crate) fn from_x(x: [f64; 3]) -> Self {
        Self {
            accessory_power_w: x[2] / x[0],
            charger_efficiency_frac: 1.0 / x[0],
            motor_loss_scale: x[1] / x[0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_calibration_reads_and_a_saved_one_reads_back() {
        let c = Calibration::bundled().unwrap();
        let text = c.to_toml("test");
        assert_eq!(Calibration::parse(&text, Path::new("c.toml")).unwrap(), c);
        let bad = text.replace("motor_loss_scale = ", "motor_loss_scale = 9");
        assert!(Calibration::parse(&bad, Path::new("c.toml")).unwrap_err().to_string().contains("bounds"));
    }
}
