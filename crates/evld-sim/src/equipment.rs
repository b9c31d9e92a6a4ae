//! What a certification sheet adds to the car beyond its road load and drive: a constant
//! accessory load, the limits of regenerative braking (the friction brakes take the rest),
//! the charger between the wall and the battery, and the usable window of the battery's
//! state of charge.

use crate::error::SimError;
use serde::{Deserialize, Serialize};

/// Regenerative braking's limits. The motor regenerates at most `max_torque_nm` and at most
/// `max_power_w` (|T|·ω), scaled below `fade` by a linear fade to zero; the friction brakes
/// take whatever braking force the motor does not, and their energy is booked
/// ([`crate::EnergyBreakdown::friction_brake_j`]). Without limits every braking force is
/// regenerated down to 0 km/h, as the thesis's program does.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Regeneration {
    /// Largest regenerating power at the shaft [W]; `None`: the envelope's.
    pub max_power_w: Option<f64>,
    /// Largest regenerating torque [N·m]; `None`: the envelope's.
    pub max_torque_nm: Option<f64>,
    /// The low-speed fade; `None`: full regeneration down to a stop.
    pub fade: Option<RegenFade>,
}

/// Regeneration fades linearly with the vehicle speed: none at or below `zero_speed_mps`,
/// all of it at or above `full_speed_mps`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RegenFade {
    /// At and below this speed the friction brakes take all the braking [m/s].
    pub zero_speed_mps: f64,
    /// At and above this speed regeneration is unfaded [m/s].
    pub full_speed_mps: f64,
}

impl Regeneration {
    /// Whether any limit applies (without one, the motor takes every braking torque).
    pub fn limits(&self) -> bool {
        self.max_power_w.is_some() || self.max_torque_nm.is_some() || self.fade.is_some()
    }

    /// The share of regeneration the fade allows at vehicle speed `speed_mps` [fraction].
    #[inline]
    pub fn fade_frac(&self, speed_mps: f64) -> f64 {
        match self.fade {
            None => 1.0,
            Some(f) if speed_mps >= f.full_speed_mps => 1.0,
            Some(f) if speed_mps <= f.zero_speed_mps => 0.0,
            Some(f) => (speed_mps - f.zero_speed_mps) / (f.full_speed_mps - f.zero_speed_mps),
        }
    }

    /// The torque the motor takes of a braking torque `torque_nm` (< 0) at shaft speed
    /// `shaft_speed_radps` and vehicle speed `speed_mps` [N·m]: the torque itself within the
    /// caps, otherwise the cap, times the fade's share. Driving torques pass unchanged.
    #[inline]
    pub fn motor_torque_nm(&self, torque_nm: f64, shaft_speed_radps: f64, speed_mps: f64) -> f64 {
        if torque_nm >= 0.0 {
            return torque_nm;
        }
        let mut cap_nm = self.max_torque_nm.unwrap_or(f64::INFINITY);
        if let Some(p) = self.max_power_w
            && shaft_speed_radps > 0.0
        {
            cap_nm = cap_nm.min(p / shaft_speed_radps);
        }
        // The fade takes its share of what the caps allow (∞·0 would be NaN).
        torque_nm.max(-cap_nm) * self.fade_frac(speed_mps)
    }

    fn validate(&self) -> Result<(), SimError> {
        for (name, value, unit) in [
            ("regeneration.max_power_w", self.max_power_w, "W"),
            ("regeneration.max_torque_nm", self.max_torque_nm, "N·m"),
        ] {
            if let Some(v) = value
                && !(v.is_finite() && v >= 0.0)
            {
                return Err(SimError::BadParameter {
                    name,
                    value: v,
                    unit,
                    rule: "must be a finite number, 0 or above",
                });
            }
        }
        if let Some(f) = self.fade {
            let ok = f.zero_speed_mps.is_finite()
                && f.full_speed_mps.is_finite()
                && f.zero_speed_mps >= 0.0
                && f.full_speed_mps > f.zero_speed_mps;
            if !ok {
                return Err(SimError::BadParameter {
                    name: "regeneration.fade_full_speed",
                    value: f.full_speed_mps,
                    unit: "m/s",
                    rule: "must be finite and above the fade's zero speed, which must be 0 or above",
                });
            }
        }
        Ok(())
    }
}

/// The usable window of the battery's state of charge, for range [fractions, 0–1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SocWindow {
    /// Lowest usable state of charge [fraction].
    pub min_frac: f64,
    /// Highest usable state of charge [fraction].
    pub max_frac: f64,
}

impl Default for SocWindow {
    /// The whole pack, 0 to 1.
    fn default() -> Self {
        Self { min_frac: 0.0, max_frac: 1.0 }
    }
}

impl SocWindow {
    /// The usable share of the pack [fraction].
    pub fn width_frac(&self) -> f64 {
        self.max_frac - self.min_frac
    }
}

