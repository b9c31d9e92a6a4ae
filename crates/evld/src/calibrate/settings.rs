//! Every decision `calibrate` takes from its user, as one typed settings struct: the
//! defaults are the CLI's, each field is documented by the flag of the same name, and
//! [`CalibrateSettings::validate`] refuses what cannot be run before any file is read.

use crate::error::{Result, refuse};
use evld_fit::{Family, Quadrants, Shape, Solver};
use evld_io::{Duplicates, MapFormat, MapReadOptions};
use std::path::PathBuf;

/// The loss model to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ModelChoice {
    /// One of the shipped families (the thesis's by default).
    Family(Family),
    /// The terms of [`CalibrateSettings::terms`].
    Custom,
    /// Every family with one and two regions; the lowest cross-validated RMSE wins.
    Auto,
}

impl Default for ModelChoice {
    fn default() -> Self {
        Self::Family(Family::Thesis)
    }
}

impl ModelChoice {
    /// The name the CLI and the Python package give it (`thesis`, `thesis+fw`, `auto`, …).
    pub fn name(self) -> &'static str {
        match self {
            Self::Family(f) => f.name(),
            Self::Custom => "custom",
            Self::Auto => "auto",
        }
    }

    /// The choice of a name (see [`ModelChoice::name`]).
    pub fn from_name(name: &str) -> Result<Self> {
        let wanted = name.trim().to_ascii_lowercase();
        if let Some(f) = Family::ALL.into_iter().find(|f| f.name() == wanted) {
            return Ok(Self::Family(f));
        }
        match wanted.as_str() {
            "custom" => Ok(Self::Custom),
            "auto" => Ok(Self::Auto),
            _ => refuse!("model '{name}': one of {}, custom, auto", Family::ALL.map(Family::name).join(", ")),
        }
    }

    /// The family whose basis stands for it (custom and auto have none: the thesis's).
    pub fn family(self) -> Family {
        match self {
            Self::Family(f) => f,
            Self::Custom | Self::Auto => Family::Thesis,
        }
    }
}

/// One loss model for the whole map, or one per region.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RegionCount {
    /// One set of coefficients.
    One,
    /// Constant-torque and constant-power regions, split at the base speed.
    Two,
}

/// The point weighting of the least squares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Weights {
    /// Every point alike (absolute loss error in W).
    Uniform,
    /// 1/P_loss²: every point's relative loss error alike.
    Relative,
    /// (∂η/∂P_loss)²: every point's efficiency error alike, to first order (the default).
    #[default]
    Efficiency,
    /// By how long a simulated cycle dwells near each point.
    Cycle,
}

/// How a map file is read: the reader's options as the user gives them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReaderSettings {
    /// Worksheet of a workbook map (`--sheet`).
    pub sheet: Option<String>,
    /// Columns of a long map by header, "speed=…,torque=…,efficiency=…" (`--columns`).
    pub columns: Option<String>,
    /// Units of columns whose header gives none, "speed=rpm,torque=Nm" (`--units`).
    pub units: Option<String>,
    /// Repeated points with different efficiencies: an error, or their mean.
    pub duplicates: Duplicates,
    /// The map's layout when it is not to be detected (`--format wpd`).
    pub format: MapFormat,
}

impl ReaderSettings {
    /// The reader's options, the column and unit specifications parsed.
    pub fn options(&self) -> Result<MapReadOptions> {
        Ok(MapReadOptions {
            sheet: self.sheet.clone(),
            columns: match &self.columns {
                Some(spec) => MapReadOptions::parse_columns(spec).map_err(crate::Error::Invalid)?,
                None => Vec::new(),
            },
            units: match &self.units {
                Some(spec) => MapReadOptions::parse_units(spec).map_err(crate::Error::Invalid)?,
                None => Vec::new(),
            },
            duplicates: self.duplicates,
            format: self.format,
        })
    }
}

