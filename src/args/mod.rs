//! Command-line syntax (clap derive): the only module with clap types. `settings` converts
//! the parsed arguments into the library's settings; nothing past it sees clap.

mod certify;
mod export;
mod simulate;

pub use certify::CertifyArgs;
pub use export::{ExportArgs, ExportFormatArg, FastsimWeightingArg};
pub use simulate::{EfficiencySourceArg, FeedForwardArg, GainsArg, ModelArg, SimulateArgs, TraceMissArg};

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// The command line, parsed (clap exits with its usage message on a syntax error).
pub fn parse() -> Cli {
    Cli::parse()
}

/// Electric-vehicle longitudinal dynamics and motor loss-model calibration.
#[derive(Debug, Parser)]
#[command(name = "evld", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// Largest input, in MB (10^6 bytes): a text file's size, or what a workbook's parts
    /// inflate to, checked before it is read (a guard against zip bombs) [default: 1000].
    #[arg(long, global = true)]
    pub max_input_mb: Option<u64>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate EV Model 1 or 2 over a driving cycle and print the thesis's Table 5.
    Simulate(SimulateArgs),
    /// Fit the loss model P_base + K_T·T² + K_I·ω^i + K_W·ω³ to a motor efficiency map.
    Calibrate(CalibrateArgs),
    /// Tune the PID gains of EV Model 1 or 2 on a cycle (Nelder–Mead).
    Tune(TuneArgs),
    /// Regenerate the bundled stand-in motor map (data/motors/s3m3_standin*).
    Standin(StandinArgs),
    /// List the files bundled into evld (the default car, cycles and stand-in map, named
    /// `bundled:…` wherever a file is read), or write them out for editing.
    Bundled(BundledArgs),
    /// Write a fitted model (fit.json) for MATLAB/Octave, Python, Simulink, FASTSim or JSON.
    Export(ExportArgs),
    /// Scale a fitted motor (fit.json) to another torque, speed or power, keeping its
    /// efficiency at corresponding points.
    Scale(ScaleArgs),
    /// Sweep design variables (gear ratio, mass, the motor's torque and speed factors) over
    /// a cycle, every point a simulation, in parallel.
    Sweep(SweepArgs),
    /// EPA's procedure for battery-electric cars (SAE J1634, approximated): one car's UDDS and
    /// Highway consumption, MPGe, label values and range, or a whole EPA test car list held
    /// to its results.
    Certify(CertifyArgs),
}

/// `evld tune`.
#[derive(Debug, Args)]
pub struct TuneArgs {
    /// EV model: 1 (pedal) or 2 (force).
    #[arg(long, value_enum, default_value = "1")]
    pub model: ModelArg,
    /// Driving cycle [default: bundled WLTC class 3b].
    #[arg(long)]
    pub cycle: Option<PathBuf>,
    /// Vehicle file; its gains are the starting point [default: bundled thesis city car].
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Motor map whose envelope is used [default: bundled stand-in].
    #[arg(long)]
    pub motor: Option<PathBuf>,
    /// Torque envelope, overriding the motor file's.
    #[arg(long)]
    pub envelope: Option<PathBuf>,
    /// Weight of the command-oscillation penalty in the objective.
    #[arg(long, default_value_t = 1.0)]
    pub oscillation_weight: f64,
    /// Tune the printed thesis program's behaviour instead of evld's physics mode.
    #[arg(long)]
    pub thesis: bool,
    /// Where to write the tuned gains as a vehicle-file fragment [default: reports/tune/driver_<pedal|force>.toml].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// One loss model or one per region.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RegionsArg {
    /// One set of coefficients for the whole map.
    #[value(name = "1")]
    One,
    /// Constant-torque and constant-power regions, split at the base speed.
    #[value(name = "2")]
    Two,
}

/// Repeated map points with different efficiencies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DuplicatesArg {
    /// An error naming both rows (exact repeats are merged either way).
    Error,
    /// Average the repeats' efficiencies.
    Mean,
}

