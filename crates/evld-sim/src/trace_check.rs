//! Did the run drive the cycle? The trace-miss figures of a run (after FASTSim's trace-miss
//! tolerances): the distance against the cycle's, the largest speed error, the time spent
//! off the reference where the motor was not at a limit; and when the battery ran empty.

use crate::limit::Limit;
use crate::settings::FeedForward;
use crate::trace::{SimTrace, StepRecord};
use serde::Serialize;

/// When a run counts as missing its trace.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceTolerances {
    /// Largest |distance driven − the cycle's| / the cycle's [fraction] (default 1 %).
    pub distance_frac: f64,
    /// A sample is off the trace when |v_ref − v| exceeds this [m/s] (default 2 km/h).
    pub speed_mps: f64,
    /// Largest share of the time outside limited steps spent off the trace [fraction]
    /// (default 5 %).
    pub time_off_frac: f64,
}

impl Default for TraceTolerances {
    fn default() -> Self {
        Self { distance_frac: 0.01, speed_mps: crate::units::kmh_to_mps(2.0), time_off_frac: 0.05 }
    }
}

/// The trace-miss figures of one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceCheck {
    /// The tolerances checked against.
    pub tolerances: TraceTolerances,
    /// The cycle's distance, trapezoid rule over its reference speeds [m].
    pub cycle_distance_m: f64,
    /// The distance driven, Σ v̄·Δt [m].
    pub distance_m: f64,
    /// (distance driven − the cycle's) / the cycle's [fraction]: negative when short.
    pub distance_error_frac: f64,
    /// Largest |v_ref − v| over all samples [m/s].
    pub max_speed_error_mps: f64,
    /// Time outside limited steps [s].
    pub unlimited_time_s: f64,
    /// Time outside limited steps with |v_ref − v| above the speed tolerance [s].
    pub time_off_trace_s: f64,
    /// The first sample whose state of charge is below 0 [s], if any.
    pub battery_empty_at_s: Option<f64>,
    /// Whether the driver's feed-forward was the road load alone (the lag the hint explains).
    pub road_load_feed_forward: bool,
    /// Time the battery could not deliver the power asked of it (its V²/(4R) exceeded) [s].
    pub undeliverable_s: f64,
}

/// A run that drove less than this fraction of its cycle's distance did not move the car: it
/// has no consumption (energy over a distance near 0 is no figure).
pub const MIN_MOVED_FRAC: f64 = 0.01;

/// What went wrong with a run's trace, one item per tolerance broken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TraceMiss {
    /// The distance differs from the cycle's by more than the tolerance.
    Distance,
    /// The time off the trace outside limited steps exceeds its share.
    TimeOffTrace,
}

impl TraceMiss {
    /// Its short name in the CSV tables (consumption.csv, sweep.csv, summary.csv):
    /// `distance`, `time_off`.
    pub fn short_name(self) -> &'static str {
        match self {
            Self::Distance => "distance",
            Self::TimeOffTrace => "time_off",
        }
    }
}

impl TraceCheck {
    /// The trace-miss figures of `trace` against `tolerances`. Each sample's time weight is
    /// its step to the next sample, as for the energies.
    pub fn of(trace: &SimTrace, tolerances: TraceTolerances) -> Self {
        let cycle_distance_m = trace.reference_distance_m();
        let time_if = |on: bool| if on { 1.0 } else { 0.0 };
        let [distance_m, undeliverable_s, unlimited_time_s, time_off_trace_s] =
            trace.integrals(|x: &StepRecord| {
                let unlimited = x.limit == Limit::None;
                [
                    x.step_mean_speed_mps,
                    time_if(!x.battery_deliverable),
                    time_if(unlimited),
                    time_if(unlimited && x.speed_error_mps.abs() > tolerances.speed_mps),
                ]
            });
        let max_speed_error_mps = trace.records().iter().fold(0.0_f64, |m, x| m.max(x.speed_error_mps.abs()));
        let distance_error_frac =
            if cycle_distance_m > 0.0 { (distance_m - cycle_distance_m) / cycle_distance_m } else { 0.0 };
        Self {
            tolerances,
            cycle_distance_m,
            distance_m,
            distance_error_frac,
            max_speed_error_mps,
            unlimited_time_s,
            time_off_trace_s,
            battery_empty_at_s: trace.records().iter().find(|x| x.soc_frac < 0.0).map(|x| x.time_s),
            road_load_feed_forward: trace.settings().feed_forward == FeedForward::RoadLoad,
            undeliverable_s,
        }
    }

    /// Whether the run moved the car: it drove at least [`MIN_MOVED_FRAC`] of the cycle's
    /// distance (a car of absurd mass or road load, or a motor geared to nothing, does not).
    pub fn moved(&self) -> bool {
        self.distance_m >= MIN_MOVED_FRAC * self.cycle_distance_m && self.distance_m > 0.0
    }

    /// Why the run has no consumption, when it did not move the car.
    pub fn not_moved_text(&self) -> Option<String> {
        (!self.moved()).then(|| {
            format!(
                "the car drove {:.3} km of the cycle's {:.3} km (below {:.0} %): it did not move, and has no consumption",
                self.distance_m / 1000.0,
                self.cycle_distance_m / 1000.0,
                100.0 * MIN_MOVED_FRAC
            )
        })
    }

    /// Share of the time outside limited steps spent off the trace [fraction].
    pub fn time_off_trace_frac(&self) -> f64 {
        if self.unlimited_time_s > 0.0 { self.time_off_trace_s / self.unlimited_time_s } else { 0.0 }
    }

    /// The tolerances this run breaks (empty: it drove the cycle).
    pub fn misses(&self) -> Vec<TraceMiss> {
        let mut out = Vec::new();
        if self.distance_error_frac.abs() > self.tolerances.distance_frac {
            out.push(TraceMiss::Distance);
        }
        if self.time_off_trace_frac() > self.tolerances.time_off_frac {
            out.push(TraceMiss::TimeOffTrace);
        }
        out
    }

    /// One sentence per tolerance broken, naming the figures.
    pub fn describe(&self, miss: TraceMiss) -> String {
        let t = &self.tolerances;
        match miss {
            TraceMiss::Distance => format!(
                "drove {:.3} km of the cycle's {:.3} km ({:+.2} %, tolerance ±{:.1} %)",
                self.distance_m / 1000.0,
                self.cycle_distance_m / 1000.0,
                100.0 * self.distance_error_frac,
                100.0 * t.distance_frac
            ),
            TraceMiss::TimeOffTrace => format!(
                "more than {:.1} km/h off the reference for {:.0} s, {:.1} % of the {:.0} s outside the motor's limits (tolerance {:.1} %); largest speed error {:.2} m/s{}",
                crate::units::mps_to_kmh(t.speed_mps),
                self.time_off_trace_s,
                100.0 * self.time_off_trace_frac(),
                self.unlimited_time_s,
                100.0 * t.time_off_frac,
                self.max_speed_error_mps,
                if self.road_load_feed_forward {
                    " (a PID with the road-load feed-forward lags the reference by about a sample when it accelerates: --feed-forward road-load-inertia or --gains tune follows closer)"
                } else {
                    ""
                }
            ),
        }
    }
}
