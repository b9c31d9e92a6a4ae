//! Command-line syntax (clap derive). Only syntax here: values are validated into the
//! libraries' settings by each command.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Electric-vehicle longitudinal dynamics and motor loss-model calibration.
#[derive(Debug, Parser)]
#[command(name = "evld", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate EV Model 1 or 2 over a driving cycle and print the thesis's Table 5.
    Simulate(SimulateArgs),
    /// Regenerate the bundled stand-in motor map (data/motors/s3m3_standin*).
    Standin(StandinArgs),
}

/// Which of the thesis's EV models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelArg {
    /// EV Model 1: the PID output is a pedal in % of the full torque.
    #[value(name = "1")]
    One,
    /// EV Model 2: the PID output is the tractive force.
    #[value(name = "2")]
    Two,
}

/// `evld simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// EV model: 1 (pedal) or 2 (force).
    #[arg(long, value_enum, default_value = "1")]
    pub model: ModelArg,
    /// Driving cycle (CSV time_s,speed_kmh|speed_mps|speed_mph, or a workbook) [default: bundled WLTC class 3b].
    #[arg(long)]
    pub cycle: Option<PathBuf>,
    /// Vehicle file (TOML) [default: bundled thesis city car].
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Motor map; its `mechanical behaviour` sheet gives the envelope [default: bundled stand-in].
    #[arg(long)]
    pub motor: Option<PathBuf>,
    /// Torque envelope (CSV speed_rpm,max_torque_nm, or a workbook's `mechanical behaviour` sheet).
    #[arg(long)]
    pub envelope: Option<PathBuf>,
    /// Loss model coefficients P_base [W], K_T [W/(N·m)²], K_I [W/(rad/s)], K_W [W/(rad/s)³].
    #[arg(long, value_delimiter = ',', num_args = 4, value_names = ["P_BASE", "K_T", "K_I", "K_W"], default_values = ["300", "0.35", "1.5", "0"])]
    pub losses: Vec<f64>,
    /// Reproduce the printed thesis program exactly (see the README's table of differences).
    #[arg(long)]
    pub thesis: bool,
    /// Output folder for trace.csv and summary.json.
    #[arg(long, default_value = "reports/simulate")]
    pub out: PathBuf,
}

/// `evld standin`.
#[derive(Debug, Args)]
pub struct StandinArgs {
    /// Output folder.
    #[arg(long, default_value = "data/motors")]
    pub out: PathBuf,
}
