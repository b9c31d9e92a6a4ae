//! `evld certify TESTCAR.csv`: a whole test car list through the procedure, its statistics,
//! and the files it writes (`certify.csv`, `certify.json`).

use super::calibration::Calibration;
use super::fleet::{CertifyRow, CycleStats, run_list, stats_by_cycle};
use super::shared_fit as calibration;
use crate::error::{Result, csv_error};
use evld_io::{EpaCycle, TestCarList};
use std::path::{Path, PathBuf};

/// How to run a list.
#[derive(Debug, Clone, Default)]
pub struct ListSettings {
    /// Fit the shared unknowns to the list (and cross-validate, leaving one car out).
    pub calibrate: bool,
    /// A saved calibration to run with, in place of the bundled one.
    pub calibration: Option<PathBuf>,
    /// Predict each multi-configuration car's other configurations from its first.
    pub variants: bool,
}

/// A list run.
#[derive(Debug, Clone)]
pub struct ListCertification {
    /// The list's file.
    pub list: PathBuf,
    /// The SHA-256 of its bytes.
    pub list_sha256: String,
    /// The calibration the rows were run with.
    pub calibration: Calibration,
    /// Where it came from: `bundled`, a file, or `fitted to this list`.
    pub calibration_source: String,
    /// Every configuration × cycle.
    pub rows: Vec<CertifyRow>,
    /// Per cycle, over the unflagged rows.
    pub stats: Vec<(EpaCycle, CycleStats)>,
    /// Leave-one-car-out, when calibrated.
    pub cv_stats: Option<Vec<(EpaCycle, CycleStats)>>,
    /// The variants' errors, with `--variants`.
    pub variant_stats: Option<Vec<(EpaCycle, CycleStats)>>,
    /// Rows of the list of other fuels or procedures.
    pub other_rows: usize,
    /// Battery-electric rows that could not be read, each with its cell.
    pub unreadable: Vec<String>,
}

/// Run the list at `path`.
///
/// # Errors
/// An unreadable list or calibration file; a calibration with too few unflagged results.
pub fn certify_list(path: &Path, settings: &ListSettings) -> Result<ListCertification> {
    let list = evld_io::read_test_car_list(path)?;
    let list_sha256 = evld_io::sha256_hex(path)?;
    certify_read_list(&list, &list_sha256, settings)
}

/// [`certify_list`] of a list already read.
///
/// # Errors
/// As [`certify_list`].
pub fn certify_read_list(
    list: &TestCarList,
    list_sha256: &str,
    settings: &ListSettings,
) -> Result<ListCertification> {
    let (start, source) = match &settings.calibration {
        Some(p) => (Calibration::read(p)?, p.display().to_string()),
        None => (Calibration::bundled()?, super::calibration::BUNDLED_CALIBRATION.to_owned()),
    };
    let mut rows = run_list(list, &start)?;
    let (calibration, calibration_source, cv_stats) = if settings.calibrate {
        let fitted = calibration::fit(&calibration::samples(rows.iter()))?;
        rows = run_list(list, &fitted)?;
        calibration::cross_validate(&mut rows)?;
        let cv = stats_by_cycle(&rows, |r| r.cv_error_pct);
        (fitted, format!("fitted to this list ({})", list.path.display()), Some(cv))
    } else {
        (start, source, None)
    };
    let variant_stats = settings.variants.then(|| {
        calibration::predict_variants(&mut rows, &calibration);
        stats_by_cycle(&rows, |r| r.variant_error_pct)
    });
    Ok(ListCertification {
        list: list.path.clone(),
        list_sha256: list_sha256.to_owned(),
        calibration,
        calibration_source,
        stats: stats_by_cycle(&rows, |r| Some(r.error_pct)),
        rows,
        cv_stats,
        variant_stats,
        other_rows: list.other_rows,
        unreadable: list.unreadable.clone(),
    })
}

/// The columns of `certify.csv`.
pub const CSV_COLUMNS: [&str; 20] = [
    "vehicle_id",
    "make",
    "model",
    "configuration",
    "drive_system",
    "cycle",
    "list_rows",
    "epa_result",
    "epa_unit",
    "epa_wh_per_km_ac",
    "evld_wh_per_km_ac",
    "error_pct",
    "cv_error_pct",
    "variant_of",
    "variant_error_pct",
    "flag",
    "flag_reason",
    "rated_power_kw",
    "test_weight_kg",
    "road_share_of_ac",
];

