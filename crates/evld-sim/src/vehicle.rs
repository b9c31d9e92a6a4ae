//! Vehicle parameters, road load and the derived quantities of the longitudinal model.

use crate::equipment::Equipment;
use crate::error::SimError;
use crate::pid::PidGains;
use crate::settings::DriverModel;
use serde::{Deserialize, Serialize};

/// Coast-down road-load coefficients: F_res(v) = C_0 + C_1·v + C_2·v² [N].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RoadLoad {
    /// Constant term C_0 [N].
    pub c0_n: f64,
    /// Linear term C_1 [N/(m/s)].
    pub c1_n_per_mps: f64,
    /// Quadratic term C_2 [N/(m/s)²].
    pub c2_n_per_mps2: f64,
}

impl RoadLoad {
    /// Road load from the thesis's physical description: rolling coefficient
    /// f(v) = f_0 + f_2·v² and aerodynamic drag ½·ρ·C_x·A_f·v².
    ///
    /// C_0 = f_0·m·g, C_1 = 0, C_2 = f_2·m·g + ½·ρ·C_x·A_f.
    pub fn from_physics(p: &RoadLoadPhysics, mass_kg: f64) -> Self {
        let weight_n = mass_kg * p.gravity_mps2;
        Self {
            c0_n: p.rolling_f0 * weight_n,
            c1_n_per_mps: 0.0,
            c2_n_per_mps2: p.rolling_f2_s2pm2 * weight_n
                + 0.5 * p.air_density_kgpm3 * p.drag_coefficient * p.frontal_area_m2,
        }
    }

    /// The lowest road load over speeds 0 to `max_speed_mps`, and the speed where it is
    /// ([N], [m/s]): at an end, or at the parabola's vertex −C_1/(2·C_2) when that lies
    /// inside.
    pub fn lowest_over(&self, max_speed_mps: f64) -> (f64, f64) {
        let mut candidates = vec![0.0, max_speed_mps.max(0.0)];
        if self.c2_n_per_mps2 > 0.0 {
            let vertex = -self.c1_n_per_mps / (2.0 * self.c2_n_per_mps2);
            if vertex > 0.0 && vertex < max_speed_mps {
                candidates.push(vertex);
            }
        }
        candidates
            .into_iter()
            .map(|v| (self.force_n(v), v))
            .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a })
    }

    /// Resistance force at speed `speed_mps` [N].
    #[inline]
    pub fn force_n(&self, speed_mps: f64) -> f64 {
        self.c0_n + (self.c1_n_per_mps + self.c2_n_per_mps2 * speed_mps) * speed_mps
    }
}

/// The thesis's physical road-load description (its Table 3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RoadLoadPhysics {
    /// Speed-independent rolling coefficient f_0 [-].
    pub rolling_f0: f64,
    /// Quadratic rolling coefficient f_2 [s²/m²].
    pub rolling_f2_s2pm2: f64,
    /// Aerodynamic drag coefficient C_x [-].
    pub drag_coefficient: f64,
    /// Frontal area A_f [m²].
    pub frontal_area_m2: f64,
    /// Air density ρ [kg/m³].
    pub air_density_kgpm3: f64,
    /// Gravitational acceleration g [m/s²].
    pub gravity_mps2: f64,
}

/// Battery pack parameters for the state-of-charge model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BatteryParams {
    /// Capacity [A·h].
    pub capacity_ah: f64,
    /// Open-circuit voltage, taken constant over the cycle [V].
    pub open_circuit_voltage_v: f64,
    /// Internal resistance [Ω].
    pub internal_resistance_ohm: f64,
    /// State of charge at the start of the cycle [fraction, 0–1].
    pub initial_soc_frac: f64,
}

impl BatteryParams {
    /// Energy the pack holds between 100 % and 0 % state of charge at its open-circuit voltage [J].
    pub fn capacity_j(&self) -> f64 {
        self.capacity_ah * crate::units::C_PER_AH * self.open_circuit_voltage_v
    }
}

