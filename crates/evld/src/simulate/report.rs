//! The simulate report's content (tables in display units, figures' data).

use super::inputs::SimInputs;
use super::summary::{summary_columns, table_5_rows};
use crate::text::file_name;
use evld_io::units::radps_to_rpm;
use evld_io::units::{frac_to_pct, j_to_wh, mps_to_kmh};
use evld_report::{EnergyBudget, Field, SimSeries, SimulateReport, Table};
use evld_sim::{
    DriverModel, EnergyBreakdown, FeedForward, Mode, SimTrace, StepRecord, Summary, TraceCheck, TraceMiss,
    motor_efficiency_frac, thesis_efficiency_frac,
};

/// The most samples the report's figures draw from (a WLTC run has 1801: all of them).
const MAX_DRAWN_SAMPLES: usize = 20_000;

/// The simulate report's content, in display units.
pub(crate) fn report(
    inputs: &SimInputs,
    trace: &SimTrace,
    summary: &Summary,
    check: &TraceCheck,
    figures: &super::RunFigures,
    coverage: &evld_sim::LossCoverage,
) -> SimulateReport {
    let mut header = Table::new("Inputs and settings", &["item", "value"]);
    let l = &inputs.motor.losses;
    for (k, v) in [
        (
            "model",
            format!(
                "EV Model {} ({})",
                inputs.settings.driver.number(),
                match inputs.settings.driver {
                    DriverModel::Pedal => "PID output is a pedal in % of full torque",
                    DriverModel::Force => "PID output is the tractive force",
                }
            ),
        ),
        (
            "mode",
            match inputs.settings.mode {
                Mode::Physics => "physics (evld's default)".to_owned(),
                Mode::Thesis => "the printed thesis program (--thesis)".to_owned(),
            },
        ),
        (
            "feed-forward",
            match inputs.settings.feed_forward {
                FeedForward::RoadLoad => "road load C0 + C1·v + C2·v² (the thesis)".to_owned(),
                FeedForward::RoadLoadAndInertia => {
                    "road load + m_tot·Δv_ref/Δt (--feed-forward road-load-inertia)".to_owned()
                }
            },
        ),
        (
            "cycle",
            format!(
                "{} ({} samples, {:.0} s)",
                file_name(&inputs.cycle_path),
                inputs.cycle.len(),
                inputs.cycle.duration_s()
            ),
        ),
        ("vehicle", file_name(&inputs.vehicle_path)),
        ("motor", inputs.motor_line().trim_start_matches("motor: ").to_owned()),
        ("losses", format!("{} (source: {})", l.describe(), inputs.losses_source)),
        (
            "losses outside their points",
            if coverage.outside_s > 0.0 {
                super::coverage_line(coverage, inputs.losses_source)
                    .split_once(": ")
                    .map_or_else(String::new, |(_, rest)| rest.to_owned())
            } else {
                "none".to_owned()
            },
        ),
        ("driver", inputs.gains_line().trim_start_matches("driver: ").to_owned()),
        ("evld version", env!("CARGO_PKG_VERSION").to_owned()),
    ] {
        header.row(vec![k.to_owned(), v]);
    }
    if let Some(fit) = &inputs.fit {
        header.row(vec!["fit (calibrate's verdict)".to_owned(), fit.line()]);
    }
    if let Some(w) = inputs.winding {
        header.row(vec![
            "winding temperature".to_owned(),
            format!(
                "{} °C; the map's {} °C: copper terms × {:.4}",
                w.temp_c, w.map_temp_c, w.resistance_ratio
            ),
        ]);
    }
    let title = if inputs.thesis_setup { "Summary beside the thesis's Table 5" } else { "Summary" };
    let mut table = Table::new(title, summary_columns(inputs.thesis_setup));
    for row in table_5_rows(
        summary,
        inputs.settings.driver,
        inputs.thesis_setup,
        inputs.motor.losses.is_split(),
        check.moved(),
    ) {
        table.row(row);
    }
    let all: Vec<StepRecord> = trace.steps().collect();
    // The energy drawn before each sample (trace.csv's battery_energy_wh), from every sample.
    let energy_wh: Vec<f64> = trace.running_integral(|s| s.battery_power_w).map(j_to_wh).collect();
    // A long cycle is drawn from every k-th sample (and every limited one, and the last), at
    // most about MAX_DRAWN_SAMPLES: the figures stay readable and their files small; said so.
    let stride = all.len().div_ceil(MAX_DRAWN_SAMPLES).max(1);
    let keep: Vec<usize> = (0..all.len())
        .filter(|&i| i % stride == 0 || all[i].limit.flag() != 0 || i + 1 == all.len())
        .collect();
    if stride > 1 {
        header.row(vec![
            "figures".to_owned(),
            format!(
                "drawn from {} of the {} samples (one in every {stride}, every limited one and the last); trace.csv has them all",
                keep.len(),
                all.len()
            ),
        ]);
    }
    let steps: Vec<StepRecord> = keep.iter().map(|&i| all[i]).collect();
    let series = SimSeries {
        time_s: steps.iter().map(|s| s.time_s).collect(),
        reference_kmh: steps.iter().map(|s| mps_to_kmh(s.reference_speed_mps)).collect(),
        speed_kmh: steps.iter().map(|s| mps_to_kmh(s.speed_mps)).collect(),
        limit_flag: steps.iter().map(|s| s.limit.flag()).collect(),
        applied_force_n: steps.iter().map(|s| s.applied_force_n).collect(),
        traction_limit_n: steps.iter().map(|s| s.traction_limit_n).collect(),
        braking_limit_n: steps.iter().map(|s| s.braking_limit_n).collect(),
        shaft_rpm: steps.iter().map(|s| radps_to_rpm(s.shaft_speed_radps)).collect(),
        torque_nm: steps.iter().map(|s| s.torque_nm).collect(),
        motor_power_kw: steps.iter().map(|s| s.mechanical_power_w / 1000.0).collect(),
        battery_power_kw: steps.iter().map(|s| s.battery_power_w / 1000.0).collect(),
        efficiency_pct: steps.iter().map(|s| s.efficiency_frac.map(frac_to_pct)).collect(),
        copper_loss_w: steps.iter().map(|s| s.losses.copper_w).collect(),
        iron_loss_w: steps.iter().map(|s| s.losses.iron_w).collect(),
        total_loss_w: steps.iter().map(|s| s.losses.total_w).collect(),
        speed_error_kmh: steps.iter().map(|s| mps_to_kmh(s.speed_error_mps)).collect(),
        soc_pct: steps.iter().map(|s| frac_to_pct(s.soc_frac)).collect(),
        battery_energy_wh: keep.iter().map(|&i| energy_wh[i]).collect(),
    };
    // The limit lines as drawn: the trace's own (they are the thesis's in --thesis mode).
    let mut lines: Vec<(f64, f64, f64)> = steps
        .iter()
        .map(|s| (radps_to_rpm(s.shaft_speed_radps), s.torque_limit_line_nm, s.power_limit_line_w / 1000.0))
        .collect();
    lines.sort_by(|a, b| a.0.total_cmp(&b.0));
    lines.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-9);
    let breakdown = EnergyBreakdown::of(trace);
    SimulateReport {
        verdict: super::verdict::verdict(inputs, summary, figures, &breakdown, check, coverage),
        losses_split: inputs.motor.losses.is_split(),
        mirrored_quadrant: inputs.mirrored_quadrant.map(str::to_owned),
        trace: trace_table(check),
        title: format!(
            "EV Model {} on {}, {}",
            inputs.settings.driver.number(),
            inputs.cycle.name(),
            inputs.motor_name
        ),
        header,
        summary: table,
        series,
        torque_limit: lines.iter().map(|l| (l.0, l.1)).collect(),
        power_limit: lines.iter().map(|l| (l.0, l.2)).collect(),
        envelope: inputs
            .motor
            .envelope
            .shaft_speed_radps()
            .iter()
            .zip(inputs.motor.envelope.max_torque_nm())
            .map(|(&w, &t)| (radps_to_rpm(w), t))
            .collect(),
        efficiency_field: efficiency_field(inputs),
        energy: energy_budget(&breakdown),
    }
}

