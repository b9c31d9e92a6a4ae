//! A fit.json and the motor it is used with: the file read once, what it says of itself
//! (family, regions, standing, caveats, scaling), and whether a `--motor` map or `--envelope`
//! belongs to it.

use super::settings::{Losses, SimulateSettings};
use crate::error::{Context, Result, refuse};
use crate::fit_file::{FitFile, parse_fit_file, parse_fit_json};
use crate::warning::{Warning, WarningKind};
use evld_io::read_motor_map;
use evld_sim::MotorEnvelope;
use std::path::{Path, PathBuf};

/// What a fit.json says of itself: its family, regions, standing and caveats.
#[derive(Debug, Clone, PartialEq)]
pub struct FitStanding {
    /// The family (`thesis`, `poly3`, …).
    pub family: String,
    /// One or two regions.
    pub regions: usize,
    /// The standing calibrate gave it (from its caveats where fit.json predates `standing`).
    pub standing: evld_fit::Standing,
    /// Its caveats' kinds, as fit.json names them.
    pub caveats: Vec<String>,
    /// A scaled motor's factors (s_T, s_ω) from the measured map.
    pub scaled: Option<(f64, f64)>,
}

impl FitStanding {
    /// One line: `poor (6 caveats: poor_fit, …), thesis, 1 region`.
    pub fn line(&self) -> String {
        let mut kinds: Vec<(&str, usize)> = Vec::new();
        for kind in &self.caveats {
            match kinds.iter_mut().find(|(k, _)| k == kind) {
                Some((_, n)) => *n += 1,
                None => kinds.push((kind, 1)),
            }
        }
        let named: Vec<String> =
            kinds.iter().map(|(k, n)| if *n == 1 { (*k).to_owned() } else { format!("{k} ×{n}") }).collect();
        let caveats = match self.caveats.len() {
            0 => "no caveats".to_owned(),
            n => format!("{n} caveat{}: {}", if n == 1 { "" } else { "s" }, named.join(", ")),
        };
        format!(
            "{} ({caveats}); {}, {} region{}",
            self.standing.name(),
            self.family,
            self.regions,
            if self.regions == 1 { "" } else { "s" }
        )
    }
}

/// The fit's standing from fit.json (`standing`, else its caveats' kinds), with a warning
/// when it is poor: a run's consumption is no better than the model's fit.
pub(super) fn standing_of(file: &FitFile, name: &Path, warnings: &mut Vec<Warning>) -> FitStanding {
    let from_kinds = || {
        evld_fit::Standing::of(file.caveat_kinds.iter().filter_map(|k| {
            serde_json::from_value::<evld_fit::CaveatKind>(serde_json::Value::String(k.clone())).ok()
        }))
    };
    let standing =
        file.standing.as_deref().and_then(evld_fit::Standing::from_name).unwrap_or_else(from_kinds);
    let fit = FitStanding {
        family: file.model.family.clone(),
        regions: file.model.regions.len(),
        standing,
        caveats: file.caveat_kinds.clone(),
        scaled: file.scaled.as_ref().map(crate::fit_file::ScaledFrom::map_factors),
    };
    if standing == evld_fit::Standing::Poor {
        warnings.push(Warning::new(
            WarningKind::Caveat,
            format!(
                "{}: calibrate's verdict on this fit is {}: the run's losses are no better than the fit; see its report's caveats",
                name.display(),
                fit.line()
            ),
        ));
    }
    fit
}

/// Whether `motor_path` and `envelope` are the motor `file` (read from `name`) was fitted to
/// (or, scaled, scaled to): the map by the SHA-256 of its bytes against fit.json's, the
/// envelope by its points against fit.json's `model.envelope` (`map_match`: the `--motor`
/// map's, when one was given). A pair that is not is refused,
/// or with `mix_motor` used with a warning.
pub(super) fn belongs(
    args: &SimulateSettings,
    file: &FitFile,
    name: &Path,
    motor_path: &Path,
    map_match: Option<&MapMatch>,
    envelope: &MotorEnvelope,
    warnings: &mut Vec<Warning>,
) -> Result<()> {
    let mut mismatches = Vec::new();
    if let Some(MapMatch { belongs: false, sha256: sha }) = map_match {
        let own = file.motor_map(name);
        let theirs = match (&file.scaled, own) {
            (Some(_), _) if *sha == file.input_sha256 => format!(
                "{} is the measured map the scaled motor {} was scaled from, not the scaled motor's",
                motor_path.display(),
                file.motor_name()
            ),
            (_, Some(m)) => format!(
                "{} is not the map {} belongs to ({}, SHA-256 {}…)",
                motor_path.display(),
                name.display(),
                m.path.display(),
                &m.sha256.get(..12).unwrap_or(&m.sha256)
            ),
            (_, None) => {
                format!("{} has no map of its motor {}", name.display(), file.motor_name())
            }
        };
        mismatches.push(theirs);
    }
    if let Ok(recorded) = file.model.motor_envelope()
        && !same_envelope(&recorded, envelope)
    {
        mismatches.push(format!(
            "the envelope given ({:.1} N·m peak, {:.0} rpm top) is not the one {} records for its motor ({:.1} N·m, {:.0} rpm)",
            envelope.peak_torque_nm(),
            evld_io::units::radps_to_rpm(envelope.max_speed_radps()),
            name.display(),
            recorded.peak_torque_nm(),
            evld_io::units::radps_to_rpm(recorded.max_speed_radps())
        ));
    }
    if mismatches.is_empty() {
        return Ok(());
    }
    let own = match file.motor_map(name) {
        Some(m) if file.scaled.is_some() => {
            format!(
                "its own map and envelope are beside it ({} and {})",
                m.path.display(),
                crate::scale::SCALED_ENVELOPE_FILE
            )
        }
        _ => "omit --motor and --envelope to run the motor it records".to_owned(),
    };
    let text = format!("--losses {}: {}", name.display(), mismatches.join("; "));
    if !args.mix_motor {
        refuse!(
            "{text}: the losses of one motor with another's map or envelope are no motor; {own}, or give --mix-motor to run the pair anyway"
        );
    }
    warnings.push(Warning::new(
        WarningKind::Fallback,
        format!("{text}: run anyway (--mix-motor): the losses of one motor with another's map or envelope describe no real motor"),
    ));
    Ok(())
}

