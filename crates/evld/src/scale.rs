//! `scale`: a fitted motor scaled to another torque, speed or power, as ADVISOR's
//! `mc_trq_scale`/`mc_spd_scale` do, with the efficiency kept at corresponding points
//! ([`evld_fit::FitModel::scaled`]). The result is a fit.json like calibrate's: the scaled
//! model, and `scaled_from` naming the source fit and the factors; its statistics stay the
//! source fit's, against the source map.

use crate::error::{Context, Error, Result, refuse};
use evld_fit::FitModel;
use evld_io::OutputSet;
use evld_sim::MotorEnvelope;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// What to scale by: factors, or targets that set them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ScaleTargets {
    /// s_T: torques × s_T.
    pub torque_factor: Option<f64>,
    /// s_ω: speeds × s_ω.
    pub speed_factor: Option<f64>,
    /// The envelope's peak torque after scaling [N·m] (sets s_T).
    pub peak_torque_nm: Option<f64>,
    /// The envelope's top speed after scaling [rpm] (sets s_ω).
    pub top_speed_rpm: Option<f64>,
    /// The envelope's peak power after scaling [kW] (sets s_T·s_ω: the factor not given
    /// otherwise follows; alone, it scales the torque; with both, it moves the corner).
    pub peak_power_kw: Option<f64>,
    /// The base speed after scaling [rpm]: the constant-torque/constant-power corner moves
    /// there, the speed axis warped piecewise linearly and the model refitted.
    pub base_speed_rpm: Option<f64>,
}

/// How a motor is scaled, with the efficiency kept at corresponding points. Proportionally:
/// torques × s_T, speeds × s_ω. With the constant-torque/constant-power corner moved from the
/// source's base speed ω_b (P_max/T_max) to ω_b': speeds along g, piecewise linear (0 → 0,
/// ω_b → ω_b', the top speed ω_max → s_ω·ω_max), and every point's mechanical power
/// × s_P = s_T·ω_b'/ω_b, so its torque × s_P·ω/g(ω) (s_T up to the corner): peak torque
/// s_T·T_max, peak power s_P·P_max = s_T·T_max·ω_b', top speed s_ω·ω_max, exactly; the
/// losses × s_P at corresponding points. Without a move, g(ω) = s_ω·ω and the two agree.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaleLaw {
    /// s_T: the torque factor up to the corner (everywhere, without a corner move).
    pub torque_factor: f64,
    /// s_ω: the top speed's factor (every speed's, without a corner move).
    pub speed_factor: f64,
    /// The corner moved, when it is.
    pub corner: Option<Corner>,
}

/// A moved corner: the source's base speed and top speed, and the scaled motor's base speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corner {
    /// The source's base speed P_max/T_max [rad/s].
    pub from_radps: f64,
    /// The source's top speed [rad/s].
    pub top_radps: f64,
    /// The scaled motor's base speed [rad/s].
    pub to_radps: f64,
}

impl ScaleLaw {
    /// The scaled motor's speed g(ω) at the source's `shaft_speed_radps` [rad/s].
    pub fn speed_radps(&self, shaft_speed_radps: f64) -> f64 {
        let w = shaft_speed_radps;
        match self.corner {
            None => w * self.speed_factor,
            Some(c) if w <= c.from_radps => w * c.to_radps / c.from_radps,
            Some(c) => {
                c.to_radps
                    + (w - c.from_radps) * (self.speed_factor * c.top_radps - c.to_radps)
                        / (c.top_radps - c.from_radps)
            }
        }
    }

    /// The torque factor at the source's `shaft_speed_radps`: s_T, or with a moved corner
    /// s_P·ω/g(ω) above it.
    pub fn torque_factor_at(&self, shaft_speed_radps: f64) -> f64 {
        match self.corner {
            Some(c) if shaft_speed_radps > c.from_radps => {
                self.power_factor() * shaft_speed_radps / self.speed_radps(shaft_speed_radps)
            }
            _ => self.torque_factor,
        }
    }