/// Every decision of a calibration. `Default` is `evld calibrate MAP` without options.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::struct_excessive_bools, reason = "each bool is one documented switch")]
pub struct CalibrateSettings {
    /// The torque envelope file; `None`: the map's own, else the paired file of a folder,
    /// else the upper hull of the map's points (with a warning).
    pub envelope: Option<PathBuf>,
    /// The envelope workbook's sheet; `None`: `mechanical behaviour`, else its only sheet.
    pub envelope_sheet: Option<String>,
    /// Points more than this many percent above the envelope at their speed are left out.
    pub envelope_tolerance_pct: f64,
    /// Fit the points above the envelope too.
    pub keep_off_envelope: bool,
    /// Speed step of the datasheets [rpm]; `None`: a round step near 1/24 of the top speed.
    pub grid_step_rpm: Option<f64>,
    /// Torque step of the datasheets [N·m]; `None`: a round step near 1/20 of the peak.
    pub grid_step_nm: Option<f64>,
    /// How the map file is read.
    pub reader: ReaderSettings,
    /// One or two regions; `None`: one, or with [`ModelChoice::Auto`] both as candidates.
    pub regions: Option<RegionCount>,
    /// With two regions: make the losses agree at the base speed; `None`: yes.
    pub continuity: Option<bool>,
    /// The region boundary [rpm]; `None`: P_max/T_max of the envelope.
    pub base_speed_rpm: Option<f64>,
    /// The point weighting.
    pub weights: Weights,
    /// Cycle of [`Weights::Cycle`] and of the report's cycle check; `None`: WLTC class 3b.
    pub cycle: Option<PathBuf>,
    /// Vehicle of [`Weights::Cycle`] and of the cycle check, used as it is; `None`: the
    /// bundled thesis car, its gear ratio lowered when the motor's top speed needs it.
    pub vehicle: Option<PathBuf>,
    /// The map's quadrants to fit; `None`: both (no warning when the map has one).
    pub quadrants: Option<Quadrants>,
    /// The iron-loss exponent i in K_I·ω^i.
    pub iron_exponent: f64,
    /// The loss-model family.
    pub model: ModelChoice,
    /// The terms of [`ModelChoice::Custom`] ("1, T^2, w, w^1.5"), or a .toml file's path.
    pub terms: Option<String>,
    /// Fit the iron exponent in [1, 2] (Brent's method).
    pub fit_iron_exponent: bool,
    /// Fit the region boundary in [0.5, 2]·ω_base (Brent's method, two regions).
    pub fit_base_speed: bool,
    /// The shape the fitted loss must have under the envelope.
    pub shape: Shape,
    /// The QP solver path.
    pub solver: Solver,
    /// Folds of [`ModelChoice::Auto`]'s cross-validation; `None`: 5.
    pub folds: Option<usize>,
    /// Build the report (and run its cycle check).
    pub report: bool,
    /// The winding temperature the map was measured at [°C], recorded in fit.json for
    /// `simulate --winding-temp-c`.
    pub map_winding_temp_c: Option<f64>,
    /// The efficiency maps' colour scale [%] (low, high); `None`: the data's range. Values
    /// beyond it take its end colours.
    pub efficiency_range_pct: Option<(f64, f64)>,
}

impl Default for CalibrateSettings {
    fn default() -> Self {
        Self {
            envelope: None,
            envelope_sheet: None,
            envelope_tolerance_pct: 2.0,
            keep_off_envelope: false,
            grid_step_rpm: None,
            grid_step_nm: None,
            reader: ReaderSettings::default(),
            regions: None,
            continuity: None,
            base_speed_rpm: None,
            weights: Weights::default(),
            cycle: None,
            vehicle: None,
            quadrants: None,
            iron_exponent: 1.0,
            model: ModelChoice::default(),
            terms: None,
            fit_iron_exponent: false,
            fit_base_speed: false,
            shape: Shape::Monotone,
            solver: Solver::Auto,
            folds: None,
            report: true,
            map_winding_temp_c: None,
            efficiency_range_pct: None,
        }
    }
}

