//! `evld simulate`'s syntax.

use super::MissingQuadrantArg;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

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

/// The driver's feed-forward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FeedForwardArg {
    /// C_0 + C_1·v + C_2·v² at the current speed (the thesis).
    RoadLoad,
    /// The road load plus m_tot·(v_ref,k+1 − v_ref,k)/Δt (not in the thesis).
    RoadLoadInertia,
}

/// Where motor losses come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EfficiencySourceArg {
    /// The loss model (--losses).
    Model,
    /// The motor map's own efficiencies, interpolated along its speed lines.
    Map,
}

/// `evld simulate`.
#[derive(Debug, Clone, Args)]
#[allow(clippy::struct_excessive_bools, reason = "each bool is one command-line flag")]
pub struct SimulateArgs {
    /// EV model: 1 (pedal) or 2 (force).
    #[arg(long, value_enum, default_value = "1")]
    pub model: ModelArg,
    /// Driving cycle (CSV time_s,speed_kmh|speed_mps|speed_mph, or a workbook), or `all` for
    /// every bundled cycle [default: bundled WLTC class 3b].
    #[arg(long)]
    pub cycle: Option<PathBuf>,
    /// Motor losses from the loss model (`model`, default) or interpolated in the motor map
    /// itself (`map`); with --cycle all both are shown.
    #[arg(long, value_enum, default_value = "model")]
    pub efficiency_from: EfficiencySourceArg,
    /// Vehicle files (TOML); several run every motor in each [default: bundled thesis city car].
    #[arg(long, num_args = 1..)]
    pub vehicle: Vec<PathBuf>,
    /// Motor maps; its `mechanical behaviour` sheet gives the envelope; several, or folders
    /// (envelopes paired as calibrate's), run in parallel with a summary [default: bundled
    /// stand-in].
    #[arg(long, num_args = 1..)]
    pub motor: Vec<PathBuf>,
    /// Torque envelope (CSV speed_rpm,max_torque_nm, or a workbook's `mechanical behaviour` sheet).
    #[arg(long)]
    pub envelope: Option<PathBuf>,
    /// Motor losses: a calibration's fit.json (any family, one or two regions), `map` (the
    /// motor map's own, interpolated), or P_BASE,K_T,K_I,K_W (W, W/(N·m)², W/(rad/s), W/(rad/s)³)
    /// [default: the --motor map's own; without --motor the thesis's 300,0.35,1.5,0]. With
    /// several motors, one fit.json per motor (matched by the map it was fitted to).
    #[arg(long, num_args = 1.., value_name = "FIT.json|map|P_BASE,K_T,K_I,K_W")]
    pub losses: Vec<String>,
    /// A fit.json fitted on one quadrant's points: mirror it into the other (the generating
    /// loss at −T is the motoring loss at T, ADVISOR's convention), or refuse.
    #[arg(long, value_enum, default_value = "mirror")]
    pub on_missing_quadrant: MissingQuadrantArg,
    /// Run a fit.json with a --motor or --envelope it was not fitted to (or, for a scaled
    /// motor, not scaled to), with a warning: by default that pair is refused.
    #[arg(long)]
    pub mix_motor: bool,
    /// Reproduce the printed thesis program exactly (see the README's table of differences).
    #[arg(long)]
    pub thesis: bool,
    /// The driver's feed-forward: the road load (the thesis), or the road load plus the
    /// inertial force of the reference's next acceleration (tracks within 1 km/h).
    #[arg(long, value_enum, default_value = "road-load")]
    pub feed_forward: FeedForwardArg,
    /// The driver's PID gains: the vehicle file's, else evld's default driver for the car
    /// and motor (`vehicle`), or tuned on the cycle first (`tune`, as `evld tune`).
    #[arg(long, value_enum, default_value = "vehicle")]
    pub gains: GainsArg,
    /// What a run that misses the cycle's trace does: warn (default), error (exit 2, no
    /// outputs) or ignore.
    #[arg(long, value_enum, default_value = "warn")]
    pub on_trace_miss: TraceMissArg,
    /// Gear ratio in place of the vehicle file's, or `auto`: the motor's top speed covers the
    /// cycle's with a 5 % margin (the vehicle's own ratio when it already does).
    #[arg(long, value_name = "auto|RATIO")]
    pub gear_ratio: Option<String>,
    /// Winding temperature [°C]: every copper (T²) term × the winding resistance ratio from
    /// the temperature the fit's map was measured at (`calibrate --map-winding-temp-c`).
    #[arg(long, allow_hyphen_values = true)]
    pub winding_temp_c: Option<f64>,
    /// Refuse a run that finds something physically impossible (a battery that cannot deliver
    /// the power asked, one run empty, a car that did not move) instead of warning: exit 2.
    #[arg(long)]
    pub strict: bool,
    /// Output folder for trace.csv, summary.json and the report.
    #[arg(long, default_value = "reports/simulate")]
    pub out: PathBuf,
    /// Skip the HTML/PNG report.
    #[arg(long)]
    pub no_report: bool,
}

/// Where the driver's gains come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GainsArg {
    /// The vehicle file's `[driver.*]`, else evld's default driver for the car and motor.
    Vehicle,
    /// Tuned on the cycle by Nelder–Mead first (as `evld tune`).
    Tune,
}

/// What a run that misses its trace does: a warning naming the tolerances broken, an error
/// (exit 2, nothing written), or nothing (the figures are still in summary.json).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[allow(missing_docs, reason = "the enum's comment says each")]
pub enum TraceMissArg {
    Warn,
    Error,
    Ignore,
}