    /// s_P: every corresponding point's mechanical power (and loss) factor.
    pub fn power_factor(&self) -> f64 {
        match self.corner {
            None => self.torque_factor * self.speed_factor,
            Some(c) => self.torque_factor * c.to_radps / c.from_radps,
        }
    }

    /// `envelope` scaled by this law.
    ///
    /// # Errors
    /// When the scaled points are not an envelope.
    pub fn envelope(&self, envelope: &MotorEnvelope) -> Result<MotorEnvelope> {
        let speeds = envelope.shaft_speed_radps().iter().map(|&w| self.speed_radps(w)).collect();
        let torques = envelope
            .shaft_speed_radps()
            .iter()
            .zip(envelope.max_torque_nm())
            .map(|(&w, &t)| t * self.torque_factor_at(w))
            .collect();
        MotorEnvelope::new(speeds, torques).context("the scaled envelope")
    }
}

/// A scaled fit: one self-contained motor, its model, envelope and (where the source's map
/// could be read) map, each scaled alike.
#[derive(Debug, Clone)]
pub struct Scaled {
    /// The source model.
    pub source: FitModel,
    /// The scaled model.
    pub model: FitModel,
    /// The law: the factors and, when it moved, the corner.
    pub law: ScaleLaw,
    /// s_T.
    pub torque_factor: f64,
    /// s_ω (the top speed's, with a corner move).
    pub speed_factor: f64,
    /// The whole fit.json: the source's with the scaled model and `scaled_from`.
    pub fit_json: Value,
    /// The scaled map (the source map's points at (s_T·T, s_ω·ω), each with its efficiency),
    /// as `map.csv`'s bytes; `None` when the source map could not be read (said in `notes`).
    pub map_csv: Option<Vec<u8>>,
    /// The scaled envelope, as `envelope.csv`'s bytes.
    pub envelope_csv: Vec<u8>,
    /// What scaling found: the source map used, or why none.
    pub notes: Vec<crate::warning::Warning>,
    /// The files read: the source fit.json and its motor's map (no output replaces them).
    pub inputs: Vec<PathBuf>,
}

/// The scaled motor's map file, beside its fit.json.
pub const SCALED_MAP_FILE: &str = "map.csv";
/// The scaled motor's envelope file, beside its fit.json.
pub const SCALED_ENVELOPE_FILE: &str = "envelope.csv";

