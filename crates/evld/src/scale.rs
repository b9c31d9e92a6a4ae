//! `scale`: a fitted motor scaled to another torque, speed or power, as ADVISOR's
//! `mc_trq_scale`/`mc_spd_scale` do, with the efficiency kept at corresponding points
//! ([`evld_io::FitModel::scaled`]). The result is a fit.json like calibrate's: the scaled
//! model, and `scaled_from` naming the source fit and the factors; its statistics stay the
//! source fit's, against the source map.

use crate::error::{Context, Error, Result, refuse};
use evld_io::{FitModel, OutputSet};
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
    /// otherwise follows; alone, it scales the torque).
    pub peak_power_kw: Option<f64>,
}

/// A scaled fit: one self-contained motor, its model, envelope and (where the source's map
/// could be read) map, each scaled alike.
#[derive(Debug, Clone)]
pub struct Scaled {
    /// The source model.
    pub source: FitModel,
    /// The scaled model.
    pub model: FitModel,
    /// s_T.
    pub torque_factor: f64,
    /// s_ω.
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
}

/// The scaled motor's map file, beside its fit.json.
pub const SCALED_MAP_FILE: &str = "map.csv";
/// The scaled motor's envelope file, beside its fit.json.
pub const SCALED_ENVELOPE_FILE: &str = "envelope.csv";

/// The factors (s_T, s_ω) `targets` set for `model`.
pub fn factors(model: &FitModel, targets: &ScaleTargets) -> Result<(f64, f64)> {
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
    if let Some(kw) = positive("--peak-power-kw", targets.peak_power_kw)? {
        let ratio = kw * 1000.0 / envelope.max_power_w();
        match (s_t, s_w) {
            (Some(t), Some(w)) => {
                // Scaling keeps the envelope's shape: its peak power is s_T·s_ω times the
                // source's, so a third target must agree with the other two.
                let implied_kw = t * w * envelope.max_power_w() / 1000.0;
                if (implied_kw - kw).abs() > 1e-6 * kw {
                    refuse!(
                        "--peak-power-kw {kw} with the torque and the speed it sets: torque × {t:.6} and speed × {w:.6} give a peak power of {implied_kw:.3} kW, not {kw} kW (scaling keeps the envelope's shape, its constant-power speed ratio {:.3} among it); give two of peak torque, top speed and peak power",
                        envelope.max_speed_radps() / envelope.base_speed_radps()
                    );
                }
            }
            (Some(t), None) => s_w = Some(ratio / t),
            (None, Some(w)) => s_t = Some(ratio / w),
            (None, None) => s_t = Some(ratio),
        }
    }
    if s_t.is_none() && s_w.is_none() {
        refuse!(
            "nothing to scale by: give --torque-factor, --speed-factor, --peak-torque-nm, --top-speed-rpm or --peak-power-kw"
        );
    }
    Ok((s_t.unwrap_or(1.0), s_w.unwrap_or(1.0)))
}

/// The map of the motor `file` (read from `fit`), when it can be read as it was fitted: the
/// file as recorded (relative to the working folder, else to fit.json's folder), its bytes
/// those fit.json hashed; else a note saying why not.
fn source_map(file: &evld_io::FitFile, fit: &Path) -> std::result::Result<evld_sim::EfficiencyMap, String> {
    let Some(map) = file.motor_map(fit) else {
        return Err(format!("{} records no map of its motor", fit.display()));
    };
    let beside = fit.parent().unwrap_or_else(|| Path::new("")).join(&map.path);
    let path = if map.path.is_file() || map.path.is_absolute() { map.path.clone() } else { beside };
    let bytes =
        std::fs::read(&path).map_err(|e| format!("its map {} cannot be read ({e})", path.display()))?;
    if evld_io::sha256_hex_of(&bytes) != map.sha256 {
        return Err(format!(
            "its map {} is not the file it was fitted to (its SHA-256 differs from the one fit.json records)",
            path.display()
        ));
    }
    let read = evld_io::read_motor_map(&path).map_err(|e| format!("its map {}: {e}", path.display()))?;
    Ok(read.map)
}