/// Whether a `--motor` map is the one a fit.json records for its motor, and its bytes'
/// SHA-256 (the file is hashed once, and read for its points only when the bytes differ).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct MapMatch {
    /// The same map: by the SHA-256 of its bytes, else of its points as read.
    pub belongs: bool,
    /// The SHA-256 of its bytes.
    pub sha256: String,
}

/// Whether the map at `motor_path` is the one the fit `file` (read from `name`) records for
/// its motor: by the SHA-256 of its bytes, else of its points as read.
pub(super) fn map_match(file: &FitFile, name: &Path, motor_path: &Path) -> Result<MapMatch> {
    let sha256 = evld_io::sha256_hex(motor_path).context("reading the motor map")?;
    let Some(own) = file.motor_map(name) else { return Ok(MapMatch { belongs: false, sha256 }) };
    if sha256 == own.sha256 {
        return Ok(MapMatch { belongs: true, sha256 });
    }
    // The same points in another file (the xlsx's table as CSV) are the same motor.
    let belongs = match own.points_sha256 {
        Some(points) => {
            let map = read_motor_map(motor_path).context("reading the motor map")?;
            evld_io::map_points_sha256(&map.map) == points
        }
        None => false,
    };
    Ok(MapMatch { belongs, sha256 })
}

/// Two envelopes are the same motor's: the same speeds and torques within 1e-9 relative.
fn same_envelope(a: &MotorEnvelope, b: &MotorEnvelope) -> bool {
    let close = |x: &[f64], y: &[f64]| {
        x.len() == y.len()
            && x.iter().zip(y).all(|(p, q)| (p - q).abs() <= 1e-9 * p.abs().max(q.abs()).max(1.0))
    };
    close(a.shaft_speed_radps(), b.shaft_speed_radps()) && close(a.max_torque_nm(), b.max_torque_nm())
}

/// The fit.json the losses name: read, and parsed once.
pub(crate) struct FitRead {
    /// Its name in messages: the path given, or the calibration's name.
    pub name: PathBuf,
    /// The fit (schema version 1 or later), or why it is not one.
    pub file: std::result::Result<FitFile, evld_io::IoError>,
    /// Its text, when read from a file (a fit.json before schema version 1 gives losses alone).
    text: Option<String>,
}

impl FitRead {
    /// The fitted losses (of the model, or of an early file's top-level terms).
    pub(super) fn losses(&self) -> std::result::Result<evld_fit::FittedLosses, evld_io::IoError> {
        match (&self.file, &self.text) {
            (Ok(file), _) => file.losses(&self.name),
            (Err(_), Some(text)) => parse_fit_json(text, &self.name),
            (Err(e), None) => Err(self.error_of(e)),
        }
    }

    /// The fit (schema version 1 or later), or why it is not one.
    pub(super) fn fit_file(&self) -> std::result::Result<&FitFile, evld_io::IoError> {
        self.file.as_ref().map_err(|e| self.error_of(e))
    }

    /// `e` again (an I/O error is not `Clone`): a format error as it is, another in words.
    fn error_of(&self, e: &evld_io::IoError) -> evld_io::IoError {
        match e {
            evld_io::IoError::Format { path, reason } => {
                evld_io::IoError::Format { path: path.clone(), reason: reason.clone() }
            }
            other => evld_io::IoError::Format { path: self.name.clone(), reason: other.to_string() },
        }
    }
}

/// The fit.json the losses name, read once; `None` when they name none.
pub(crate) fn fit_read(losses: &Losses) -> Result<Option<FitRead>> {
    Ok(match losses {
        Losses::FitFile(path) => {
            let text = evld_io::read_input_text(path).context("reading the fitted loss model (--losses)")?;
            let file = parse_fit_file(&text, path);
            Some(FitRead { name: path.clone(), file, text: Some(text) })
        }
        Losses::Fitted { file, name } => {
            Some(FitRead { name: PathBuf::from(name), file: Ok((**file).clone()), text: None })
        }
        _ => None,
    })
}
