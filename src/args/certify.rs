//! `evld certify`'s arguments.

use clap::Args;
use std::path::PathBuf;

/// `evld certify`.
#[derive(Debug, Args)]
pub struct CertifyArgs {
    /// EPA's test car list (`22-tstcar.csv` as published); without it, one car: --vehicle.
    pub list: Option<PathBuf>,
    /// One car's vehicle file (with its [accessories], [charger], [regeneration], battery).
    #[arg(long, conflicts_with = "list")]
    pub vehicle: Option<PathBuf>,
    /// One car's motor: the generic motor (FASTSim's Bolt EV curve) at this rated power [kW].
    #[arg(long, conflicts_with_all = ["list", "losses"])]
    pub rated_power_kw: Option<f64>,
    /// One car's motor: a fit.json (with --motor / --envelope as `simulate` takes them).
    #[arg(long, conflicts_with = "list")]
    pub losses: Option<PathBuf>,
    /// One car's motor map (with --losses).
    #[arg(long, conflicts_with = "list")]
    pub motor: Option<PathBuf>,
    /// One car's torque envelope.
    #[arg(long, conflicts_with = "list")]
    pub envelope: Option<PathBuf>,
    /// Fit the unknowns every car shares (accessory load, wall-to-battery efficiency, a
    /// motor-loss scale) to the list, and cross-validate, leaving one car out.
    #[arg(long, requires = "list")]
    pub calibrate: bool,
    /// Run the list with a calibration saved by --save-calibration (default: the bundled).
    #[arg(long, requires = "list", conflicts_with = "calibrate")]
    pub calibration: Option<PathBuf>,
    /// Save the calibration the list ran with.
    #[arg(long, requires = "list")]
    pub save_calibration: Option<PathBuf>,
    /// Predict each car listed in several configurations from its first (its own motor-loss
    /// scale): certify.csv's variant_of and variant_error_pct.
    #[arg(long, requires = "list")]
    pub variants: bool,
    /// Skip the list's HTML/PNG report page.
    #[arg(long)]
    pub no_report: bool,
    /// Output folder [default: reports/certify].
    #[arg(long, default_value = "reports/certify")]
    pub out: PathBuf,
}