impl ListCertification {
    /// `certify.csv`: one row per configuration × cycle.
    ///
    /// # Errors
    /// Never in practice (a CSV record of the wrong length).
    pub fn csv(&self) -> Result<Vec<u8>> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(CSV_COLUMNS).map_err(csv_error)?;
        let num = |v: f64, digits: usize| if v.is_finite() { format!("{v:.digits$}") } else { String::new() };
        let opt = |v: Option<f64>| v.map_or_else(String::new, |v| num(v, 2));
        for r in &self.rows {
            let list_rows: Vec<String> = r.rows.iter().map(ToString::to_string).collect();
            w.write_record([
                r.vehicle_id.clone(),
                r.make.clone(),
                r.model.clone(),
                r.configuration.clone(),
                r.drive_system.clone(),
                r.cycle.code().to_owned(),
                list_rows.join(" "),
                num(r.epa_result, 2),
                r.epa_unit.clone(),
                num(r.epa_wh_per_km_ac, 2),
                num(r.evld_wh_per_km_ac, 2),
                num(r.error_pct, 2),
                opt(r.cv_error_pct),
                r.variant_of.clone().unwrap_or_default(),
                opt(r.variant_error_pct),
                r.flags.join(";"),
                r.flag_reasons.join("; "),
                num(r.rated_power_kw, 1),
                num(r.test_weight_kg, 1),
                num(r.road_share_of_ac, 4),
            ])
            .map_err(csv_error)?;
        }
        w.into_inner().map_err(|e| crate::Error::Invalid(format!("writing certify.csv: {e}")))
    }

    /// `certify.json`: the calibration, the statistics and every row.
    ///
    /// # Errors
    /// Serialising (never in practice).
    pub fn json(&self) -> Result<Vec<u8>> {
        let stats = |s: &Option<Vec<(EpaCycle, CycleStats)>>| {
            s.as_ref()
                .map(|v| v.iter().map(|(c, s)| (c.code(), *s)).collect::<std::collections::BTreeMap<_, _>>())
        };
        let value = serde_json::json!({
            "procedure": "SAE J1634 approximated: one charge-depleting run of UDDS and of HWFET; AC = energy from the cells / the wall-to-battery efficiency; MPGe at 33.705 kWh per gallon",
            "list": self.list.display().to_string(),
            "list_sha256": self.list_sha256,
            "calibration": self.calibration,
            "calibration_source": self.calibration_source,
            "stats": stats(&Some(self.stats.clone())),
            "cross_validated_stats": stats(&self.cv_stats),
            "variant_stats": stats(&self.variant_stats),
            "stats_by_drive_system": self.stats_by_drive_system().into_iter().map(|(d, v)| (d, stats(&Some(v)))).collect::<std::collections::BTreeMap<_, _>>(),
            "other_rows": self.other_rows,
            "unreadable": self.unreadable,
            "rows": self.rows,
        });
        Ok(serde_json::to_vec_pretty(&value)?)
    }
}

impl ListCertification {
    /// The files a list run writes under `out`: certify.csv, certify.json and (with
    /// `report`) the report page; the list itself is protected from being overwritten.
    ///
    /// # Errors
    /// When a file or figure cannot be made.
    pub fn outputs(&self, out: &Path, report: bool) -> Result<evld_io::OutputSet<'static>> {
        let mut set = evld_io::OutputSet::new();
        set.protect(&self.list);
        set.add(out.join("certify.csv"), self.csv()?);
        set.add(out.join("certify.json"), self.json()?);
        if report {
            let files = evld_report::certify_report(&self.report())
                .map_err(|e| crate::Error::Invalid(format!("drawing the certify report: {e}")))?;
            for (name, bytes) in files {
                set.add(out.join(name), bytes);
            }
        }
        Ok(set)
    }
}

impl ListCertification {
    /// The statistics per drive system (`Drive System Description`) and cycle: every car runs
    /// with one machine, and these show what that leaves.
    pub fn stats_by_drive_system(&self) -> Vec<(String, Vec<(EpaCycle, CycleStats)>)> {
        let mut drives: Vec<String> =
            self.rows.iter().filter(|r| r.counts()).map(|r| r.drive_system.clone()).collect();
        drives.sort();
        drives.dedup();
        drives
            .into_iter()
            .map(|d| {
                let rows: Vec<CertifyRow> =
                    self.rows.iter().filter(|r| r.drive_system == d).cloned().collect();
                let stats = stats_by_cycle(&rows, |r| Some(r.error_pct));
                (d, stats)
            })
            .collect()
    }
}
