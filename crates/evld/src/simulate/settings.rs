//! Every decision `simulate` takes from its user. `Default` is `evld simulate` without
//! options: EV Model 1, the bundled car, stand-in motor and WLTC class 3b, the thesis's losses.

use crate::error::{Result, refuse};
use evld_sim::{DriveCycle, DriverModel, FeedForward, LossModel};
use std::path::PathBuf;

/// Where the motor's losses come from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Losses {
    /// The motor map's own when a motor is given, else the thesis's 300, 0.35, 1.5, 0.
    #[default]
    Default,
    /// The motor map's own losses, interpolated along its speed lines.
    Map,
    /// The thesis family with these coefficients.
    Coefficients(LossModel),
    /// A calibration's fit.json file.
    FitFile(PathBuf),
    /// A calibration's fit.json, already read (e.g. a [`crate::calibrate::Calibrated`]'s,
    /// parsed once), with a name for messages.
    Fitted {
        /// The fit.json.
        file: Box<crate::fit_file::FitFile>,
        /// What to call it in messages ("the calibration").
        name: String,
    },
}

impl Losses {
    /// The CLI's `--losses` value: a fit.json file, `map`, or `P_BASE,K_T,K_I,K_W`.
    pub fn parse(spec: &str) -> Result<Self> {
        let spec = spec.trim();
        if spec == "map" {
            return Ok(Self::Map);
        }
        if spec.to_ascii_lowercase().ends_with(".json") || std::path::Path::new(spec).is_file() {
            return Ok(Self::FitFile(PathBuf::from(spec)));
        }
        Ok(Self::Coefficients(loss_model(spec)?))
    }
}

/// The thesis family from `P_BASE,K_T,K_I,K_W`.
pub fn loss_model(spec: &str) -> Result<LossModel> {
    let Ok(values) = spec.split(',').map(|x| x.trim().parse::<f64>()).collect::<Result<Vec<f64>, _>>() else {
        refuse!("--losses {spec}: give a fit.json file, `map`, or four numbers P_BASE,K_T,K_I,K_W");
    };
    let [p_base_w, k_t, k_i, k_w] = values[..] else {
        refuse!("--losses {spec}: four numbers P_BASE,K_T,K_I,K_W (or a fit.json file, or `map`)");
    };
    for (name, v) in [("P_BASE", p_base_w), ("K_T", k_t), ("K_I", k_i), ("K_W", k_w)] {
        if !(v.is_finite() && v >= 0.0) {
            refuse!("--losses {name} = {v}: must be a finite number, 0 or above");
        }
    }
    Ok(LossModel { p_base_w, k_t, k_i, k_w, iron_exponent: 1.0 })
}

/// What a fit.json fitted on one quadrant's points does in the other.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MissingQuadrant {
    /// Mirror the measured quadrant (loss at −T = loss at T), with a warning.
    #[default]
    Mirror,
    /// Refuse the model.
    Error,
}

/// Where the driver's PID gains come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Gains {
    /// The vehicle file's, else evld's default driver for the car and motor.
    #[default]
    Vehicle,
    /// Tuned on the cycle by Nelder–Mead first.
    Tune,
}

/// What a run that misses its cycle's trace does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TraceMissPolicy {
    /// A warning naming the tolerances broken.
    #[default]
    Warn,
    /// An error: nothing is written.
    Error,
    /// Nothing (the figures are still in summary.json).
    Ignore,
}

/// The gear ratio of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GearRatio {
    /// The one that lets the motor's top speed cover the cycle's with a 5 % margin (the
    /// vehicle's own when it does).
    Auto,
    /// This ratio, in place of the vehicle file's.
    Given(f64),
}

impl GearRatio {
    /// The CLI's `--gear-ratio` value: `auto` or a number above 0.
    pub fn parse(spec: &str) -> Result<Self> {
        let spec = spec.trim();
        if spec.eq_ignore_ascii_case("auto") {
            return Ok(Self::Auto);
        }
        match spec.parse::<f64>() {
            Ok(r) if r.is_finite() && r > 0.0 => Ok(Self::Given(r)),
            _ => refuse!("--gear-ratio {spec}: `auto` or a finite ratio above 0"),
        }
    }
}

/// Where the energy with the map's own losses comes from, besides the loss model's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EfficiencySource {
    /// The loss model only.
    #[default]
    Model,
    /// Also the motor map's own efficiencies, interpolated.
    Map,
}

/// Every decision of a simulation.
#[derive(Debug, Clone)]
#[allow(clippy::struct_excessive_bools, reason = "each bool is one documented switch")]
pub struct SimulateSettings {
    /// EV Model 1 (pedal) or 2 (force).
    pub model: DriverModel,
    /// The cycle file; `None`: WLTC class 3b (bundled).
    pub cycle: Option<PathBuf>,
    /// A cycle in memory, in place of [`SimulateSettings::cycle`].
    pub given_cycle: Option<DriveCycle>,
    /// The vehicle file; `None`: the thesis city car (bundled).
    pub vehicle: Option<PathBuf>,
    /// A vehicle in memory, in place of [`SimulateSettings::vehicle`].
    pub given_vehicle: Option<evld_io::VehicleSpec>,
    /// The motor map; `None`: the bundled stand-in.
    pub motor: Option<PathBuf>,
    /// The torque envelope, overriding the motor file's.
    pub envelope: Option<PathBuf>,
    /// The losses.
    pub losses: Losses,
    /// A one-quadrant fit's other quadrant.
    pub on_missing_quadrant: MissingQuadrant,
    /// Run a fit.json with a motor map or envelope it does not belong to (by the map's hash
    /// and the envelope fit.json records), with a warning, instead of refusing.
    pub mix_motor: bool,
    /// Reproduce the printed thesis program.
    pub thesis: bool,
    /// The driver's feed-forward.
    pub feed_forward: FeedForward,
    /// The driver's gains.
    pub gains: Gains,
    /// A run that misses its trace.
    pub on_trace_miss: TraceMissPolicy,
    /// The energy with the map's own losses too.
    pub efficiency_from: EfficiencySource,
    /// The gear ratio; `None`: the vehicle's.
    pub gear_ratio: Option<GearRatio>,
    /// The winding temperature [°C]: the fit's copper terms scaled from its map's.
    pub winding_temp_c: Option<f64>,
    /// Build the report.
    pub report: bool,
    /// Refuse a run that found something physically impossible (a battery that cannot
    /// deliver the power asked, one run empty, a car that did not move) instead of warning.
    pub strict: bool,
}

impl Default for SimulateSettings {
    fn default() -> Self {
        Self {
            model: DriverModel::default(),
            cycle: None,
            given_cycle: None,
            vehicle: None,
            given_vehicle: None,
            motor: None,
            envelope: None,
            losses: Losses::default(),
            on_missing_quadrant: MissingQuadrant::default(),
            mix_motor: false,
            thesis: false,
            feed_forward: FeedForward::default(),
            gains: Gains::default(),
            on_trace_miss: TraceMissPolicy::default(),
            efficiency_from: EfficiencySource::default(),
            gear_ratio: None,
            winding_temp_c: None,
            report: true,
            strict: false,
        }
    }
}

impl SimulateSettings {
    /// The simulation's own settings (driver, mode, feed-forward).
    pub fn sim(&self) -> evld_sim::SimSettings {
        evld_sim::SimSettings {
            driver: self.model,
            mode: if self.thesis { evld_sim::Mode::Thesis } else { evld_sim::Mode::Physics },
            feed_forward: self.feed_forward,
        }
    }
}
