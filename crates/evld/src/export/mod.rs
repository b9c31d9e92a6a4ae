//! `evld export FIT.json --to FORMAT`: the fitted model where engineers use it next —
//! MATLAB/Octave, Python, a Simulink 2-D lookup table (CSV or xlsx), a MAT-file, FASTSim's
//! motor efficiency map or vehicle, or the model alone as JSON. Every output names the source
//! map's SHA-256, evld's version and the fit ([`ExportHeader`]).

use crate::error::{Context, Error, Result, refuse};
mod code;
mod fastsim;
mod fastsim3;
mod header;
mod lut;
mod mat;

pub use code::{matlab, python};
pub use fastsim::{FASTSIM_POWER_FRACTIONS, FastsimAveraging, FastsimMotor, fastsim, fastsim_by_use};
pub use fastsim3::fastsim3_vehicle;
pub use header::ExportHeader;
use header::number;
pub use lut::{LookupTable, LutGrid, lut_csv_files, lut_xlsx};
pub use mat::mat;

use crate::fit_file::{FitFile, read_fit_file};
use evld_io::OutputSet;
use evld_io::units::rpm_to_radps;
use std::path::{Path, PathBuf};

/// How the FASTSim curve is averaged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FastsimWeighting {
    /// Over the operating points of a simulated car on a cycle, driving and regenerating.
    #[default]
    Use,
    /// Over the envelope's speeds, each alike.
    Envelope,
}

/// Where the model goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// A MATLAB/GNU Octave function file `motor_loss(T_nm, w_radps)`.
    Matlab,
    /// A Python module with `motor_loss(T_nm, w_radps)` (floats or numpy arrays).
    Python,
    /// Simulink 2-D lookup table as CSV files (loss, efficiency, breakpoints, envelope).
    LutCsv,
    /// The same lookup table as one xlsx workbook.
    LutXlsx,
    /// A MAT-file (level 5) with the MATLAB export's tables and the lookup table.
    Mat,
    /// FASTSim 2's electric machine fields (mc_max_kw, mc_pwr_out_perc, mc_eff_map), YAML.
    Fastsim,
    /// A whole FASTSim 3 vehicle file (a base battery-electric vehicle, FASTSim's 2022 Renault
    /// Zoe by default) with the fitted electric machine.
    Fastsim3,
    /// The model alone: fit.json's `model` object.
    Json,
}

impl ExportFormat {
    /// The file (or folder) written beside fit.json when no output is given.
    pub fn default_name(self) -> &'static str {
        match self {
            Self::Matlab => "motor_loss.m",
            Self::Python => "motor_loss.py",
            Self::LutCsv => "lut",
            Self::LutXlsx => "motor_loss_lut.xlsx",
            Self::Mat => "motor_loss.mat",
            Self::Fastsim => "fastsim_mc.yaml",
            Self::Fastsim3 => "fastsim3_vehicle.yaml",
            Self::Json => "model.json",
        }
    }
}

/// Every decision of an export.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSettings {
    /// The fit.json written by `calibrate` (schema version 1 or later).
    pub fit: PathBuf,
    /// The output format.
    pub to: ExportFormat,
    /// Where to write; `None`: beside fit.json under [`ExportFormat::default_name`].
    pub out: Option<PathBuf>,
    /// Speed step of the lookup table's breakpoints [rpm].
    pub grid_step_rpm: f64,
    /// Torque step of the lookup table's breakpoints [N·m].
    pub grid_step_nm: f64,
    /// FASTSim: how its curve is averaged.
    pub weighting: FastsimWeighting,
    /// FASTSim `use`: the car simulated; `None`: the bundled thesis car, geared for the motor.
    pub vehicle: Option<PathBuf>,
    /// FASTSim `use`: the cycle simulated; `None`: WLTC class 3b.
    pub cycle: Option<PathBuf>,
    /// FASTSim 3: the vehicle file the machine goes in; `None`: FASTSim's 2022 Renault Zoe
    /// ([`crate::bundled::FASTSIM3_BASE_VEHICLE`]).
    pub base_vehicle: Option<PathBuf>,
}

impl ExportSettings {
    /// An export of `fit` to `to` with the CLI's defaults.
    pub fn new(fit: impl Into<PathBuf>, to: ExportFormat) -> Self {
        Self {
            fit: fit.into(),
            to,
            out: None,
            grid_step_rpm: 100.0,
            grid_step_nm: 5.0,
            weighting: FastsimWeighting::Use,
            vehicle: None,
            cycle: None,
            base_vehicle: None,
        }
    }
}

/// The export's files (nothing is written until the set is committed).
pub fn export(args: &ExportSettings) -> Result<OutputSet<'static>> {
    let fit = read_fit_file(&args.fit).context("reading the fitted model")?;
    export_fit(&fit, args)
}

