//! Vehicle files (TOML). Unknown keys are errors, so a typo is never silently ignored.

use crate::error::IoError;
use crate::machines::DriveSpec;
use crate::units::{kmh_to_mps, pct_to_frac};
use evld_sim::{BatteryParams, PidGains, Vehicle, VehicleParams};
use serde::Deserialize;
use std::path::Path;

mod road_load;
use road_load::{RoadLoadSection, road_load};

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleFile {
    name: String,
    mass: MassSection,
    wheels: WheelSection,
    motor: MotorSection,
    transmission: TransmissionSection,
    road_load: RoadLoadSection,
    #[serde(default)]
    driver: DriverSection,
    #[serde(default)]
    battery: Option<BatterySection>,
    #[serde(default)]
    accessories: Option<AccessorySection>,
    #[serde(default)]
    charger: Option<ChargerSection>,
    #[serde(default)]
    regeneration: Option<RegenerationSection>,
    /// One machine per axle ([`crate::machines`]).
    #[serde(default)]
    motors: Vec<crate::machines::MachineSection>,
    #[serde(default)]
    drive: Option<crate::machines::DriveSection>,
}

/// A constant accessory load.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct AccessorySection {
    power_w: f64,
}

/// The charger, AC at the wall to the battery.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct ChargerSection {
    efficiency_pct: f64,
}