/// A map file's layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MapFormatArg {
    /// Detected: long, grid, or a WebPlotDigitizer export.
    Auto,
    /// WebPlotDigitizer "Export All Data" CSV: a row of dataset names (the levels), a row of
    /// X,Y pairs, a column pair per contour.
    Wpd,
}

/// Point weighting of the least squares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WeightsArg {
    /// Every point alike (absolute loss error in W).
    Uniform,
    /// 1/P_loss²: every point's relative loss error alike.
    Relative,
    /// (∂η/∂P_loss)²: every point's efficiency error alike (to first order).
    Efficiency,
    /// By how long a simulated cycle dwells near each point.
    Cycle,
}

/// What simulate does with a model fitted on one quadrant's points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MissingQuadrantArg {
    /// Mirror the measured quadrant into the other, with a note.
    Mirror,
    /// Refuse the model.
    Error,
}

/// What the fitted loss must be under the envelope, in the quadrants it will be used in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ShapeArg {
    /// Nothing beyond the coefficients' sign bounds.
    None,
    /// Loss ≥ 0.
    Nonnegative,
    /// Loss ≥ 0 and non-decreasing in |T| and in speed.
    Monotone,
}

/// How the calibration QP is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    /// Least-squares candidates checked against the KKT conditions; clarabel when none
    /// certifies itself (when a bound or inequality decides the answer).
    Auto,
    /// Always clarabel, polished on its active set.
    Clarabel,
}

/// Loss-model family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelFamilyArg {
    /// P_base + K_T·T² + K_I·ω^i + K_W·ω³ (the thesis).
    Thesis,
    /// P_base + K_T·T² + K_I·ω + K_E·ω^1.5.
    Auckland,
    /// P_base + K_T·T² + K_2·ω² + K_TW·(T·ω)² + K_W·ω³.
    Polito,
    /// The thesis plus K_FW·(T·ω)² (field-weakening copper loss).
    #[value(name = "thesis+fw")]
    ThesisFw,
    /// The full cubic in T/T_max and ω/ω_max, free signs, loss ≥ 0 imposed.
    Poly3,
    /// The terms given with --terms.
    Custom,
    /// Every family with one and two regions; the lowest cross-validated RMSE wins.
    Auto,
}

/// Map quadrants to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum QuadrantsArg {
    /// Motoring and generating.
    Both,
    /// Motoring (T > 0) only.
    Motoring,
    /// Generating (T < 0) only.
    Generating,
}

