//! A run's figures in output units, computed once from its summary and trace check — the
//! consumption, distance, range, battery and regenerated energy, steps and time at the motor's
//! limit, final state of charge and the trace's misses — for every place that shows a run:
//! a sweep's points, the batches' rows, `--cycle all`'s table and the verdict.

use evld_sim::units::{frac_to_pct, j_to_wh};
use evld_sim::{SimTrace, Summary, TraceCheck, TraceMiss};

/// One run's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFigures {
    /// Consumption from the battery [Wh/km].
    pub consumption_wh_per_km: f64,
    /// Battery energy [Wh].
    pub battery_energy_wh: f64,
    /// Regenerated energy [Wh].
    pub regenerated_energy_wh: f64,
    /// Distance driven [km].
    pub distance_km: f64,
    /// Range on this cycle [km], when the battery's capacity is known.
    pub range_km: Option<f64>,
    /// Steps at the motor's limit.
    pub limited_steps: usize,
    /// Time at the motor's limit [s].
    pub time_at_limit_s: f64,
    /// Final state of charge [%].
    pub final_soc_pct: f64,
    /// The trace's misses (`distance`, `time_off`), in the check's order.
    pub trace_misses: Vec<&'static str>,
}

/// A summary's energies, distance and state of charge in output units: the one conversion
/// [`RunFigures`] and the summary's rows (console, summary.json) share.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SummaryUnits {
    pub consumption_wh_per_km: f64,
    pub battery_energy_wh: f64,
    pub regenerated_energy_wh: f64,
    pub distance_km: f64,
    pub range_km: Option<f64>,
    pub final_soc_pct: f64,
}

impl SummaryUnits {
    /// `summary` in output units.
    pub(crate) fn of(summary: &Summary) -> Self {
        Self {
            consumption_wh_per_km: j_to_wh(summary.consumption_j_per_m) * 1000.0,
            battery_energy_wh: j_to_wh(summary.battery_energy_j),
            regenerated_energy_wh: j_to_wh(summary.regenerated_energy_j),
            distance_km: summary.distance_m / 1000.0,
            range_km: summary.range_m.map(|m| m / 1000.0),
            final_soc_pct: frac_to_pct(summary.final_soc_frac),
        }
    }
}

impl RunFigures {
    /// The figures of `trace`, whose summary and check are `summary` and `check`.
    pub fn of(trace: &SimTrace, summary: &Summary, check: &TraceCheck) -> Self {
        let time_at_limit_s = trace.integral(|r| if r.limit.flag() == 0 { 0.0 } else { 1.0 });
        let u = SummaryUnits::of(summary);
        Self {
            consumption_wh_per_km: u.consumption_wh_per_km,
            battery_energy_wh: u.battery_energy_wh,
            regenerated_energy_wh: u.regenerated_energy_wh,
            distance_km: u.distance_km,
            range_km: u.range_km,
            limited_steps: summary.limited_steps,
            time_at_limit_s,
            final_soc_pct: u.final_soc_pct,
            trace_misses: check.misses().into_iter().map(TraceMiss::short_name).collect(),
        }
    }

    /// Whether the run followed the cycle: `followed`, or `missed: distance, time_off`.
    pub fn trace_text(&self) -> String {
        if self.trace_misses.is_empty() {
            "followed".to_owned()
        } else {
            format!("missed: {}", self.trace_misses.join(", "))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use evld_sim::{
        DriveCycle, LossModel, Motor, MotorEnvelope, SimSettings, TraceTolerances, Vehicle, thesis_city_car,
    };

    #[test]
    fn the_figures_are_the_summary_in_output_units() {
        let cycle = DriveCycle::new(
            "ramp",
            (0..=60).map(f64::from).collect(),
            (0..=60).map(|t| f64::from(t.min(30)) * 0.5).collect(),
        )
        .unwrap();
        let vehicle = Vehicle::new(thesis_city_car()).unwrap();
        let envelope = MotorEnvelope::new(vec![0.0, 500.0, 1300.0], vec![150.0, 150.0, 60.0]).unwrap();
        let motor = Motor { envelope, losses: LossModel::THESIS.into() };
        let trace = evld_sim::simulate(&vehicle, &motor, &cycle, &SimSettings::default()).unwrap();
        let summary = Summary::of(&trace);
        let check = TraceCheck::of(&trace, TraceTolerances::default());
        let f = RunFigures::of(&trace, &summary, &check);
        assert!((f.distance_km * 1000.0 - summary.distance_m).abs() < 1e-9);
        assert!(
            (f.consumption_wh_per_km - summary.battery_energy_j / 3600.0 / f.distance_km).abs()
                < 1e-6 * f.consumption_wh_per_km.abs()
        );
        assert!(f.time_at_limit_s >= 0.0 && f.time_at_limit_s.is_sign_positive());
        assert_eq!(f.trace_text(), "followed");
    }
}