/// Scale the fit.json at `fit` by `targets`.
pub fn scale(fit: &Path, targets: &ScaleTargets) -> Result<Scaled> {
    let text = std::fs::read_to_string(fit)
        .map_err(|source| evld_io::IoError::Open { path: fit.to_owned(), source })
        .context("reading the fitted model")?;
    let file = evld_io::parse_fit_file(&text, fit).context("reading the fitted model")?;
    let (torque_factor, speed_factor) = factors(&file.model, targets)?;
    let model = file.model.scaled(torque_factor, speed_factor);
    model.losses("scaled").map_err(|e| Error::Invalid(format!("the scaled model: {e}")))?;
    let envelope = model.motor_envelope().context("the scaled model's envelope")?;
    let mut notes = Vec::new();
    let map_csv = match source_map(&file, fit) {
        Ok(map) => {
            let points: Vec<evld_sim::MapPoint> = map
                .points()
                .iter()
                .map(|p| evld_sim::MapPoint {
                    shaft_speed_radps: p.shaft_speed_radps * speed_factor,
                    torque_nm: p.torque_nm * torque_factor,
                    efficiency_frac: p.efficiency_frac,
                })
                .collect();
            let scaled = evld_sim::EfficiencyMap::new(points).context("the scaled map")?;
            Some((evld_io::efficiency_map_csv(scaled.points()), evld_io::map_points_sha256(&scaled)))
        }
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
    let envelope_csv = evld_io::envelope_csv(&envelope);
    let (map_csv, map_points_sha256) = map_csv.unzip();
    let (source_t, source_w) = file.scaled.as_ref().map_or((1.0, 1.0), evld_io::ScaledFrom::map_factors);
    let mut json: Value = serde_json::from_str(&text)?;
    json["model"] = serde_json::to_value(&model)?;
    let base_radps = model.base_speed_radps;
    json["base_speed_radps"] = serde_json::to_value(base_radps)?;
    json["base_speed_rpm"] = serde_json::to_value(base_radps.map(evld_io::units::radps_to_rpm))?;
    json["scaled_from"] = serde_json::to_value(evld_io::ScaledFrom {
        fit: fit.display().to_string(),
        sha256: evld_io::sha256_hex_of(text.as_bytes()),
        torque_factor,
        speed_factor,
        map_torque_factor: Some(source_t * torque_factor),
        map_speed_factor: Some(source_w * speed_factor),
        map: map_csv.as_ref().map(|_| SCALED_MAP_FILE.to_owned()),
        map_sha256: map_csv.as_deref().map(evld_io::sha256_hex_of),
        map_points_sha256,
        envelope: Some(SCALED_ENVELOPE_FILE.to_owned()),
        note: "the model of the source fit scaled as L'(T, w) = s_T*s_w*L(T/s_T, w/s_w), its map's points moved to (s_T*T, s_w*w) with their efficiencies and its envelope alike; `input` is the measured map, `regions`, `diagnostics` and `caveats` are the source fit's, against it".to_owned(),
    })?;
    Ok(Scaled {
        source: file.model,
        model,
        torque_factor,
        speed_factor,
        fit_json: json,
        map_csv,
        envelope_csv,
        notes,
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
        let headline = format!(
            "Torque × {s_t:.4}, speed × {s_w:.4}: peak torque {t0:.1} → {t1:.1} N·m, top speed {n0:.0} → {n1:.0} rpm, peak power {p0:.1} → {p1:.1} kW, the efficiency kept at corresponding points."
        );
        let source = self.fit_json["scaled_from"]["fit"].as_str().unwrap_or_default().to_owned();
        let facts = vec![
            ("source fit".to_owned(), source),
            ("family".to_owned(), format!("{}: P_loss = {}", self.model.family, self.model.formula)),
            (
                "scaling".to_owned(),
                "L'(T, ω) = s_T·s_ω·L(T/s_T, ω/s_ω): each term c·T^a·ω^b gets c·s_T^(1−a)·s_ω^(1−b)"
                    .to_owned(),
            ),
        ];
        let caveats = vec![Caveat::new(
            "a scaled motor is a projection of the measured one: its map was not measured, and fit.json's statistics are the source fit's against the source map",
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
            title: format!("Scaled motor: torque × {s_t:.4}, speed × {s_w:.4}"),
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
