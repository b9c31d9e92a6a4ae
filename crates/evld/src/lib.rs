//! evld's workflows as a library: what `evld calibrate`, `simulate`, `export`, `tune` and
//! `standin` do, with every decision the CLI takes, typed settings in, typed results, typed
//! errors and warnings as data out, nothing printed. The CLI and the Python package are thin
//! layers over it.
//!
//! ```no_run
//! use evld::calibrate::{CalibrateSettings, MapInput, ModelChoice};
//! let settings = CalibrateSettings::default().model(ModelChoice::Auto).report(false);
//! let done = evld::calibrate::calibrate(&MapInput::file("data/motors/s3m3_standin.xlsx"), &settings)?;
//! for w in done.run.warnings.iter().chain(&done.warnings) {
//!     eprintln!("{w}");
//! }
//! println!("{:?}", done.fit.regions[0].coefficients);
//! # Ok::<(), evld::Error>(())
//! ```
#![forbid(unsafe_code)]

pub mod bundled;
pub mod calibrate;
pub mod certify;
mod error;
pub mod export;
pub mod fit_file;
pub mod gearing;
pub mod machines;
pub mod reference_drive;
pub mod scale;
pub mod simulate;
pub mod standin;
pub mod sweep;
pub mod text;
pub mod tune;
mod warning;

pub use error::{Context, Error, Result};
pub use warning::{Warning, WarningKind};

/// The fitting crate (SEM loss maps, loss models, the constrained least squares).
pub use evld_fit as fit;
/// The input/output crate (readers, writers, exports).
pub use evld_io as io;
/// The report crate (HTML, PNG, SVG).
pub use evld_report as report;
/// The simulation crate (vehicle, driver, powertrain, battery).
pub use evld_sim as sim;