impl Default for BatteryParams {
    /// A plausible pack for the thesis's 1000 kg city car (not given in the thesis):
    /// 350 V, 50 A·h (17.5 kWh), 0.1 Ω, starting at 90 %.
    fn default() -> Self {
        Self {
            capacity_ah: 50.0,
            open_circuit_voltage_v: 350.0,
            internal_resistance_ohm: 0.1,
            initial_soc_frac: 0.9,
        }
    }
}

/// Raw vehicle parameters, as read from a vehicle file; [`Vehicle::new`] validates them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleParams {
    /// Vehicle name, for reports.
    pub name: String,
    /// Total translating mass, vehicle plus payload [kg].
    pub mass_kg: f64,
    /// Dynamic wheel radius [m].
    pub wheel_radius_m: f64,
    /// Number of wheels [-].
    pub wheel_count: u32,
    /// Inertia of one wheel [kg·m²].
    pub wheel_inertia_kgm2: f64,
    /// Number of traction motors [-].
    pub motor_count: u32,
    /// Inertia of one motor rotor [kg·m²].
    pub motor_inertia_kgm2: f64,
    /// Inertia of the transmission, at the wheel side [kg·m²].
    pub transmission_inertia_kgm2: f64,
    /// Overall gear ratio motor:wheel [-].
    pub gear_ratio: f64,
    /// Transmission efficiency [fraction, 0–1].
    pub transmission_efficiency_frac: f64,
    /// Road-load coefficients.
    pub road_load: RoadLoad,
    /// PID gains of EV Model 1 (command in % of full torque); `None`: evld's default driver
    /// for the car and motor ([`crate::driver_gains`]).
    pub pedal_gains: Option<PidGains>,
    /// PID gains of EV Model 2 (command in N); `None`: the default driver.
    pub force_gains: Option<PidGains>,
    /// Battery pack.
    pub battery: BatteryParams,
    /// The winding's resistance temperature coefficient α [1/K] for `--winding-temp-c`;
    /// `None`: copper's 0.00393.
    #[serde(default)]
    pub copper_temp_coefficient_per_k: Option<f64>,
    /// Accessories, regeneration limits, the charger and the usable state of charge.
    #[serde(default)]
    pub equipment: Equipment,
}

/// A validated vehicle with its derived quantities.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Vehicle {
    params: VehicleParams,
    rotating_mass_kg: f64,
    tau_per_m: f64,
}

fn positive(name: &'static str, value: f64, unit: &'static str) -> Result<(), SimError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SimError::BadParameter { name, value, unit, rule: "must be a finite number above 0" })
    }
}

fn finite(name: &'static str, value: f64, unit: &'static str) -> Result<(), SimError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SimError::BadParameter { name, value, unit, rule: "must be a finite number" })
    }
}

fn non_negative(name: &'static str, value: f64, unit: &'static str) -> Result<(), SimError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SimError::BadParameter { name, value, unit, rule: "must be a finite number, 0 or above" })
    }
}

/// The heaviest vehicle evld takes [kg]: a thousand tonnes (1e300 kg is a typing error).
pub const MAX_MASS_KG: f64 = 1e6;

