//! The simulate report's verdict: consumption, range, the motor's efficiency over the cycle,
//! whether the run drove the cycle (why not, and what to do) and where its losses came from.

use super::inputs::SimInputs;
use evld_io::units::{frac_to_pct, j_to_wh};
use evld_report::{Caveat, Verdict};
use evld_sim::{EnergyBreakdown, LossCoverage, Summary, TraceCheck, TraceMiss};

/// What to do about a missed trace.
fn remedy(miss: TraceMiss, check: &TraceCheck) -> &'static str {
    match miss {
        TraceMiss::Distance => {
            "a car this motor can pull (`--vehicle` with another gear ratio or mass), or a gentler cycle; the steps at the motor's limit are flagged in the speed figure"
        }
        TraceMiss::TimeOffTrace if check.road_load_feed_forward => {
            "`--feed-forward road-load-inertia` or `--gains tune` (evld tune) follow the reference closer"
        }
        TraceMiss::TimeOffTrace => "`--gains tune` (evld tune) finds gains for this car and motor",
    }
}

/// The verdict of one run.
pub(crate) fn verdict(
    inputs: &SimInputs,
    summary: &Summary,
    figures: &super::RunFigures,
    energy: &EnergyBreakdown,
    check: &TraceCheck,
    coverage: &LossCoverage,
) -> Verdict {
    let (km, consumption_wh_per_km) = (figures.distance_km, figures.consumption_wh_per_km);
    let misses = check.misses();
    let percent = |x: Option<f64>| x.map_or_else(|| "—".to_owned(), |f| format!("{:.1} %", frac_to_pct(f)));
    let range = figures.range_km.map_or_else(|| "—".to_owned(), |r| format!("{r:.0} km"));
    let headline = format!(
        "{}: {consumption_wh_per_km:.1} Wh/km over {km:.2} km, range {range}; the motor's efficiency over the cycle {} motoring, {} generating.",
        if misses.is_empty() { "Drove the cycle" } else { "Missed the cycle's trace" },
        percent(energy.motoring_efficiency_frac()),
        percent(energy.generating_efficiency_frac()),
    );
    let mut facts = vec![
        ("consumption [Wh/km]".to_owned(), format!("{consumption_wh_per_km:.2}")),
        ("battery energy, net [Wh]".to_owned(), format!("{:.1}", j_to_wh(summary.battery_energy_j))),
        ("range on a full battery".to_owned(), range),
        (
            "motor efficiency over the cycle (energy-weighted)".to_owned(),
            format!(
                "motoring {} (shaft work / electrical input), generating {} (electrical output / shaft work)",
                percent(energy.motoring_efficiency_frac()),
                percent(energy.generating_efficiency_frac())
            ),
        ),
        (
            "distance against the cycle's".to_owned(),
            format!(
                "{:.3} of {:.3} km ({:+.2} %)",
                check.distance_m / 1000.0,
                check.cycle_distance_m / 1000.0,
                100.0 * check.distance_error_frac
            ),
        ),
        (
            "trace".to_owned(),
            if misses.is_empty() {
                format!(
                    "followed within the tolerances (largest speed error {:.2} m/s)",
                    check.max_speed_error_mps
                )
            } else {
                "missed (see the caveats)".to_owned()
            },
        ),
        (
            "losses".to_owned(),
            format!("{} (source: {})", inputs.motor.losses.describe(), inputs.losses_source),
        ),
    ];
    if let Some(fit) = &inputs.fit {
        // The fit's quality, carried forward: the run's losses are no better than it.
        facts.push((
            "the fit the losses come from".to_owned(),
            format!("calibrate's verdict: {}", fit.line()),
        ));
    }
    facts.push(
        (
            "what consumption counts".to_owned(),
            format!(
                "the net energy at the battery's terminals: the motor's input plus the accessories' {:.1} Wh; beyond it the battery's internal loss {:.1} Wh (the cells give {:.1} Wh) and the charger (AC at the wall {:.1} Wh, {:.2} Wh/km); braking work the friction brakes took, not regenerated: {:.1} Wh; work against the grade: {:.1} Wh",
                j_to_wh(summary.accessory_energy_j),
                j_to_wh(summary.battery_internal_loss_j),
                j_to_wh(summary.cells_energy_j),
                j_to_wh(summary.ac_energy_j),
                j_to_wh(summary.ac_consumption_j_per_m) * 1000.0,
                j_to_wh(summary.friction_brake_energy_j),
                j_to_wh(summary.grade_energy_j),
            ),
        ),
    );
    let mut caveats: Vec<Caveat> = misses
        .into_iter()
        .map(|m| {
            Caveat::new(format!("the run misses the cycle's trace: {}", check.describe(m)), remedy(m, check))
        })
        .collect();
    caveats.extend(inputs.warnings.iter().filter(|w| !w.is_note()).map(|w| Caveat::new(w.text.clone(), "")));
    if let Some(t) = check.battery_empty_at_s {
        caveats.push(Caveat::new(
            format!("battery empty at t = {t:.0} s: the figures after it assume a battery that cannot be"),
            "a larger battery in --vehicle, or a shorter cycle",
        ));
    }
    if coverage.outside_s > 0.0 {
        caveats.push(Caveat::new(
            super::coverage_line(coverage, inputs.losses_source),
            if inputs.losses_source == "map" {
                "a map measured over the torques the cycle uses, or a fitted model (evld calibrate) whose report shows where it is extrapolated"
            } else {
                "a map measured over the torques and speeds the cycle uses, refitted; the fit's report shows where the model is extrapolated"
            },
        ));
    }
    if summary.limited_steps > 0 {
        caveats.push(Caveat::new(
            format!(
                "{} steps at the motor's limit ({} traction, {} braking): there the force is the motor's, not the driver's",
                summary.limited_steps, summary.traction_limited_steps, summary.braking_limited_steps
            ),
            "flagged in the speed figure; a stronger motor or a longer gear ratio if they matter",
        ));
    }
    Verdict { headline, facts, table: None, caveats }
}