/// Regenerative braking's limits.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RegenerationSection {
    max_power_kw: Option<f64>,
    max_torque_nm: Option<f64>,
    fade_zero_speed_kmh: Option<f64>,
    fade_full_speed_kmh: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct MassSection {
    vehicle_kg: Option<f64>,
    /// A certification sheet's equivalent test weight (EPA), in place of vehicle_kg.
    test_weight_lb: Option<f64>,
    #[serde(default)]
    payload_kg: f64,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct WheelSection {
    count: u32,
    radius_m: f64,
    inertia_kgm2: f64,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct MotorSection {
    #[serde(default = "one")]
    count: u32,
    inertia_kgm2: f64,
    /// The winding's α [1/K] (default copper's 0.00393).
    copper_temp_coefficient_per_k: Option<f64>,
}

fn one() -> u32 {
    1
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct TransmissionSection {
    gear_ratio: Option<f64>,
    /// Motor rpm per mph (EPA's N/V ratio), in place of gear_ratio: with the wheel radius it
    /// gives the overall ratio.
    nv_rpm_per_mph: Option<f64>,
    #[serde(default)]
    inertia_kgm2: f64,
    efficiency_pct: f64,
}

/// Optional: a model without gains gets evld's default driver for the car and motor.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct DriverSection {
    pedal: Option<GainsSection>,
    force: Option<GainsSection>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct GainsSection {
    kp: f64,
    ki: f64,
    kd: f64,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct BatterySection {
    capacity_ah: f64,
    open_circuit_voltage_v: f64,
    internal_resistance_ohm: f64,
    initial_soc_pct: f64,
    #[serde(default)]
    usable_soc_min_pct: Option<f64>,
    #[serde(default)]
    usable_soc_max_pct: Option<f64>,
}

/// The accessories, charger, regeneration limits and usable window a file gives.
fn equipment(file: &VehicleFile) -> Result<evld_sim::Equipment, String> {
    let mut e = evld_sim::Equipment::default();
    if let Some(a) = &file.accessories {
        e.accessory_power_w = a.power_w;
    }
    if let Some(c) = &file.charger {
        if !(c.efficiency_pct.is_finite() && c.efficiency_pct > 0.0 && c.efficiency_pct <= 100.0) {
            return Err(format!("[charger] efficiency_pct = {}: must lie in (0, 100]", c.efficiency_pct));
        }
        e.charger_efficiency_frac = pct_to_frac(c.efficiency_pct);
    }
    if let Some(r) = &file.regeneration {
        e.regeneration.max_power_w = r.max_power_kw.map(|kw| kw * 1000.0);
        e.regeneration.max_torque_nm = r.max_torque_nm;
        e.regeneration.fade = match (r.fade_zero_speed_kmh, r.fade_full_speed_kmh) {
            (None, None) => None,
            (Some(zero), Some(full)) => {
                if !(zero.is_finite() && full.is_finite() && zero >= 0.0 && full > zero) {
                    return Err(format!(
                        "[regeneration] fade_zero_speed_kmh = {zero}, fade_full_speed_kmh = {full}: the fade needs 0 ≤ zero speed < full speed"
                    ));
                }
                Some(evld_sim::RegenFade {
                    zero_speed_mps: kmh_to_mps(zero),
                    full_speed_mps: kmh_to_mps(full),
                })
            }
            _ => {
                return Err(
                    "[regeneration] fade_zero_speed_kmh and fade_full_speed_kmh go together".to_owned()
                );
            }
        };
    }
    if let Some(b) = &file.battery {
        let min = b.usable_soc_min_pct.unwrap_or(0.0);
        let max = b.usable_soc_max_pct.unwrap_or(100.0);
        if !(min.is_finite() && max.is_finite() && min >= 0.0 && max <= 100.0 && max > min) {
            return Err(format!(
                "[battery] usable_soc_min_pct = {min}, usable_soc_max_pct = {max}: the window needs 0 ≤ min < max ≤ 100"
            ));
        }
        e.usable_soc = evld_sim::SocWindow { min_frac: pct_to_frac(min), max_frac: pct_to_frac(max) };
    }
    e.validate().map_err(|e| e.to_string())?;
    Ok(e)
}

/// Parse a vehicle file's text; `path` is for messages.
pub fn parse_vehicle(text: &str, path: &Path) -> Result<Vehicle, IoError> {
    parse_vehicle_and_machines(text, path).map(|(vehicle, _)| vehicle)
}

/// [`parse_vehicle`], and the machines the file gives (`[[motors]]`, [`crate::machines`];
/// `None` without them), their paths resolved against `path`.
///
/// # Errors
/// As [`parse_vehicle`].
pub fn parse_vehicle_and_machines(text: &str, path: &Path) -> Result<(Vehicle, Option<DriveSpec>), IoError> {
    VehicleSpec::parse(text, path)?.vehicle_and_machines()
}

/// A vehicle file as read: its sections as written (the mass, the road load's physical
/// description, the machines), from which the vehicle is built, and built again with another
/// mass (its road load following the mass, as the file's description says) without writing
/// or parsing any text.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleSpec {
    file: VehicleFile,
    /// The file (or the name of the table) for messages; relative machine paths resolve
    /// against its folder.
    path: std::path::PathBuf,
}

impl VehicleSpec {
    /// A vehicle file's text; `path` is for messages.
    ///
    /// # Errors
    /// A TOML syntax error or an unknown, missing or mistyped key, with its line and column.
    pub fn parse(text: &str, path: &Path) -> Result<Self, IoError> {
        let file: VehicleFile = toml::from_str(text).map_err(|e| {
            let at = e.span().map(|span| {
                let before = text.get(..span.start).unwrap_or(text);
                let line = before.matches('\n').count() + 1;
                let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
                format!("line {line}, column {column}: ")
            });
            IoError::Parameter {
                path: path.to_owned(),
                reason: format!("{}{}", at.unwrap_or_default(), e.message().trim_end()),
            }
        })?;
        Ok(Self { file, path: path.to_owned() })
    }

    /// The same tables held in memory (e.g. a Python dict), named `name` in messages.
    ///
    /// # Errors
    /// An unknown, missing or mistyped key, named.
    pub fn from_table(table: toml::Table, name: &Path) -> Result<Self, IoError> {
        let file = VehicleFile::deserialize(toml::Value::Table(table)).map_err(|e| IoError::Parameter {
            path: name.to_owned(),
            reason: e.message().trim_end().to_owned(),
        })?;
        Ok(Self { file, path: name.to_owned() })
    }

    /// Read a vehicle file.
    ///
    /// # Errors
    /// As [`read_vehicle`].
    pub fn read(path: &Path) -> Result<Self, IoError> {
        Self::parse(&crate::input::read_input_text(path)?, path)
    }

    /// The file (or the table's name) it was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The same vehicle with `[mass] vehicle_kg` (the mass without payload) set to
    /// `vehicle_kg` in place of the file's vehicle_kg or test weight.
    #[must_use]
    pub fn with_vehicle_kg(&self, vehicle_kg: f64) -> Self {
        let mut spec = self.clone();
        spec.file.mass.vehicle_kg = Some(vehicle_kg);
        spec.file.mass.test_weight_lb = None;
        spec
    }

    /// The vehicle.
    ///
    /// # Errors
    /// As [`parse_vehicle`].
    pub fn vehicle(&self) -> Result<Vehicle, IoError> {
        self.vehicle_and_machines().map(|(vehicle, _)| vehicle)
    }

    /// The vehicle, and the machines the file gives ([`parse_vehicle_and_machines`]).
    ///
    /// # Errors
    /// A value out of its range, or sections that contradict each other.
    pub fn vehicle_and_machines(&self) -> Result<(Vehicle, Option<DriveSpec>), IoError> {
        build(&self.file, &self.path)
    }
}

/// The vehicle `file` describes (`path` for messages and the machines' relative paths).
fn build(file: &VehicleFile, path: &Path) -> Result<(Vehicle, Option<DriveSpec>), IoError> {
    let parameter = |reason: String| IoError::Parameter { path: path.to_owned(), reason };
    let vehicle_kg = match (file.mass.vehicle_kg, file.mass.test_weight_lb) {
        (Some(kg), None) => {
            if !(kg.is_finite() && kg > 0.0) {
                return Err(parameter(format!(
                    "[mass] vehicle_kg = {kg} kg: must be a finite number above 0"
                )));
            }
            kg
        }
        (None, Some(lb)) => {
            if !(lb.is_finite() && lb > 0.0) {
                return Err(parameter(format!(
                    "[mass] test_weight_lb = {lb} lb: must be a finite number above 0"
                )));
            }
            lb * crate::units::KG_PER_LB
        }
        (Some(_), Some(_)) => {
            return Err(parameter("[mass] gives vehicle_kg and test_weight_lb: give one".to_owned()));
        }
        (None, None) => {
            return Err(parameter(
                "[mass] needs vehicle_kg, or test_weight_lb (a certification sheet's equivalent test weight)"
                    .to_owned(),
            ));
        }
    };
    if !(file.mass.payload_kg.is_finite() && file.mass.payload_kg >= 0.0) {
        return Err(parameter(format!(
            "[mass] payload_kg = {} kg: must be a finite number, 0 or above",
            file.mass.payload_kg
        )));
    }
    let mass_kg = vehicle_kg + file.mass.payload_kg;
    let machines = crate::machines::drive_spec(&file.motors, file.drive.as_ref(), path).map_err(parameter)?;
    let (mut motor_count, mut motor_inertia_kgm2) = (file.motor.count, file.motor.inertia_kgm2);
    let gear_ratio = match (file.transmission.gear_ratio, file.transmission.nv_rpm_per_mph) {
        (None, None) if machines.is_some() => {
            // The machines' own ratios: the vehicle's is the first driven machine's, and the
            // rotors' inertia is reflected to its shaft, J₁ + J₂·(i₂/i₁)².
            let spec = machines.as_ref().map(|s| s.driven_machines()).unwrap_or_default();
            let first_ratio = spec[0].gear_ratio;
            let reflected_kgm2: f64 = spec
                .iter()
                .map(|m| {
                    let rho = m.gear_ratio / first_ratio;
                    m.inertia_kgm2.unwrap_or(file.motor.inertia_kgm2) * rho * rho
                })
                .sum();
            (motor_count, motor_inertia_kgm2) = (1, reflected_kgm2);
            first_ratio
        }
        (Some(_), _) | (_, Some(_)) if machines.is_some() => {
            return Err(parameter(
                "[transmission] gives gear_ratio or nv_rpm_per_mph, and [[motors]] gives each machine its own gear_ratio: give the machines' alone".to_owned(),
            ));
        }
        (Some(i), None) => i,
        (None, Some(nv)) => {
            if !(nv.is_finite() && nv > 0.0) {
                return Err(parameter(format!(
                    "[transmission] nv_rpm_per_mph = {nv} rpm/mph: must be a finite number above 0"
                )));
            }
            crate::units::gear_ratio_of_nv(nv, file.wheels.radius_m)
        }
        (Some(_), Some(_)) => {
            return Err(parameter("[transmission] gives gear_ratio and nv_rpm_per_mph: give one".to_owned()));
        }
        (None, None) => {
            return Err(parameter(
                "[transmission] needs gear_ratio, or nv_rpm_per_mph (motor rpm per mph, EPA's N/V ratio)"
                    .to_owned(),
            ));
        }
    };
    let equipment = equipment(file).map_err(parameter)?;
    let road_load = road_load(&file.road_load, mass_kg).map_err(parameter)?;
    let battery = file.battery.as_ref().map_or_else(BatteryParams::default, |b| BatteryParams {
        capacity_ah: b.capacity_ah,
        open_circuit_voltage_v: b.open_circuit_voltage_v,
        internal_resistance_ohm: b.internal_resistance_ohm,
        initial_soc_frac: pct_to_frac(b.initial_soc_pct),
    });
    let gains = |g: &GainsSection| PidGains { kp: g.kp, ki: g.ki, kd: g.kd };
    if let Some(alpha) = file.motor.copper_temp_coefficient_per_k
        && !(alpha.is_finite() && alpha >= 0.0)
    {
        return Err(parameter(format!(
            "[motor] copper_temp_coefficient_per_k = {alpha} 1/K: must be a finite number, 0 or above (copper: 0.00393)"
        )));
    }
    let params = VehicleParams {
        name: file.name.clone(),
        mass_kg,
        wheel_radius_m: file.wheels.radius_m,
        wheel_count: file.wheels.count,
        wheel_inertia_kgm2: file.wheels.inertia_kgm2,
        motor_count,
        motor_inertia_kgm2,
        transmission_inertia_kgm2: file.transmission.inertia_kgm2,
        gear_ratio,
        transmission_efficiency_frac: pct_to_frac(file.transmission.efficiency_pct),
        road_load,
        pedal_gains: file.driver.pedal.as_ref().map(gains),
        force_gains: file.driver.force.as_ref().map(gains),
        battery,
        copper_temp_coefficient_per_k: file.motor.copper_temp_coefficient_per_k,
        equipment,
    };
    let vehicle = Vehicle::new(params).map_err(|e| parameter(e.to_string()))?;
    Ok((vehicle, machines))
}

/// Read a vehicle file.
pub fn read_vehicle(path: &Path) -> Result<Vehicle, IoError> {
    read_vehicle_and_machines(path).map(|(vehicle, _)| vehicle)
}

/// Read a vehicle file and the machines it gives ([`parse_vehicle_and_machines`]).
///
/// # Errors
/// As [`read_vehicle`].
pub fn read_vehicle_and_machines(path: &Path) -> Result<(Vehicle, Option<DriveSpec>), IoError> {
    VehicleSpec::read(path)?.vehicle_and_machines()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use evld_sim::thesis_city_car;

    const BUNDLED: &str = include_str!("../../../../data/vehicles/thesis_city_car.toml");

    #[test]
    fn bundled_file_is_the_thesis_car() {
        let v = parse_vehicle(BUNDLED, Path::new("thesis_city_car.toml")).unwrap();
        let expected = Vehicle::new(thesis_city_car()).unwrap();
        let (a, b) = (v.params(), expected.params());
        assert_relative_eq!(a.mass_kg, b.mass_kg, max_relative = 1e-15);
        assert_relative_eq!(a.wheel_radius_m, b.wheel_radius_m, max_relative = 1e-15);
        assert_relative_eq!(v.rotating_mass_kg(), expected.rotating_mass_kg(), max_relative = 1e-12);
        assert_relative_eq!(v.tau_per_m(), expected.tau_per_m(), max_relative = 1e-12);
        assert_relative_eq!(a.road_load.c0_n, b.road_load.c0_n, max_relative = 1e-12);
        assert_relative_eq!(a.road_load.c2_n_per_mps2, b.road_load.c2_n_per_mps2, max_relative = 1e-12);
        assert_relative_eq!(a.transmission_efficiency_frac, 0.98, max_relative = 1e-15);
        // Both leave the gains to the default driver.
        assert_eq!((a.pedal_gains, a.force_gains), (None, None));
        assert_eq!((b.pedal_gains, b.force_gains), (None, None));
        assert_eq!(a.battery, b.battery);
    }

    #[test]
    fn gains_given_in_the_file_are_the_drivers() {
        let text = format!("{BUNDLED}\n[driver.pedal]\nkp = 5.0\nki = 4.0\nkd = 0.5\n");
        let v = parse_vehicle(&text, Path::new("car.toml")).unwrap();
        assert_eq!(v.params().pedal_gains, Some(PidGains { kp: 5.0, ki: 4.0, kd: 0.5 }));
        assert_eq!(v.params().force_gains, None);
        let text = format!("{BUNDLED}\n[driver.pedal]\nkp = 5.0\nki = 4.0\n");
        let e = parse_vehicle(&text, Path::new("car.toml")).unwrap_err().to_string();
        assert!(e.contains("missing field `kd`"), "{e}");
    }

    #[test]
    fn typo_is_an_error_not_ignored() {
        let text = BUNDLED.replace("gear_ratio", "gear_raito");
        let e = parse_vehicle(&text, Path::new("car.toml")).unwrap_err().to_string();
        assert!(e.starts_with("car.toml: line ") && e.contains("unknown field `gear_raito`"), "{e}");
    }

    #[test]
    fn out_of_range_and_wrong_type() {
        let text = BUNDLED.replace("vehicle_kg = 700.0", "vehicle_kg = -1000.0");
        let e = parse_vehicle(&text, Path::new("car.toml")).unwrap_err().to_string();
        assert!(e.contains("[mass] vehicle_kg = -1000 kg") && e.contains("above 0"), "{e}");
        let text = BUNDLED.replace("efficiency_pct = 98.0", "efficiency_pct = 120.0");
        let e = parse_vehicle(&text, Path::new("car.toml")).unwrap_err().to_string();
        assert!(e.contains("transmission_efficiency") && e.contains("(0, 1]"), "{e}");
        let text = BUNDLED.replace("gear_ratio = 8.67", "gear_ratio = \"eight\"");
        let e = parse_vehicle(&text, Path::new("car.toml")).unwrap_err().to_string();
        assert!(e.contains("gear_ratio") || e.contains("invalid type"), "{e}");
    }

    #[test]
    fn coast_down_coefficients_directly() {
        let start = BUNDLED.find("[road_load]").unwrap();
        let end = BUNDLED[start..].find("\n\n").map_or(BUNDLED.len(), |e| start + e);
        let text = format!(
            "{}[road_load]\nc0_n = 150.0\nc1_n_per_mps = 1.0\nc2_n_per_mps2 = 0.45\n{}",
            &BUNDLED[..start],
            &BUNDLED[end..]
        );
        let v = parse_vehicle(&text, Path::new("car.toml")).unwrap();
        assert_relative_eq!(v.road_load().c1_n_per_mps, 1.0);
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct TermsFile {
    /// The terms, as `--terms` writes them: a list, or one comma-separated string.
    terms: TermsList,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
enum TermsList {
    List(Vec<String>),
    One(String),
}

/// Read a custom loss model from a TOML file: `terms = ["1", "T^2", "w", "T^2*w^2"]` (or one
/// string `"1, T^2, w"`); returns the comma-separated list `--terms` takes.
pub fn read_terms_toml(path: &Path) -> Result<String, IoError> {
    let text = crate::input::read_input_text(path)?;
    let file: TermsFile = toml::from_str(&text).map_err(|e| IoError::Parameter {
        path: path.to_owned(),
        reason: e.message().trim_end().to_owned(),
    })?;
    Ok(match file.terms {
        TermsList::List(v) => v.join(", "),
        TermsList::One(s) => s,
    })
}

#[cfg(test)]
mod certification_tests {
    use super::*;

    const EXAMPLE: &str = include_str!("../../../../data/vehicles/epa_test_car_example.toml");

    /// A certification sheet's car: lb, N/V, negative-capable target coefficients and the
    /// equipment sections, each as its key says.
    #[test]
    fn a_certification_sheets_keys_read_in_si() {
        let v = parse_vehicle(EXAMPLE, Path::new("car.toml")).unwrap();
        let p = v.params();
        assert!((p.mass_kg - 4250.0 * 0.453_592_37).abs() < 1e-9);
        // 115 rpm/mph on a 0.334 m wheel: ω/v = 115·(π/30)/0.44704 rad/s per m/s.
        let tau = 115.0 * std::f64::consts::PI / 30.0 / 0.447_04;
        assert!((v.tau_per_m() - tau).abs() < 1e-9 * tau);
        let e = v.equipment();
        assert!((e.accessory_power_w - 300.0).abs() < 1e-12);
        assert!((e.charger_efficiency_frac - 0.88).abs() < 1e-12);
        assert!(e.regeneration.max_power_w.is_some_and(|p| (p - 80_000.0).abs() < 1e-9));
        assert!((e.usable_soc.width_frac() - 0.93).abs() < 1e-12);
        let negative = EXAMPLE.replace("b_lbf_per_mph = 0.047", "b_lbf_per_mph = -0.2");
        assert!(parse_vehicle(&negative, Path::new("car.toml")).unwrap().road_load().c1_n_per_mps < 0.0);
        let both = EXAMPLE.replace("test_weight_lb = 4250.0", "test_weight_lb = 4250.0\nvehicle_kg = 1900.0");
        let e = parse_vehicle(&both, Path::new("car.toml")).unwrap_err().to_string();
        assert!(e.contains("give one"), "{e}");
        let fade = EXAMPLE.replace("fade_full_speed_kmh = 13.0", "fade_full_speed_kmh = 2.0");
        let e = parse_vehicle(&fade, Path::new("car.toml")).unwrap_err().to_string();
        assert!(e.contains("[regeneration]") && e.contains("fade"), "{e}");
        let charger = EXAMPLE.replace("efficiency_pct = 88.0", "efficiency_pct = 188.0");
        let e = parse_vehicle(&charger, Path::new("car.toml")).unwrap_err().to_string();
        assert!(e.contains("[charger] efficiency_pct = 188"), "{e}");
    }
}