impl Vehicle {
    /// Validate the parameters and derive the equivalent mass and the speed ratio.
    ///
    /// m_rot = (n_w·J_w + n_m·(J_m·i² + J_t)) / r², τ = i / r.
    pub fn new(params: VehicleParams) -> Result<Self, SimError> {
        positive("mass_kg", params.mass_kg, "kg")?;
        positive("wheel_radius_m", params.wheel_radius_m, "m")?;
        non_negative("wheel_inertia_kgm2", params.wheel_inertia_kgm2, "kg·m²")?;
        non_negative("motor_inertia_kgm2", params.motor_inertia_kgm2, "kg·m²")?;
        non_negative("transmission_inertia_kgm2", params.transmission_inertia_kgm2, "kg·m²")?;
        positive("gear_ratio", params.gear_ratio, "-")?;
        let eta = params.transmission_efficiency_frac;
        if !(eta.is_finite() && eta > 0.0 && eta <= 1.0) {
            return Err(SimError::BadParameter {
                name: "transmission_efficiency",
                value: eta,
                unit: "(fraction)",
                rule: "must lie in (0, 1]",
            });
        }
        if params.mass_kg > MAX_MASS_KG {
            return Err(SimError::BadParameter {
                name: "mass_kg",
                value: params.mass_kg,
                unit: "kg",
                rule: "must be at most 1e6 kg (a thousand tonnes: no road vehicle is heavier)",
            });
        }
        for (name, count, rule) in [
            (
                "wheels.count",
                params.wheel_count,
                "must be at least 1 (the wheels carry the car and their inertia is booked)",
            ),
            ("motor_count", params.motor_count, "must be at least 1"),
        ] {
            if count == 0 {
                return Err(SimError::BadParameter { name, value: 0.0, unit: "-", rule });
            }
        }
        non_negative("c0_n", params.road_load.c0_n, "N")?;
        // C_1 and C_2 may be negative (certification targets are fitted curves): the road
        // load must stay at or above 0 over a cycle's speeds, checked against each cycle
        // ([`RoadLoad::lowest_over`]).
        finite("c1_n_per_mps", params.road_load.c1_n_per_mps, "N/(m/s)")?;
        finite("c2_n_per_mps2", params.road_load.c2_n_per_mps2, "N/(m/s)²")?;
        for (name, gains) in [("pedal", &params.pedal_gains), ("force", &params.force_gains)] {
            if let Some(gains) = gains {
                gains.validate(name)?;
            }
        }
        let b = &params.battery;
        positive("battery.capacity_ah", b.capacity_ah, "A·h")?;
        positive("battery.open_circuit_voltage_v", b.open_circuit_voltage_v, "V")?;
        non_negative("battery.internal_resistance_ohm", b.internal_resistance_ohm, "Ω")?;
        if !(b.initial_soc_frac.is_finite() && (0.0..=1.0).contains(&b.initial_soc_frac)) {
            return Err(SimError::BadParameter {
                name: "battery.initial_soc",
                value: b.initial_soc_frac,
                unit: "(fraction)",
                rule: "must lie in [0, 1]",
            });
        }
        params.equipment.validate()?;
        let r = params.wheel_radius_m;
        let i = params.gear_ratio;
        let rotating_inertia_kgm2 = f64::from(params.wheel_count) * params.wheel_inertia_kgm2
            + f64::from(params.motor_count)
                * (params.motor_inertia_kgm2 * i * i + params.transmission_inertia_kgm2);
        Ok(Self { rotating_mass_kg: rotating_inertia_kgm2 / (r * r), tau_per_m: i / r, params })
    }

    /// The same vehicle with other PID gains for `driver`.
    pub fn with_gains(&self, driver: DriverModel, gains: PidGains) -> Result<Self, SimError> {
        let mut params = self.params.clone();
        match driver {
            DriverModel::Pedal => params.pedal_gains = Some(gains),
            DriverModel::Force => params.force_gains = Some(gains),
        }
        Self::new(params)
    }

    /// The validated parameters.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// Translating mass m [kg].
    pub fn mass_kg(&self) -> f64 {
        self.params.mass_kg
    }

    /// Equivalent mass of the rotating parts m_rot [kg].
    pub fn rotating_mass_kg(&self) -> f64 {
        self.rotating_mass_kg
    }

    /// Equivalent mass m_tot = m + m_rot [kg].
    pub fn equivalent_mass_kg(&self) -> f64 {
        self.params.mass_kg + self.rotating_mass_kg
    }