/// What a certification sheet describes beyond the road load and the drive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Equipment {
    /// Constant accessory load drawn from the battery's terminals, driving or standing [W].
    pub accessory_power_w: f64,
    /// Regenerative braking's limits.
    pub regeneration: Regeneration,
    /// The charger's efficiency, AC energy at the wall to energy into the cells [fraction];
    /// 1 when the vehicle file gives none (AC figures are then the DC ones).
    pub charger_efficiency_frac: f64,
    /// The usable state-of-charge window, for range.
    pub usable_soc: SocWindow,
}

impl Default for Equipment {
    /// None of it: no accessories, unlimited regeneration, an ideal charger, the whole pack.
    fn default() -> Self {
        Self {
            accessory_power_w: 0.0,
            regeneration: Regeneration::default(),
            charger_efficiency_frac: 1.0,
            usable_soc: SocWindow::default(),
        }
    }
}

impl Equipment {
    /// Check every value's range.
    ///
    /// # Errors
    /// [`SimError::BadParameter`] naming the value.
    pub fn validate(&self) -> Result<(), SimError> {
        let p = self.accessory_power_w;
        if !(p.is_finite() && p >= 0.0) {
            return Err(SimError::BadParameter {
                name: "accessories.power_w",
                value: p,
                unit: "W",
                rule: "must be a finite number, 0 or above",
            });
        }
        self.regeneration.validate()?;
        let eta = self.charger_efficiency_frac;
        if !(eta.is_finite() && eta > 0.0 && eta <= 1.0) {
            return Err(SimError::BadParameter {
                name: "charger.efficiency",
                value: eta,
                unit: "(fraction)",
                rule: "must lie in (0, 1]",
            });
        }
        let w = self.usable_soc;
        let ok = w.min_frac.is_finite() && w.max_frac.is_finite() && w.min_frac >= 0.0 && w.max_frac <= 1.0;
        if !(ok && w.max_frac > w.min_frac) {
            return Err(SimError::BadParameter {
                name: "battery.usable_soc",
                value: w.max_frac,
                unit: "(fraction)",
                rule: "the window must lie in [0, 1] with its top above its bottom",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_regeneration_limits_cap_braking_torque_only() {
        let regen = Regeneration {
            max_power_w: Some(50_000.0),
            max_torque_nm: Some(200.0),
            fade: Some(RegenFade { zero_speed_mps: 1.0, full_speed_mps: 3.0 }),
        };
        assert_eq!(regen.motor_torque_nm(300.0, 100.0, 10.0).to_bits(), 300.0_f64.to_bits());
        // Torque-limited at low shaft speed, power-limited above 250 rad/s.
        assert!((regen.motor_torque_nm(-300.0, 100.0, 10.0) + 200.0).abs() < 1e-12);
        assert!((regen.motor_torque_nm(-300.0, 500.0, 10.0) + 100.0).abs() < 1e-12);
        assert!((regen.motor_torque_nm(-50.0, 500.0, 10.0) + 50.0).abs() < 1e-12);
        // Half way through the fade: half the cap.
        assert!((regen.motor_torque_nm(-300.0, 100.0, 2.0) + 100.0).abs() < 1e-12);
        assert!((regen.motor_torque_nm(-50.0, 100.0, 2.0) + 25.0).abs() < 1e-12);
        assert!(regen.motor_torque_nm(-300.0, 100.0, 0.5).abs() < 1e-12);
        let fade_only = Regeneration { fade: regen.fade, ..Regeneration::default() };
        assert!((fade_only.motor_torque_nm(-300.0, 100.0, 2.0) + 150.0).abs() < 1e-12);
        assert!(fade_only.motor_torque_nm(-300.0, 100.0, 0.5).abs() < 1e-12);
        assert!(!Regeneration::default().limits());
        assert_eq!(
            Regeneration::default().motor_torque_nm(-300.0, 100.0, 0.1).to_bits(),
            (-300.0_f64).to_bits()
        );
    }

    #[test]
    fn bad_values_are_named() {
        let mut e = Equipment { accessory_power_w: -1.0, ..Equipment::default() };
        assert!(e.validate().unwrap_err().to_string().contains("accessories.power_w"));
        e.accessory_power_w = 300.0;
        e.charger_efficiency_frac = 1.2;
        assert!(e.validate().unwrap_err().to_string().contains("charger.efficiency"));
        e.charger_efficiency_frac = 0.9;
        e.usable_soc = SocWindow { min_frac: 0.5, max_frac: 0.4 };
        assert!(e.validate().unwrap_err().to_string().contains("usable_soc"));
        e.usable_soc = SocWindow::default();
        e.regeneration.fade = Some(RegenFade { zero_speed_mps: 3.0, full_speed_mps: 1.0 });
        assert!(e.validate().unwrap_err().to_string().contains("fade"));
    }
}
