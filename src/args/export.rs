//! `evld export`'s syntax.

use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// `evld export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// A fit.json written by `evld calibrate` (schema version 1 or later).
    pub fit: PathBuf,
    /// The output format.
    #[arg(long, value_enum)]
    pub to: ExportFormatArg,
    /// Where to write [default: beside FIT.json: motor_loss.m, motor_loss.py, lut/, motor_loss_lut.xlsx,
    /// motor_loss.mat, fastsim_mc.yaml, fastsim3_vehicle.yaml, model.json]; a folder for lut-csv.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Speed step of the lookup table's breakpoints [rpm].
    #[arg(long, default_value_t = 100.0)]
    pub grid_step_rpm: f64,
    /// Torque step of the lookup table's breakpoints [N·m].
    #[arg(long, default_value_t = 5.0)]
    pub grid_step_nm: f64,
    /// FASTSim: each power fraction's efficiency averaged where a car runs (use) or over the envelope.
    #[arg(long, value_enum, default_value = "use")]
    pub weighting: FastsimWeightingArg,
    /// FASTSim `use`: the car simulated [default: the thesis car, geared as calibrate's cycle check].
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// FASTSim `use`: the cycle simulated [default: the bundled WLTC class 3b].
    #[arg(long)]
    pub cycle: Option<PathBuf>,
    /// FASTSim 3: the battery-electric vehicle the machine goes in [default: FASTSim's Zoe, bundled].
    #[arg(long)]
    pub base_vehicle: Option<PathBuf>,
}

/// How the FASTSim curve is averaged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FastsimWeightingArg {
    /// Over the operating points of a simulated car on a cycle, driving and regenerating.
    Use,
    /// Over the envelope's speeds, each alike.
    Envelope,
}

/// Where the model goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ExportFormatArg {
    /// A MATLAB/GNU Octave function file `motor_loss(T_nm, w_radps)`.
    Matlab,
    /// A Python module with `motor_loss(T_nm, w_radps)` (floats or numpy arrays).
    Python,
    /// Simulink 2-D lookup table as CSV files (loss, efficiency, breakpoints, envelope).
    LutCsv,
    /// The same lookup table as one xlsx workbook.
    LutXlsx,
    /// A MAT-file (level 5): the MATLAB export's tables and the lookup table, for `load`.
    Mat,
    /// FASTSim 2's electric machine fields (mc_max_kw, mc_pwr_out_perc, mc_eff_map), YAML.
    Fastsim,
    /// A whole FASTSim 3 vehicle file with the fitted electric machine (`fastsim.Vehicle.from_file`).
    Fastsim3,
    /// The model alone: fit.json's `model` object.
    Json,
}