/// `evld calibrate`.
#[derive(Debug, Args)]
#[allow(clippy::struct_excessive_bools, reason = "each bool is one command-line flag")]
pub struct CalibrateArgs {
    /// Motor maps: thesis workbooks (.xlsx/.ods), CSV long or CSV grid, or folders of them
    /// (several are calibrated in parallel, with a summary) [default: bundled stand-in].
    pub maps: Vec<PathBuf>,
    /// Torque envelope (CSV speed_rpm,max_torque_nm or a workbook) [default: the map's own, else its upper hull].
    #[arg(long)]
    pub envelope: Option<PathBuf>,
    /// Sheet of the --envelope workbook [default: `mechanical behaviour`, else its only sheet].
    #[arg(long)]
    pub envelope_sheet: Option<String>,
    /// Map points more than this many percent above the envelope at their speed are left out
    /// of the fit (filler cells of a grid).
    #[arg(long, default_value_t = 2.0)]
    pub envelope_tolerance: f64,
    /// Speed step of the datasheets (efficiency_map.xlsx, loss_map.xlsx) [rpm] [default: a
    /// round step near 1/24 of the top speed].
    #[arg(long)]
    pub grid_step_rpm: Option<f64>,
    /// Torque step of the datasheets [N·m] [default: a round step near 1/20 of the peak].
    #[arg(long)]
    pub grid_step_nm: Option<f64>,
    /// The efficiency maps' colour scale, LO:HI [%] (e.g. 85:97) [default: the data's range].
    #[arg(long, value_name = "LO:HI", value_parser = evld::calibrate::parse_efficiency_range)]
    pub efficiency_range: Option<(f64, f64)>,
    /// Fit the points above the envelope too.
    #[arg(long)]
    pub keep_off_envelope: bool,
    /// Worksheet of a workbook map [default: the thesis layout's `map`, else the only sheet].
    #[arg(long)]
    pub sheet: Option<String>,
    /// Columns of a long map by their header as written, for files with many columns:
    /// "speed=SO_N_HM [1/min],torque=M_HMmess [Nm],efficiency=Eff_Motor_PA [%]".
    #[arg(long)]
    pub columns: Option<String>,
    /// Units of columns or grid axes whose header gives none: "speed=rpm,torque=Nm,efficiency=%".
    #[arg(long)]
    pub units: Option<String>,
    /// Repeated (speed, torque) points with different efficiencies: an error, or their mean.
    #[arg(long, value_enum, default_value = "error")]
    pub duplicates: DuplicatesArg,
    /// The map's layout [default: detected]: `wpd` for WebPlotDigitizer's "Export All Data"
    /// CSV of iso-efficiency contours (give its axis units with --units speed=…,torque=…).
    #[arg(long, value_enum, default_value = "auto")]
    pub format: MapFormatArg,
    /// One loss model, or one per region (constant torque / constant power) [default: 1; with
    /// --model auto: both are candidates unless given].
    #[arg(long, value_enum)]
    pub regions: Option<RegionsArg>,
    /// With --regions 2: make both regions' losses agree at the base speed (the default).
    #[arg(long, overrides_with = "no_continuity")]
    pub continuity: bool,
    /// With --regions 2: fit the regions independently.
    #[arg(long, overrides_with = "continuity")]
    pub no_continuity: bool,
    /// Region boundary [rpm] [default: P_max/T_max of the envelope].
    #[arg(long)]
    pub base_speed_rpm: Option<f64>,
    /// Point weighting (efficiency: each point's efficiency error alike, to first order;
    /// the default, chosen from the public maps' table in the README).
    #[arg(long, value_enum, default_value = "efficiency")]
    pub weights: WeightsArg,
    /// Cycle of --weights cycle and of the report's cycle check [default: bundled WLTC class 3b].
    #[arg(long)]
    pub cycle: Option<PathBuf>,
    /// Vehicle of --weights cycle and of the report's cycle check, used as it is [default: the
    /// bundled thesis city car, its gear ratio lowered for the check when the motor's top speed
    /// needs it].
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Which quadrants of the map to fit [default: both].
    #[arg(long, value_enum)]
    pub quadrants: Option<QuadrantsArg>,
    /// Iron-loss speed exponent i in K_I·ω^i.
    #[arg(long, default_value_t = 1.0)]
    pub iron_exponent: f64,
    /// Loss-model family.
    #[arg(long, value_enum, default_value = "thesis")]
    pub model: ModelFamilyArg,
    /// Terms of --model custom, e.g. "1, T^2, w, w^1.5, T^2*w^2" (a leading ~ frees a sign),
    /// or a .toml file with `terms = ["1", "T^2", ...]`.
    #[arg(long)]
    pub terms: Option<String>,
    /// Fit the iron exponent i in [1, 2] (Brent's method around the convex fit).
    #[arg(long)]
    pub fit_iron_exponent: bool,
    /// Fit the region boundary (with --regions 2) in [0.5, 2]·ω_base (Brent's method).
    #[arg(long)]
    pub fit_base_speed: bool,
    /// Shape the fitted loss must have on a grid under the envelope (checked on one 4× finer).
    #[arg(long, value_enum, default_value = "monotone")]
    pub shape: ShapeArg,
    /// QP solver path.
    #[arg(long, value_enum, default_value = "auto")]
    pub solver: SolverArg,
    /// Folds of the cross-validation of --model auto (at least 2) [default: 5].
    #[arg(long)]
    pub folds: Option<usize>,
    /// Output folder [default: reports/<map file stem>/; with several maps, the parent of
    /// one folder per map, default reports/].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Skip the HTML/PNG report.
    #[arg(long)]
    pub no_report: bool,
    /// The winding temperature the map was measured at [°C] (recorded in fit.json; `simulate
    /// --winding-temp-c` scales the copper loss from it).
    #[arg(long)]
    pub map_winding_temp_c: Option<f64>,
}