/// Builder setters: `CalibrateSettings::default().model(ModelChoice::Auto).regions(RegionCount::Two)`.
macro_rules! setters {
    ($($(#[$doc:meta])* $name:ident: $ty:ty => $field:ident $(= $wrap:ident)?;)*) => {
        impl CalibrateSettings {
            $($(#[$doc])* #[must_use] pub fn $name(mut self, value: $ty) -> Self {
                self.$field = setters!(@wrap value $($wrap)?);
                self
            })*
        }
    };
    (@wrap $v:ident) => { $v };
    (@wrap $v:ident Some) => { Some($v) };
}

setters! {
    /// Sets [`CalibrateSettings::model`].
    model: ModelChoice => model;
    /// Sets [`CalibrateSettings::regions`].
    regions: RegionCount => regions = Some;
    /// Sets [`CalibrateSettings::envelope`].
    envelope: PathBuf => envelope = Some;
    /// Sets [`CalibrateSettings::envelope_sheet`].
    envelope_sheet: String => envelope_sheet = Some;
    /// Sets [`CalibrateSettings::weights`].
    weights: Weights => weights;
    /// Sets [`CalibrateSettings::quadrants`].
    quadrants: Quadrants => quadrants = Some;
    /// Sets [`CalibrateSettings::terms`] (and needs [`ModelChoice::Custom`]).
    terms: String => terms = Some;
    /// Sets [`CalibrateSettings::report`].
    report: bool => report;
    /// Sets [`CalibrateSettings::shape`].
    shape: Shape => shape;
    /// Sets [`CalibrateSettings::iron_exponent`].
    iron_exponent: f64 => iron_exponent;
    /// Sets [`CalibrateSettings::base_speed_rpm`].
    base_speed_rpm: f64 => base_speed_rpm = Some;
    /// Sets [`CalibrateSettings::continuity`].
    continuity: bool => continuity = Some;
    /// Sets [`CalibrateSettings::folds`].
    folds: usize => folds = Some;
}

impl CalibrateSettings {
    /// Refuse settings that cannot be run, each naming its flag, before any file is read.
    pub fn validate(&self) -> Result<()> {
        if self.envelope_sheet.is_some() && self.envelope.is_none() {
            refuse!(
                "--envelope-sheet names a sheet of the envelope workbook: give the workbook with --envelope"
            );
        }
        for (name, step) in [("--grid-step-rpm", self.grid_step_rpm), ("--grid-step-nm", self.grid_step_nm)] {
            if let Some(s) = step
                && !(s.is_finite() && s > 0.0)
            {
                refuse!("{name} {s}: must be a finite step above 0");
            }
        }
        if !(self.envelope_tolerance_pct.is_finite() && self.envelope_tolerance_pct >= 0.0) {
            refuse!(
                "--envelope-tolerance {}: must be a finite percentage, 0 or above",
                self.envelope_tolerance_pct
            );
        }
        if !(self.iron_exponent.is_finite() && self.iron_exponent > 0.0) {
            refuse!("--iron-exponent {}: must be a finite number above 0", self.iron_exponent);
        }
        if self.model == ModelChoice::Custom && self.terms.is_none() {
            refuse!("--model custom needs --terms, e.g. --terms \"1, T^2, w, w^3\"");
        }
        if self.fit_iron_exponent
            && !matches!(self.model, ModelChoice::Family(Family::Thesis | Family::ThesisFw))
        {
            refuse!("--fit-iron-exponent works with --model thesis or thesis+fw (the families with K_I·ω^i)");
        }
        if self.model == ModelChoice::Auto && (self.fit_iron_exponent || self.fit_base_speed) {
            refuse!("--model auto does not combine with --fit-iron-exponent or --fit-base-speed");
        }
        if self.fit_base_speed && self.regions != Some(RegionCount::Two) {
            refuse!("--fit-base-speed needs --regions 2");
        }
        if self.fit_iron_exponent && self.fit_base_speed {
            refuse!("--fit-iron-exponent and --fit-base-speed search one parameter at a time: give one");
        }
        if let Some(t) = self.map_winding_temp_c
            && !(t.is_finite() && t > -273.15)
        {
            refuse!("--map-winding-temp-c {t}: must be a finite temperature above −273.15 °C");
        }
        if let Some(k) = self.folds
            && k < 2
        {
            refuse!("--folds {k}: a cross-validation needs at least 2 folds");
        }
        if let Some(rpm) = self.base_speed_rpm
            && self.regions == Some(RegionCount::Two)
            && !(rpm.is_finite() && rpm > 0.0)
        {
            refuse!("--base-speed-rpm {rpm}: must be a finite speed above 0");
        }
        Ok(())
    }
}

/// The efficiency maps' colour scale from `LO:HI` [%] (`--efficiency-range 85:97`).
///
/// # Errors
/// When it is not two numbers with 0 ≤ LO < HI ≤ 100.
pub fn parse_efficiency_range(spec: &str) -> crate::Result<(f64, f64)> {
    let parts: Vec<Option<f64>> = spec.split(':').map(|x| x.trim().parse::<f64>().ok()).collect();
    match parts[..] {
        [Some(lo), Some(hi)]
            if lo.is_finite() && hi.is_finite() && (0.0..hi).contains(&lo) && hi <= 100.0 =>
        {
            Ok((lo, hi))
        }
        _ => Err(crate::Error::Invalid(format!(
            "`{spec}` is no efficiency range: give LO:HI in percent, 0 ≤ LO < HI ≤ 100 (e.g. 85:97)"
        ))),
    }
}