/// The law `targets` set for `model`'s envelope ([`ScaleLaw`]): the top speed from its target
/// or factor; two of peak torque, peak power and base speed (peak power = peak torque × base
/// speed), or one with the other factor's default 1. Peak torque and peak power alone scale
/// proportionally (the corner moves with s_ω); with a top speed too, or a base speed, the
/// corner moves. All four, or three that disagree, are refused.
fn law_of(model: &FitModel, targets: &ScaleTargets) -> Result<ScaleLaw> {
    let envelope = model.motor_envelope().context("the fitted model's envelope")?;
    let positive = |name: &str, v: Option<f64>| -> Result<Option<f64>> {
        match v {
            Some(x) if !(x.is_finite() && x > 0.0) => refuse!("{name} {x}: must be a finite number above 0"),
            other => Ok(other),
        }
    };
    let mut s_t = positive("--torque-factor", targets.torque_factor)?;
    let mut s_w = positive("--speed-factor", targets.speed_factor)?;
    if let Some(t) = positive("--peak-torque-nm", targets.peak_torque_nm)? {
        if s_t.is_some() {
            refuse!("--peak-torque-nm and --torque-factor both set the torque factor: give one");
        }
        s_t = Some(t / envelope.peak_torque_nm());
    }
    if let Some(n) = positive("--top-speed-rpm", targets.top_speed_rpm)? {
        if s_w.is_some() {
            refuse!("--top-speed-rpm and --speed-factor both set the speed factor: give one");
        }
        s_w = Some(evld_io::units::rpm_to_radps(n) / envelope.max_speed_radps());
    }
    let base_radps = positive("--base-speed-rpm", targets.base_speed_rpm)?.map(evld_io::units::rpm_to_radps);
    let power_w = positive("--peak-power-kw", targets.peak_power_kw)?.map(|kw| kw * 1000.0);
    let (peak_nm, peak_w) = (envelope.peak_torque_nm(), envelope.max_power_w());
    let proportional = |t: f64, w: f64| ScaleLaw { torque_factor: t, speed_factor: w, corner: None };
    // The corner's speed: peak power = peak torque × base speed, scaled or not.
    let (t, w, corner_radps) = match (base_radps, power_w) {
        (None, None) => {
            if s_t.is_none() && s_w.is_none() {
                refuse!(
                    "nothing to scale by: give --torque-factor, --speed-factor, --peak-torque-nm, --top-speed-rpm, --peak-power-kw or --base-speed-rpm"
                );
            }
            return Ok(proportional(s_t.unwrap_or(1.0), s_w.unwrap_or(1.0)));
        }
        (None, Some(p)) => match (s_t, s_w) {
            (Some(t), Some(w)) => (t, w, p / (t * peak_nm)),
            (Some(t), None) => return Ok(proportional(t, p / peak_w / t)),
            (None, Some(w)) => return Ok(proportional(p / peak_w / w, w)),
            (None, None) => return Ok(proportional(p / peak_w, 1.0)),
        },
        (Some(b), None) => (s_t.unwrap_or(1.0), s_w.unwrap_or(1.0), b),
        (Some(b), Some(p)) => {
            let t = match s_t {
                None => p / (peak_nm * b),
                Some(t) if (t * peak_nm * b - p).abs() <= 1e-9 * p => t,
                Some(t) => refuse!(
                    "--peak-power-kw {} with the peak torque and the base speed given: peak power is peak torque × base speed, {:.3} kW here; give two of the three (and the top speed)",
                    p / 1000.0,
                    t * peak_nm * b / 1000.0
                ),
            };
            (t, s_w.unwrap_or(1.0), b)
        }
    };
    let (top_radps, base0_radps) = (envelope.max_speed_radps(), envelope.base_speed_radps());
    if evld_sim::same_speed_line(corner_radps, w * base0_radps) {
        return Ok(proportional(t, w));
    }
    if base0_radps >= top_radps * (1.0 - 1e-9) {
        refuse!(
            "moving the base speed needs a constant-power region: this envelope's peak power is at its top speed ({:.0} rpm)",
            evld_io::units::radps_to_rpm(top_radps)
        );
    }
    let rpm = evld_io::units::radps_to_rpm;
    if corner_radps >= w * top_radps {
        refuse!(
            "the base speed (peak power / peak torque) {:.0} rpm is at or above the top speed {:.0} rpm: the targets are no motor (a lower peak power, a higher peak torque or top speed)",
            rpm(corner_radps),
            rpm(w * top_radps)
        );
    }
    let law = ScaleLaw {
        torque_factor: t,
        speed_factor: w,
        corner: Some(Corner { from_radps: base0_radps, top_radps, to_radps: corner_radps }),
    };
    Ok(law)
}

/// The law `targets` set for `model` (`law_of`), refused when a factor lies beyond 1000× or
/// 1/1000× (a motor scaled that far is another machine, and `--peak-power-kw 1e-300` a typing
/// error).
///
/// # Errors
/// A target that is not a finite number above 0, targets that disagree or are no motor, a
/// factor beyond the range.
pub fn law(model: &FitModel, targets: &ScaleTargets) -> Result<ScaleLaw> {
    let law = law_of(model, targets)?;
    for (name, factor) in
        [("torque", law.torque_factor), ("speed", law.speed_factor), ("power", law.power_factor())]
    {
        if !(1e-3..=1e3).contains(&factor) {
            refuse!(
                "the targets scale the {name} by {}: factors lie within 1/1000 and 1000 (a motor scaled further is another machine, not this one scaled)",
                evld_sim::number_text(factor)
            );
        }
    }
    Ok(law)
}