/// `evld scale`.
#[derive(Debug, Args)]
pub struct ScaleArgs {
    /// A fit.json written by `evld calibrate`.
    pub fit: PathBuf,
    /// Torque factor s_T: every torque × s_T.
    #[arg(long)]
    pub torque_factor: Option<f64>,
    /// Speed factor s_ω: every speed × s_ω.
    #[arg(long)]
    pub speed_factor: Option<f64>,
    /// The scaled envelope's peak torque [N·m] (sets the torque factor).
    #[arg(long)]
    pub peak_torque_nm: Option<f64>,
    /// The scaled envelope's top speed [rpm] (sets the speed factor).
    #[arg(long)]
    pub top_speed_rpm: Option<f64>,
    /// The scaled envelope's peak power [kW] (sets the factor not given; alone, the torque's;
    /// with both a torque and a top speed, it moves the base speed).
    #[arg(long)]
    pub peak_power_kw: Option<f64>,
    /// The scaled motor's base speed [rpm]: the constant-torque/constant-power corner moves
    /// there (the speed axis warped piecewise linearly, the model refitted on the source map's
    /// warped points, its two regions split there).
    #[arg(long)]
    pub base_speed_rpm: Option<f64>,
    /// Output folder [default: beside FIT.json, scaled_t<s_T>_w<s_ω>/].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Skip the HTML/PNG report.
    #[arg(long)]
    pub no_report: bool,
}

/// `evld sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Gear ratios START:STOP:STEP (or one value).
    #[arg(long)]
    pub gear_ratio: Option<String>,
    /// Vehicle masses without payload [kg], START:STOP:STEP (the road load follows).
    #[arg(long)]
    pub mass_kg: Option<String>,
    /// Torque factors of the fitted motor (--losses FIT.json), START:STOP:STEP.
    #[arg(long)]
    pub torque_factor: Option<String>,
    /// Speed factors of the fitted motor, START:STOP:STEP.
    #[arg(long)]
    pub speed_factor: Option<String>,
    /// EV model: 1 (pedal) or 2 (force).
    #[arg(long, value_enum, default_value = "1")]
    pub model: ModelArg,
    /// Driving cycle [default: bundled WLTC class 3b].
    #[arg(long)]
    pub cycle: Option<PathBuf>,
    /// Vehicle file [default: bundled thesis city car].
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Motor map [default: the fit's envelope with --losses FIT.json, else the stand-in].
    #[arg(long)]
    pub motor: Option<PathBuf>,
    /// Torque envelope, overriding the motor file's.
    #[arg(long)]
    pub envelope: Option<PathBuf>,
    /// Motor losses as `simulate --losses`: FIT.json, `map`, or P_BASE,K_T,K_I,K_W.
    #[arg(long, allow_hyphen_values = true)]
    pub losses: Option<String>,
    /// The driver's feed-forward.
    #[arg(long, value_enum, default_value = "road-load")]
    pub feed_forward: FeedForwardArg,
    /// Output folder for sweep.csv and the report.
    #[arg(long, default_value = "reports/sweep")]
    pub out: PathBuf,
    /// Skip the HTML/PNG report.
    #[arg(long)]
    pub no_report: bool,
}

/// `evld bundled`.
#[derive(Debug, Args)]
pub struct BundledArgs {
    /// Write every bundled file under this folder, by its path under the repository's data/.
    #[arg(long, value_name = "DIR")]
    pub extract: Option<PathBuf>,
}

/// `evld standin`.
#[derive(Debug, Args)]
pub struct StandinArgs {
    /// Output folder.
    #[arg(long, default_value = "data/motors")]
    pub out: PathBuf,
}
