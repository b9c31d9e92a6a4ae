//! The list's report page ([`evld_report::certify_report`]) from a list run: its verdict
//! against the figures the issue holds the bundled calibration to, the points per cycle, the
//! statistics and the flagged results.

use super::fleet::CycleStats;
use super::list::ListCertification;
use super::text::{STATS_HEADER, stats_cells};
use evld_io::EpaCycle;
use evld_report::{Caveat, CertifyReport, CycleResults, Table, Verdict};

/// The bounds the issue holds a list run to: median |error| ≤ 5 %, ≥ 80 % within ±10 %,
/// |bias| ≤ 2 % per cycle.
fn meets(s: &CycleStats) -> bool {
    s.median_abs_error_pct <= 5.0 && s.within_10_pct >= 80.0 && s.bias_pct.abs() <= 2.0
}

fn cycle_name(c: EpaCycle) -> &'static str {
    match c {
        EpaCycle::Udds => "UDDS",
        EpaCycle::Highway => "Highway",
    }
}

impl ListCertification {
    /// The report page's content.
    pub fn report(&self) -> CertifyReport {
        let name = self
            .list
            .file_name()
            .map_or_else(|| self.list.display().to_string(), |n| n.to_string_lossy().into_owned());
        let per_cycle: Vec<String> = self
            .stats
            .iter()
            .map(|(c, s)| {
                format!(
                    "{} median |error| {:.2} % ({} results, bias {:+.2} %, {:.0} % within ±10 %)",
                    cycle_name(*c),
                    s.median_abs_error_pct,
                    s.count,
                    s.bias_pct,
                    s.within_10_pct
                )
            })
            .collect();
        let all_meet = self.stats.iter().all(|(_, s)| meets(s));
        let headline = format!(
            "{} against EPA's results: {}{}.",
            name,
            per_cycle.join("; "),
            if all_meet { "" } else { " — outside the median 5 % / 80 % within 10 % / bias 2 % bounds" }
        );
        let c = self.calibration;
        let facts = vec![
            ("calibration".to_owned(), self.calibration_source.clone()),
            ("accessory load [W]".to_owned(), format!("{:.0}", c.accessory_power_w)),
            (
                "wall-to-battery efficiency [%]".to_owned(),
                format!("{:.2}", 100.0 * c.charger_efficiency_frac),
            ),
            ("motor-loss scale [-]".to_owned(), format!("{:.3}", c.motor_loss_scale)),
            (
                "results counted / flagged".to_owned(),
                format!(
                    "{} / {}",
                    self.rows.iter().filter(|r| r.counts()).count(),
                    self.rows.iter().filter(|r| !r.counts()).count()
                ),
            ),
        ];
        let mut caveats = Vec::new();
        if self.cv_stats.is_none() {
            caveats.push(Caveat {
                text: "These errors are in-sample where the list is the one the calibration was fitted on (the bundled calibration: the 2022 development list).".to_owned(),
                action: "run with --calibrate for leave-one-car-out errors, the figure a new car can expect".to_owned(),
            });
        }
        let flagged = self.rows.iter().filter(|r| !r.counts()).count();
        if flagged > 0 {
            caveats.push(Caveat {
                text: format!(
                    "{flagged} results are flagged and not counted (the table below says why each)."
                ),
                action: String::new(),
            });
        }
        let cycles = self
            .stats
            .iter()
            .map(|(cycle, _)| {
                let rows: Vec<_> = self.rows.iter().filter(|r| r.cycle == *cycle && r.counts()).collect();
                CycleResults {
                    name: cycle_name(*cycle).to_owned(),
                    points: rows.iter().map(|r| (r.epa_wh_per_km_ac, r.evld_wh_per_km_ac)).collect(),
                    errors_pct: rows.iter().map(|r| r.error_pct).collect(),
                }
            })
            .collect();
        let flagged_points = self
            .rows
            .iter()
            .filter(|r| !r.counts() && r.epa_wh_per_km_ac.is_finite() && r.evld_wh_per_km_ac.is_finite())
            .map(|r| (r.epa_wh_per_km_ac, r.evld_wh_per_km_ac))
            .collect();
        let mut stats =
            Table::new("Errors (evld − EPA)/EPA of the counted results, per cycle", &STATS_HEADER);
        stats.rows = self.stats_rows();
        let mut header = STATS_HEADER;
        header[0] = "drive system";
        let mut by_drive = Table::new(
            "Errors per drive system (every car runs with one generic machine: docs/model.md)",
            &header,
        );
        for (drive, stats) in self.stats_by_drive_system() {
            by_drive.rows.extend(
                stats.iter().filter(|(_, s)| s.count > 0).map(|(cycle, s)| stats_cells(&drive, *cycle, s)),
            );
        }
        let mut flags = Table::new(
            "Flagged results (not counted)",
            &["vehicle", "configuration", "cycle", "flag", "why"],
        );
        for r in self.rows.iter().filter(|r| !r.counts()) {
            flags.rows.push(vec![
                format!("{} {} ({})", r.make, r.model, r.vehicle_id),
                r.configuration.clone(),
                r.cycle.code().to_owned(),
                r.flags.join(", "),
                r.flag_reasons.join("; "),
            ]);
        }
        CertifyReport {
            title: format!("evld certify: {name}"),
            verdict: Verdict { headline, facts, table: None, caveats },
            cycles,
            flagged: flagged_points,
            stats,
            by_drive,
            flags,
        }
    }
}