/// The motor's efficiency [%] with the run's losses and the mode's definition.
fn efficiency_field(inputs: &SimInputs) -> Field {
    let efficiency = match inputs.settings.mode {
        Mode::Physics => motor_efficiency_frac,
        Mode::Thesis => thesis_efficiency_frac,
    };
    crate::text::efficiency_field(&inputs.motor.envelope, efficiency, |t, w| {
        inputs.motor.losses.total_w(t, w)
    })
}

/// The library's energy breakdown in Wh.
fn energy_budget(e: &EnergyBreakdown) -> EnergyBudget {
    EnergyBudget {
        wheel_traction_wh: j_to_wh(e.wheel_traction_j),
        wheel_braking_wh: j_to_wh(e.wheel_braking_j),
        shaft_work_wh: j_to_wh(e.shaft_work_j),
        motoring_shaft_wh: j_to_wh(e.motoring_shaft_j),
        generating_shaft_wh: j_to_wh(e.generating_shaft_j),
        transmission_loss_wh: j_to_wh(e.transmission_loss_j()),
        motoring_loss_wh: j_to_wh(e.motoring_loss_j),
        generating_loss_wh: j_to_wh(e.generating_loss_j),
        idle_loss_wh: j_to_wh(e.idle_loss_j),
        base_loss_wh: j_to_wh(e.base_loss_j),
        copper_loss_wh: j_to_wh(e.copper_loss_j),
        iron_loss_wh: j_to_wh(e.iron_loss_j),
        windage_loss_wh: j_to_wh(e.windage_loss_j),
        other_loss_wh: j_to_wh(e.other_loss_j),
        battery_drawn_wh: j_to_wh(e.battery_drawn_j),
        battery_regenerated_wh: j_to_wh(e.battery_regenerated_j),
    }
}