/// The map of the motor `file` (read from `fit`), when it can be read as it was fitted: the
/// file as recorded (relative to the working folder, else to fit.json's folder), its bytes
/// those fit.json hashed; else a note saying why not.
fn source_map(
    file: &crate::fit_file::FitFile,
    fit: &Path,
) -> std::result::Result<evld_io::MotorMapInput, String> {
    let Some(map) = file.motor_map(fit) else {
        return Err(format!("{} records no map of its motor", fit.display()));
    };
    let beside = fit.parent().unwrap_or_else(|| Path::new("")).join(&map.path);
    let path = if map.path.is_file() || map.path.is_absolute() { map.path.clone() } else { beside };
    let bytes = evld_io::read_input_bytes(&path).map_err(|e| format!("its map cannot be read ({e})"))?;
    if evld_io::sha256_hex_of(&bytes) != map.sha256 {
        return Err(format!(
            "its map {} is not the file it was fitted to (its SHA-256 differs from the one fit.json records)",
            path.display()
        ));
    }
    evld_io::read_motor_map(&path).map_err(|e| format!("its map {}: {e}", path.display()))
}

/// The source map's points moved by `law`, each with its efficiency.
fn scaled_points(map: &evld_sim::EfficiencyMap, law: &ScaleLaw) -> Result<evld_sim::EfficiencyMap> {
    let points = map
        .points()
        .iter()
        .map(|p| evld_sim::MapPoint {
            shaft_speed_radps: law.speed_radps(p.shaft_speed_radps),
            torque_nm: p.torque_nm * law.torque_factor_at(p.shaft_speed_radps),
            efficiency_frac: p.efficiency_frac,
        })
        .collect();
    evld_sim::EfficiencyMap::new(points).context("the scaled map")
}

/// The calibration settings that refit `file`'s model as it was fitted (its family, regions,
/// iron exponent, weights, quadrants, shape and solver), the two regions split at
/// `base_radps`.
fn refit_settings(
    file: &crate::fit_file::FitFile,
    base_radps: f64,
) -> Result<crate::calibrate::CalibrateSettings> {
    use crate::calibrate::{CalibrateSettings, ModelChoice, RegionCount, Weights};
    let setting = |key: &str| file.settings.get(key).and_then(Value::as_str).unwrap_or_default().to_owned();
    let model = ModelChoice::from_name(&file.model.family)
        .ok()
        .filter(|m| matches!(m, ModelChoice::Family(_)))
        .ok_or_else(|| {
            Error::Invalid(format!(
                "moving the base speed refits the model: its family `{}` is not one evld ships (a custom basis is not refitted)",
                file.model.family
            ))
        })?;
    let two = file.model.regions.len() == 2;
    let mut settings = CalibrateSettings {
        model,
        regions: Some(if two { RegionCount::Two } else { RegionCount::One }),
        base_speed_rpm: two.then(|| evld_io::units::radps_to_rpm(base_radps)),
        continuity: file.settings.get("continuity").and_then(Value::as_bool),
        iron_exponent: file.settings.get("iron_exponent").and_then(Value::as_f64).unwrap_or(1.0),
        weights: match setting("weights").as_str() {
            "uniform" => Weights::Uniform,
            "relative" => Weights::Relative,
            _ => Weights::Efficiency,
        },
        quadrants: evld_fit::Quadrants::from_name(&setting("quadrants")),
        ..CalibrateSettings::default().report(false)
    };
    if let Ok(shape) = serde_json::from_value(Value::String(setting("shape"))) {
        settings.shape = shape;
    }
    if let Ok(solver) = serde_json::from_value(Value::String(setting("solver"))) {
        settings.solver = solver;
    }
    Ok(settings)
}