/// [`export`] of a fit.json already read (`args.fit` names it in messages and headers).
pub fn export_fit(fit: &FitFile, args: &ExportSettings) -> Result<OutputSet<'static>> {
    let losses = fit.model.losses(args.fit.display().to_string()).context("the fitted model")?;
    let header = ExportHeader::of(fit);
    let beside = |name: &str| args.fit.parent().unwrap_or_else(|| Path::new(".")).join(name);
    let out = args.out.clone().unwrap_or_else(|| beside(args.to.default_name()));
    let mut set = OutputSet::new();
    set.protect(&args.fit);
    for input in [&args.cycle, &args.vehicle].into_iter().flatten() {
        set.protect(input);
    }
    match args.to {
        ExportFormat::Matlab => {
            if out.file_stem().is_some_and(|s| s != "motor_loss") {
                refuse!(
                    "{}: a MATLAB function file must be named after its function: motor_loss.m",
                    out.display()
                );
            }
            set.add(&out, matlab(&fit.model, &header).into_bytes());
        }
        ExportFormat::Python => set.add(&out, python(&fit.model, &header).into_bytes()),
        ExportFormat::LutCsv | ExportFormat::LutXlsx | ExportFormat::Mat => {
            let grid = LutGrid {
                speed_step_radps: rpm_to_radps(args.grid_step_rpm),
                torque_step_nm: args.grid_step_nm,
            };
            let table = LookupTable::new(&fit.model, &losses, grid)
                .map_err(|why| Error::Invalid(format!("{}: the lookup table: {why}", args.fit.display())))?;
            if args.to == ExportFormat::LutCsv {
                for (name, text) in lut_csv_files(&table, &header) {
                    set.add(out.join(name), text.into_bytes());
                }
            } else if args.to == ExportFormat::Mat {
                set.add(&out, mat(&fit.model, &table, &header));
            } else {
                set.add(&out, lut_xlsx(&table, &header, &out)?);
            }
        }
        ExportFormat::Fastsim | ExportFormat::Fastsim3 => {
            let motor = match args.weighting {
                FastsimWeighting::Envelope => fastsim(&fit.model, &losses),
                FastsimWeighting::Use => {
                    let (operating, run) = operating_points(args, &fit.model, &losses)?;
                    fastsim_by_use(&fit.model, &losses, &operating, run)
                }
            }
            .map_err(|why| Error::Invalid(format!("{}: {why}", args.fit.display())))?;
            if args.to == ExportFormat::Fastsim {
                set.add(&out, motor.yaml(&header).into_bytes());
            } else {
                let base_path = crate::bundled::or_bundled(
                    args.base_vehicle.as_deref(),
                    crate::bundled::FASTSIM3_BASE_VEHICLE,
                );
                set.protect(&base_path);
                let base =
                    evld_io::read_input_text(&base_path).context("reading the FASTSim 3 base vehicle")?;
                let vehicle = fastsim3_vehicle(&base, &base_path.display().to_string(), &motor, &header)
                    .map_err(Error::Invalid)?;
                set.add(&out, vehicle.into_bytes());
            }
        }
        ExportFormat::Json => {
            let mut bytes = serde_json::to_vec_pretty(&serde_json::to_value(&fit.model)?)?;
            bytes.push(b'\n');
            set.add(&out, bytes);
        }
    }
    Ok(set)
}

/// One sample of a run: torque [N·m], shaft speed [rad/s], time weight [s].
type OperatingPoint = (f64, f64, f64);

/// The samples (torque [N·m], speed [rad/s], time weight [s]) of EV Model 1 driving the car
/// of `--vehicle` (default: the thesis car, geared for this motor) over `--cycle` (default
/// WLTC 3b) with the fitted motor, and what was run.
fn operating_points(
    args: &ExportSettings,
    model: &evld_fit::FitModel,
    losses: &evld_fit::FittedLosses,
) -> Result<(Vec<OperatingPoint>, String)> {
    let envelope = model.motor_envelope().context("the fitted model's envelope")?;
    let purpose = "the FASTSim curve's weights";
    let drive = crate::reference_drive::ReferenceDrive::resolve(
        args.cycle.as_deref(),
        args.vehicle.as_deref(),
        &envelope,
        purpose,
    )?;
    let note = drive.gear_note.as_ref().map(|why| format!(" ({why})")).unwrap_or_default();
    let motor = evld_sim::Motor {
        envelope,
        losses: evld_sim::MotorLosses::Function(std::sync::Arc::new(losses.clone())),
    };
    let trace = drive.simulate(
        &motor,
        &evld_sim::SimSettings::default(),
        &format!("{purpose} (--weighting envelope needs none)"),
    )?;
    let points = trace
        .records()
        .iter()
        .zip(trace.step_durations_s())
        .map(|(r, dt)| (r.torque_nm, r.shaft_speed_radps, dt))
        .collect();
    let run = format!("{} on {}, EV Model 1{note}", drive.vehicle.params().name, drive.cycle_name());
    Ok((points, run))
}