/// The trace-miss figures against their tolerances.
fn trace_table(c: &TraceCheck) -> Table {
    let t = &c.tolerances;
    let misses = c.misses();
    let verdict = |miss: TraceMiss| if misses.contains(&miss) { "missed" } else { "within" };
    let mut table = Table::new(
        "Trace-miss checks (distance, and time off the reference outside limited steps)",
        &["check", "value", "tolerance", "verdict"],
    );
    table.row(vec![
        "distance driven against the cycle's [km]".into(),
        format!(
            "{:.3} of {:.3} ({:+.2} %)",
            c.distance_m / 1000.0,
            c.cycle_distance_m / 1000.0,
            100.0 * c.distance_error_frac
        ),
        format!("±{:.1} %", 100.0 * t.distance_frac),
        verdict(TraceMiss::Distance).into(),
    ]);
    table.row(vec![
        format!(
            "time more than {:.1} km/h off, outside limits [s]",
            evld_sim::units::mps_to_kmh(t.speed_mps)
        ),
        format!(
            "{:.0} of {:.0} ({:.1} %)",
            c.time_off_trace_s,
            c.unlimited_time_s,
            100.0 * c.time_off_trace_frac()
        ),
        format!("{:.1} %", 100.0 * t.time_off_frac),
        verdict(TraceMiss::TimeOffTrace).into(),
    ]);
    table.row(vec![
        "largest speed error [m/s]".into(),
        format!("{:.2}", c.max_speed_error_mps),
        String::new(),
        String::new(),
    ]);
    table.row(vec![
        "battery".into(),
        c.battery_empty_at_s.map_or_else(|| "never empty".to_owned(), |s| format!("empty at t = {s:.0} s")),
        String::new(),
        String::new(),
    ]);
    table
}