/// Scale the fit.json at `fit` by `targets`. Without a corner move the model's coefficients
/// are transformed exactly; with one the model is refitted (its family and regions, split at
/// the new base speed) on the source map's points warped by the law, which needs that map.
pub fn scale(fit: &Path, targets: &ScaleTargets) -> Result<Scaled> {
    let text = evld_io::read_input_text(fit).context("reading the fitted model")?;
    scale_text(&text, fit, targets)
}

/// [`scale`] of a fit.json's text, which `fit` names (its source map is found from it as
/// from the file).
pub fn scale_text(text: &str, fit: &Path, targets: &ScaleTargets) -> Result<Scaled> {
    let file = crate::fit_file::parse_fit_file(text, fit).context("reading the fitted model")?;
    let law = law(&file.model, targets)?;
    let (torque_factor, speed_factor) = (law.torque_factor, law.speed_factor);
    let mut notes = Vec::new();
    let source_map = source_map(&file, fit);
    let mut json: Value = serde_json::from_str(text)?;
    let (model, map_csv) = match law.corner {
        None => {
            let model = file.model.scaled(torque_factor, speed_factor);
            let map = match source_map {
                Ok(map) => Some(scaled_points(&map.map, &law)?),
                Err(why) => {
                    notes.push(crate::warning::Warning::new(
                        crate::warning::WarningKind::Fallback,
                        format!(
                            "no scaled map: {why}; the scaled motor has its model and envelope only (simulate --efficiency-from map and --cycle all's map column need a map)"
                        ),
                    ));
                    None
                }
            };
            json["model"] = serde_json::to_value(&model)?;
            (model, map)
        }
        Some(corner) => {
            let mut map = source_map.map_err(|why| {
                Error::Invalid(format!(
                    "--base-speed-rpm refits the model on the source's map warped: {why}; calibrate again where the map is"
                ))
            })?;
            let source_envelope = file.model.motor_envelope().context("the fitted model's envelope")?;
            map.map = scaled_points(&map.map, &law)?;
            map.envelope = Some(law.envelope(&source_envelope)?);
            map.point_weights = None;
            let settings = refit_settings(&file, corner.to_radps)?;
            let input = crate::calibrate::MapInput::Read {
                map: Box::new(map.clone()),
                name: "the scaled map".into(),
            };
            let refit =
                crate::calibrate::calibrate(&input, &settings).context("refitting the scaled motor")?;
            notes.extend(refit.warnings.iter().filter(|w| !w.is_note()).map(|w| {
                crate::warning::Warning::new(w.kind, format!("the refitted scaled motor: {}", w.text))
            }));
            let mut refit_json: Value = serde_json::from_slice(&refit.fit_json()?)?;
            // The measured map stays the input; the rest is the refit's, against the warped map.
            refit_json["input"] = json["input"].clone();
            json = refit_json;
            let model: FitModel = serde_json::from_value(json["model"].clone())?;
            (model, Some(map.map))
        }
    };
    model.losses("scaled").map_err(|e| Error::Invalid(format!("the scaled model: {e}")))?;
    let envelope = model.motor_envelope().context("the scaled model's envelope")?;
    let envelope_csv = evld_io::envelope_csv(&envelope);
    let map_points_sha256 = map_csv.as_ref().map(evld_io::map_points_sha256);
    let map_csv = map_csv.map(|m| evld_io::efficiency_map_csv(m.points()));
    let (source_t, source_w) =
        file.scaled.as_ref().map_or((1.0, 1.0), crate::fit_file::ScaledFrom::map_factors);
    let base_radps = model.base_speed_radps;
    json["base_speed_radps"] = serde_json::to_value(base_radps)?;
    json["base_speed_rpm"] = serde_json::to_value(base_radps.map(evld_io::units::radps_to_rpm))?;
    let note = match law.corner {
        None => {
            "the model of the source fit scaled as L'(T, w) = s_T*s_w*L(T/s_T, w/s_w), its map's points moved to (s_T*T, s_w*w) with their efficiencies and its envelope alike; `input` is the measured map, `regions`, `diagnostics` and `caveats` are the source fit's, against it"
        }
        Some(_) => {
            "the source map's points moved to (s_T*T, g(w)) with their efficiencies, g piecewise linear (0 -> 0, the base speed corner_radps[0] -> corner_radps[1], the top speed w_max -> s_w*w_max), its envelope alike, and the model refitted on them (its family and regions, split at the new base speed); `input` is the measured map, `regions`, `diagnostics` and `caveats` are the refit's, against the scaled map"
        }
    };
    json["scaled_from"] = serde_json::to_value(crate::fit_file::ScaledFrom {
        fit: fit.display().to_string(),
        sha256: evld_io::sha256_hex_of(text.as_bytes()),
        torque_factor,
        speed_factor,
        map_torque_factor: Some(source_t * torque_factor),
        map_speed_factor: Some(source_w * speed_factor),
        corner_radps: law.corner.map(|c| [c.from_radps, c.to_radps]),
        map: map_csv.as_ref().map(|_| SCALED_MAP_FILE.to_owned()),
        map_sha256: map_csv.as_deref().map(evld_io::sha256_hex_of),
        map_points_sha256,
        envelope: Some(SCALED_ENVELOPE_FILE.to_owned()),
        note: note.to_owned(),
    })?;
    let mut inputs = vec![fit.to_owned()];
    inputs.extend(file.motor_map(fit).map(|m| m.path));
    Ok(Scaled {
        source: file.model,
        model,
        law,
        torque_factor,
        speed_factor,
        fit_json: json,
        map_csv,
        envelope_csv,
        notes,
        inputs,
    })
}

