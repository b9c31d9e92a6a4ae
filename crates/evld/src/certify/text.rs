//! `evld certify`'s results as the console and certify.json show them: table cells and JSON.

use super::fleet::CycleStats;
use super::list::ListCertification;
use super::{Certification, CycleFigures, mpge_of};
use crate::error::Result;
use evld_io::EpaCycle;

/// kWh per 100 miles per Wh per km (100 mi in km over 1000 Wh per kWh).
pub const KWH_100MI_PER_WH_KM: f64 = evld_io::units::M_PER_MILE / 10_000.0;

/// The one-car table's header.
pub const CAR_HEADER: [&str; 7] =
    ["cycle", "DC Wh/km", "AC Wh/km", "kWh/100 mi AC", "MPGe", "label MPGe", "off trace [s]"];

fn cycle_cells(name: &str, f: &CycleFigures) -> Vec<String> {
    let ac = f.ac_wh_per_km();
    vec![
        name.to_owned(),
        format!("{:.1}", f.dc_wh_per_km()),
        format!("{ac:.1}"),
        format!("{:.2}", ac * KWH_100MI_PER_WH_KM),
        format!("{:.1}", mpge_of(ac)),
        format!("{:.1}", mpge_of(Certification::label_wh_per_km(f))),
        format!("{:.0}", f.time_off_trace_s),
    ]
}

impl Certification {
    /// The one-car table's rows: UDDS, Highway, the combined label.
    pub fn table_rows(&self) -> Vec<Vec<String>> {
        let combined = self.combined_label_wh_per_km();
        vec![
            cycle_cells("UDDS", &self.udds),
            cycle_cells("Highway", &self.hwy),
            vec![
                "combined label".to_owned(),
                String::new(),
                format!("{combined:.1}"),
                format!("{:.2}", combined * KWH_100MI_PER_WH_KM),
                String::new(),
                format!("{:.1}", mpge_of(combined)),
                String::new(),
            ],
        ]
    }

    /// The one-car heading: the car, the procedure, its equipment (the motor's line is the
    /// caller's, second).
    pub fn heading(&self, vehicle: &evld_sim::Vehicle) -> Vec<String> {
        let e = vehicle.equipment();
        vec![
            format!(
                "{} through EPA's procedure (SAE J1634 approximated: one charge-depleting run per cycle)",
                vehicle.params().name
            ),
            format!(
                "accessories {} W; wall-to-battery efficiency {:.1} %; usable window {:.0}–{:.0} %",
                e.accessory_power_w,
                100.0 * e.charger_efficiency_frac,
                100.0 * e.usable_soc.min_frac,
                100.0 * e.usable_soc.max_frac
            ),
        ]
    }

    /// certify.json of one car.
    ///
    /// # Errors
    /// Serialising (never in practice).
    pub fn json(&self) -> Result<Vec<u8>> {
        let cycle = |f: &CycleFigures| {
            serde_json::json!({
                "dc_wh_per_km": f.dc_wh_per_km(),
                "ac_wh_per_km": f.ac_wh_per_km(),
                "mpge": mpge_of(f.ac_wh_per_km()),
                "label_mpge": mpge_of(Self::label_wh_per_km(f)),
                "figures": f,
            })
        };
        let value = serde_json::json!({
            "procedure": "SAE J1634 approximated: one charge-depleting run of UDDS and of HWFET; label = unadjusted × 0.7; combined 55 % city, 45 % highway",
            "udds": cycle(&self.udds),
            "hwy": cycle(&self.hwy),
            "combined_label_wh_per_km_ac": self.combined_label_wh_per_km(),
            "combined_label_mpge": mpge_of(self.combined_label_wh_per_km()),
            "range_km": self.range_km(),
            "charger_efficiency_frac": self.charger_efficiency_frac,
        });
        Ok(serde_json::to_vec_pretty(&value)?)
    }
}

/// The list table's header.
pub const STATS_HEADER: [&str; 8] =
    ["errors", "cycle", "results", "median |e| %", "mean |e| %", "bias %", "±5 %", "±10 %"];

/// One statistics row: its label (the set, or a drive system), the cycle, and the figures
/// in [`STATS_HEADER`]'s order.
pub fn stats_cells(label: &str, cycle: EpaCycle, s: &CycleStats) -> Vec<String> {
    vec![
        label.to_owned(),
        cycle.code().to_owned(),
        s.count.to_string(),
        format!("{:.2}", s.median_abs_error_pct),
        format!("{:.2}", s.mean_abs_error_pct),
        format!("{:+.2}", s.bias_pct),
        format!("{:.0} %", s.within_5_pct),
        format!("{:.0} %", s.within_10_pct),
    ]
}

impl ListCertification {
    /// The list's first lines: what was read and the calibration run with.
    pub fn heading(&self) -> Vec<String> {
        let c = self.calibration;
        vec![
            format!(
                "{}: {} battery-electric UDDS/Highway results in {} rows ({} flagged, left out of the statistics); {} other rows",
                self.list.display(),
                self.rows.len(),
                self.rows.iter().map(|r| r.rows.len()).sum::<usize>(),
                self.rows.iter().filter(|r| !r.counts()).count(),
                self.other_rows
            ),
            format!(
                "calibration ({}): accessories {:.0} W, wall-to-battery efficiency {:.2} %, motor-loss scale {:.3}",
                self.calibration_source,
                c.accessory_power_w,
                100.0 * c.charger_efficiency_frac,
                c.motor_loss_scale
            ),
        ]
    }

    /// The statistics table's rows: evld − EPA, then leave-one-car-out and the variants
    /// where they were run.
    pub fn stats_rows(&self) -> Vec<Vec<String>> {
        let mut rows = Vec::new();
        let mut add = |label: &str, stats: &[(EpaCycle, CycleStats)]| {
            rows.extend(stats.iter().map(|(cycle, s)| stats_cells(label, *cycle, s)));
        };
        add("evld − EPA", &self.stats);
        if let Some(cv) = &self.cv_stats {
            add("leave one car out", cv);
        }
        if let Some(v) = &self.variant_stats {
            add("variants", v);
        }
        rows
    }

    /// The provenance a saved calibration records: the command, the list and its hash.
    pub fn provenance(&self, calibrated: bool) -> String {
        let name = self
            .list
            .file_name()
            .map_or_else(|| self.list.display().to_string(), |n| n.to_string_lossy().into_owned());
        format!(
            "{} on {name} (SHA-256 {}), evld {}",
            if calibrated { "evld certify --calibrate" } else { "evld certify" },
            self.list_sha256,
            env!("CARGO_PKG_VERSION")
        )
    }
}