    /// Speed ratio τ = i_gear / r_wheel: shaft speed per vehicle speed, and wheel force per
    /// shaft torque [1/m].
    pub fn tau_per_m(&self) -> f64 {
        self.tau_per_m
    }

    /// Transmission efficiency η_trans [fraction].
    pub fn transmission_efficiency_frac(&self) -> f64 {
        self.params.transmission_efficiency_frac
    }

    /// Road-load coefficients.
    pub fn road_load(&self) -> &RoadLoad {
        &self.params.road_load
    }

    /// Battery parameters.
    pub fn battery(&self) -> &BatteryParams {
        &self.params.battery
    }

    /// Accessories, regeneration limits, the charger and the usable state of charge.
    pub fn equipment(&self) -> &Equipment {
        &self.params.equipment
    }
}

/// The thesis's city car (Table 3 and `veh_variables`), with the default battery and the
/// default driver (the thesis's gains on this car with the stand-in motor).
///
/// This is also the content of `data/vehicles/thesis_city_car.toml`; a test keeps them equal.
pub fn thesis_city_car() -> VehicleParams {
    let mass_kg = 700.0 + 300.0;
    let rolling_f2_s2pm2 = 6.5e-6;
    let physics = RoadLoadPhysics {
        rolling_f0: 0.018 - rolling_f2_s2pm2 * crate::units::kmh_to_mps(80.0).powi(2),
        rolling_f2_s2pm2,
        drag_coefficient: 0.41,
        frontal_area_m2: 1.7,
        air_density_kgpm3: 1.184,
        gravity_mps2: 9.81,
    };
    VehicleParams {
        name: "thesis city car".to_owned(),
        mass_kg,
        wheel_radius_m: 6.5 * 0.0254 + 0.165 * 0.7,
        wheel_count: 4,
        wheel_inertia_kgm2: 0.707,
        motor_count: 1,
        motor_inertia_kgm2: 0.0033,
        transmission_inertia_kgm2: 0.015,
        gear_ratio: 8.67,
        transmission_efficiency_frac: 0.98,
        road_load: RoadLoad::from_physics(&physics, mass_kg),
        // The default driver: on this car with the stand-in motor, the thesis's gains.
        pedal_gains: None,
        force_gains: None,
        battery: BatteryParams::default(),
        copper_temp_coefficient_per_k: None,
        equipment: Equipment::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn thesis_car_derived_quantities() {
        let v = Vehicle::new(thesis_city_car()).unwrap();
        assert_relative_eq!(v.params().wheel_radius_m, 0.2806, max_relative = 1e-12);
        assert_relative_eq!(v.tau_per_m(), 30.898_075_552_387_74, max_relative = 1e-12);
        // (4·0.707 + 0.0033·8.67² + 0.015) / 0.2806²
        let m_rot = (4.0 * 0.707 + 0.0033 * 8.67 * 8.67 + 0.015) / (0.2806 * 0.2806);
        assert_relative_eq!(v.rotating_mass_kg(), m_rot, max_relative = 1e-12);
        let f0 = 0.018 - 6.5e-6 * (80.0_f64 / 3.6).powi(2);
        assert_relative_eq!(v.road_load().c0_n, f0 * 1000.0 * 9.81, max_relative = 1e-12);
        let c2 = 6.5e-6 * 1000.0 * 9.81 + 0.5 * 1.184 * 0.41 * 1.7;
        assert_relative_eq!(v.road_load().c2_n_per_mps2, c2, max_relative = 1e-12);
    }

    #[test]
    fn rejects_non_positive_mass_and_bad_transmission_efficiency() {
        let mut p = thesis_city_car();
        p.mass_kg = 0.0;
        let e = Vehicle::new(p).unwrap_err();
        assert!(e.to_string().contains("mass_kg"), "{e}");
        let mut p = thesis_city_car();
        p.transmission_efficiency_frac = 1.2;
        let e = Vehicle::new(p).unwrap_err();
        assert!(e.to_string().contains("(0, 1]"), "{e}");
    }
}