impl Scaled {
    /// fit.json's bytes (pretty, keys sorted, a final newline).
    pub fn fit_json_bytes(&self) -> Result<Vec<u8>> {
        let mut bytes = serde_json::to_vec_pretty(&self.fit_json)?;
        bytes.push(b'\n');
        Ok(bytes)
    }

    /// The outputs under `out`: the scaled fit.json, envelope.csv, map.csv (when the source
    /// map was read) and, with `report`, the report
    /// (index.html, the source's and the scaled motor's efficiency maps).
    pub fn outputs(&self, out: &Path, report: bool) -> Result<OutputSet<'static>> {
        let mut set = OutputSet::new();
        for input in &self.inputs {
            set.protect(input);
        }
        set.add(out.join("fit.json"), self.fit_json_bytes()?);
        set.add(out.join(SCALED_ENVELOPE_FILE), self.envelope_csv.clone());
        if let Some(map) = &self.map_csv {
            set.add(out.join(SCALED_MAP_FILE), map.clone());
        }
        if report {
            for (name, bytes) in evld_report::scale_report(&self.report()?).context("drawing the report")? {
                set.add(out.join(name), bytes);
            }
        }
        Ok(set)
    }

    /// The report's content.
    pub fn report(&self) -> Result<evld_report::ScaleReport> {
        use evld_io::units::radps_to_rpm;
        use evld_report::{Caveat, MotorMap, Table, Verdict};
        let map = |model: &FitModel, title: String| -> Result<MotorMap> {
            let envelope = model.motor_envelope()?;
            let losses = model.losses("model").map_err(|e| Error::Invalid(e.to_string()))?;
            Ok(MotorMap {
                title,
                field: crate::text::efficiency_field(&envelope, evld_sim::motor_efficiency_frac, |t, w| {
                    losses.loss_w(t, w)
                }),
                envelope: envelope
                    .shaft_speed_radps()
                    .iter()
                    .zip(envelope.max_torque_nm())
                    .map(|(&w, &t)| (radps_to_rpm(w), t))
                    .collect(),
            })
        };
        let (before, after) = (self.source.motor_envelope()?, self.model.motor_envelope()?);
        let figures = |e: &evld_sim::MotorEnvelope| {
            (e.peak_torque_nm(), radps_to_rpm(e.max_speed_radps()), e.max_power_w() / 1000.0)
        };
        let ((t0, n0, p0), (t1, n1, p1)) = (figures(&before), figures(&after));
        let (s_t, s_w) = (self.torque_factor, self.speed_factor);
        let corner = self.law.corner.map(|c| {
            format!(", base speed {:.0} → {:.0} rpm", radps_to_rpm(c.from_radps), radps_to_rpm(c.to_radps))
        });
        let headline = format!(
            "Torque × {s_t:.4}, {}speed × {s_w:.4}: peak torque {t0:.1} → {t1:.1} N·m, top speed {n0:.0} → {n1:.0} rpm, peak power {p0:.1} → {p1:.1} kW{}, the efficiency kept at corresponding points.",
            if corner.is_some() { "top " } else { "" },
            corner.clone().unwrap_or_default()
        );
        let source = self.fit_json["scaled_from"]["fit"].as_str().unwrap_or_default().to_owned();
        let facts = vec![
            ("source fit".to_owned(), source),
            ("family".to_owned(), format!("{}: P_loss = {}", self.model.family, self.model.formula)),
            (
                "scaling".to_owned(),
                if self.law.corner.is_some() {
                    format!(
                        "speeds along g (piecewise linear: 0 → 0, base speed → the new one, top speed × s_ω), every point's power × s_P = {:.4}, its torque × s_P·ω/g(ω) (s_T up to the corner); the model refitted on the source map's points so moved",
                        self.law.power_factor()
                    )
                } else {
                    "L'(T, ω) = s_T·s_ω·L(T/s_T, ω/s_ω): each term c·T^a·ω^b gets c·s_T^(1−a)·s_ω^(1−b)"
                        .to_owned()
                },
            ),
        ];
        let caveats = vec![Caveat::new(
            if self.law.corner.is_some() {
                "a scaled motor is a projection of the measured one: its map was not measured; fit.json's statistics are the refit's against the scaled map"
            } else {
                "a scaled motor is a projection of the measured one: its map was not measured, and fit.json's statistics are the source fit's against the source map"
            },
            "compare with the scaled motor's own datasheet or measurement when there is one",
        )];
        let mut table = Table::new("Coefficients (SI)", &["region", "coefficient", "source", "scaled"]);
        for (a, b) in self.source.regions.iter().zip(&self.model.regions) {
            for (name, c) in &a.coefficients {
                table.row(vec![
                    a.name.clone(),
                    name.clone(),
                    crate::text::format_coefficient(*c),
                    crate::text::format_coefficient(b.coefficients.get(name).copied().unwrap_or(f64::NAN)),
                ]);
            }
        }
        Ok(evld_report::ScaleReport {
            title: format!("Scaled motor: torque × {s_t:.4}, speed × {s_w:.4}{}", corner.unwrap_or_default()),
            verdict: Verdict { headline, facts, table: None, caveats },
            maps: [
                map(&self.source, format!("Source motor ({t0:.0} N·m, {n0:.0} rpm)"))?,
                map(&self.model, format!("Scaled motor ({t1:.0} N·m, {n1:.0} rpm)"))?,
            ],
            table,
        })
    }
}

/// The default output folder: beside the source fit, `scaled_T<s_T>_W<s_ω>`.
pub fn default_out(fit: &Path, torque_factor: f64, speed_factor: f64) -> PathBuf {
    let parent = fit.parent().unwrap_or_else(|| Path::new("."));
    parent.join(format!("scaled_t{torque_factor:.3}_w{speed_factor:.3}"))
}
