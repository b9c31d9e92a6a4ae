//! `evld simulate`: run EV Model 1 or 2 over a cycle, print Table 5, write trace and summary.

use crate::cli::{EfficiencySourceArg, FeedForwardArg, ModelArg, SimulateArgs};
use crate::data::{STANDIN_MAP, THESIS_CAR, WLTC_3B, or_bundled};
use crate::text_table::TextTable;
use anyhow::{Context, Result};
use evld_io::units::radps_to_rpm;
use evld_io::units::{frac_to_pct, j_to_wh, mps_to_kmh};
use evld_io::{OutputSet, read_cycle, read_envelope, read_motor_map, read_vehicle, trace_csv};
use evld_report::{SimSeries, SimulateReport, Table};
use evld_sim::{
    DriveCycle, DriverModel, FeedForward, LossModel, Mode, Motor, MotorEnvelope, SimSettings, StepRecord,
    Summary, Vehicle, simulate,
};
use evld_sim::{SimTrace, battery_energy_with};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Everything a simulation needs, loaded and validated.
pub struct SimInputs {
    pub vehicle: Vehicle,
    pub motor: Motor,
    pub cycle: DriveCycle,
    pub settings: SimSettings,
    pub cycle_path: PathBuf,
    pub vehicle_path: PathBuf,
    pub motor_path: PathBuf,
    pub envelope_source: String,
}

impl SimInputs {
    /// Validate the parsed arguments into the simulation's inputs.
    pub fn load(args: &SimulateArgs) -> Result<Self> {
        let cycle_path = or_bundled(args.cycle.as_deref(), WLTC_3B);
        let vehicle_path = or_bundled(args.vehicle.as_deref(), THESIS_CAR);
        let motor_path = or_bundled(args.motor.as_deref(), STANDIN_MAP);
        let cycle = read_cycle(&cycle_path).context("reading the driving cycle")?;
        let vehicle = read_vehicle(&vehicle_path).context("reading the vehicle")?;
        let (envelope, envelope_source) = load_envelope(&motor_path, args.envelope.as_deref())?;
        let losses = loss_model(&args.losses)?;
        let settings = SimSettings {
            driver: match args.model {
                ModelArg::One => DriverModel::Pedal,
                ModelArg::Two => DriverModel::Force,
            },
            mode: if args.thesis { Mode::Thesis } else { Mode::Physics },
            feed_forward: match args.feed_forward {
                FeedForwardArg::RoadLoad => FeedForward::RoadLoad,
                FeedForwardArg::RoadLoadInertia => FeedForward::RoadLoadAndInertia,
            },
        };
        Ok(Self {
            vehicle,
            motor: Motor { envelope, losses },
            cycle,
            settings,
            cycle_path,
            vehicle_path,
            motor_path,
            envelope_source,
        })
    }
}

/// The envelope: `--envelope`, else the motor file's own, else the upper hull of its map.
pub fn load_envelope(motor_path: &Path, envelope: Option<&Path>) -> Result<(MotorEnvelope, String)> {
    if let Some(path) = envelope {
        let e = read_envelope(path).context("reading the torque envelope")?;
        return Ok((e, path.display().to_string()));
    }
    let map = read_motor_map(motor_path).context("reading the motor map")?;
    for w in &map.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(e) = map.envelope {
        return Ok((e, format!("{} (sheet '{}')", motor_path.display(), evld_io::ENVELOPE_SHEET)));
    }
    eprintln!(
        "note: {} has no envelope; using the upper hull of its map points (give --envelope to set one)",
        motor_path.display()
    );
    let e = MotorEnvelope::upper_hull(&map.map)
        .with_context(|| format!("{}: the map's points give no usable envelope", motor_path.display()))?;
    Ok((e, format!("upper hull of {}", motor_path.display())))
}

fn loss_model(values: &[f64]) -> Result<LossModel> {
    let [p_base_w, k_t, k_i, k_w] = values else {
        anyhow::bail!("--losses takes four numbers: P_BASE,K_T,K_I,K_W");
    };
    for (name, v) in [("P_BASE", p_base_w), ("K_T", k_t), ("K_I", k_i), ("K_W", k_w)] {
        if !(v.is_finite() && *v >= 0.0) {
            anyhow::bail!("--losses {name} = {v}: must be a finite number, 0 or above");
        }
    }
    Ok(LossModel { p_base_w: *p_base_w, k_t: *k_t, k_i: *k_i, k_w: *k_w, iron_exponent: 1.0 })
}

/// The thesis's Table 5 figures that evld can be compared with, by summary key.
pub fn thesis_table_5(driver: DriverModel) -> &'static [(&'static str, f64)] {
    match driver {
        DriverModel::Pedal => &[
            ("max_vehicle_speed_kmh", 117.1),
            ("max_pid_error_mps", 3.96),
            ("max_tractive_force_n", 2448.9),
            ("max_tractive_torque_nm", 80.874),
            ("max_battery_power_w", 30_700.0),
            ("max_motor_power_w", 28_000.0),
            ("max_copper_loss_w", 2289.2),
            ("max_iron_loss_w", 1508.6),
            ("max_total_loss_w", 2984.0),
        ],
        DriverModel::Force => &[("max_total_loss_w", 2864.7)],
    }
}

/// The summary in output units, keyed as summary.json.
pub fn summary_rows(s: &Summary) -> Vec<(&'static str, &'static str, f64)> {
    vec![
        ("max_vehicle_speed_kmh", "max vehicle speed [km/h]", mps_to_kmh(s.max_speed_mps)),
        ("max_pid_error_mps", "max PID error v_ref − v [m/s]", s.max_pid_error_mps),
        ("rms_error_unlimited_mps", "RMS error, unlimited steps [m/s]", s.rms_error_unlimited_mps),
        ("max_efficiency_pct", "max motor efficiency [%]", frac_to_pct(s.max_efficiency_frac)),
        ("max_tractive_force_n", "max tractive force [N]", s.max_tractive_force_n),
        ("max_tractive_torque_nm", "max tractive torque [N·m]", s.max_tractive_torque_nm),
        ("max_battery_power_w", "max battery power [W]", s.max_battery_power_w),
        ("max_motor_power_w", "max motor power [W]", s.max_motor_power_w),
        ("max_copper_loss_w", "max copper loss [W]", s.max_copper_loss_w),
        ("max_iron_loss_w", "max iron loss [W]", s.max_iron_loss_w),
        ("max_windage_loss_w", "max windage loss [W]", s.max_windage_loss_w),
        ("max_total_loss_w", "max total loss [W]", s.max_total_loss_w),
        ("battery_energy_wh", "battery energy [Wh]", j_to_wh(s.battery_energy_j)),
        ("regenerated_energy_wh", "regenerated energy [Wh]", j_to_wh(s.regenerated_energy_j)),
        ("distance_km", "distance [km]", s.distance_m / 1000.0),
        ("consumption_wh_per_km", "consumption [Wh/km]", j_to_wh(s.consumption_j_per_m) * 1000.0),
        ("final_soc_pct", "final state of charge [%]", frac_to_pct(s.final_soc_frac)),
    ]
}

fn format_value(v: f64) -> String {
    let a = v.abs();
    if a >= 1000.0 {
        format!("{v:.1}")
    } else if a >= 10.0 {
        format!("{v:.3}")
    } else {
        format!("{v:.4}")
    }
}

/// The summary rows with the thesis's value where Table 5 gives one.
pub fn summary_with_thesis(
    s: &Summary,
    driver: DriverModel,
) -> Vec<(&'static str, &'static str, f64, Option<f64>)> {
    let reference = thesis_table_5(driver);
    summary_rows(s)
        .into_iter()
        .map(|(key, label, value)| {
            (key, label, value, reference.iter().find(|(k, _)| *k == key).map(|(_, v)| *v))
        })
        .collect()
}

/// Print the summary table beside the thesis's Table 5.
pub fn print_table(s: &Summary, driver: DriverModel) {
    let mut t = TextTable::new(&["quantity", "evld", "thesis Table 5", "difference"]);
    for (_, label, value, thesis) in summary_with_thesis(s, driver) {
        t.row(vec![
            label.to_owned(),
            format_value(value),
            thesis.map(format_value).unwrap_or_default(),
            thesis.map(|r| format!("{:+.2} %", (value - r) / r * 100.0)).unwrap_or_default(),
        ]);
    }
    t.row(vec![
        "limited steps (traction/braking)".into(),
        format!("{}/{}", s.traction_limited_steps, s.braking_limited_steps),
        String::new(),
        String::new(),
    ]);
    if let Some(t0) = s.first_traction_limit_s {
        t.row(vec!["first traction limit [s]".into(), format!("{t0}"), String::new(), String::new()]);
    }
    crate::say!("{}", t.render().trim_end());
}

/// summary.json.
pub fn summary_json(inputs: &SimInputs, s: &Summary) -> Value {
    let mut map = serde_json::Map::new();
    map.insert("evld_version".into(), json!(env!("CARGO_PKG_VERSION")));
    for (key, _, value) in summary_rows(s) {
        map.insert(key.into(), json!(value));
    }
    map.insert("limited_steps".into(), json!(s.limited_steps));
    map.insert("traction_limited_steps".into(), json!(s.traction_limited_steps));
    map.insert("braking_limited_steps".into(), json!(s.braking_limited_steps));
    map.insert("first_traction_limit_s".into(), json!(s.first_traction_limit_s));
    map.insert("range_km".into(), json!(s.range_m.map(|r| r / 1000.0)));
    let l = &inputs.motor.losses;
    map.insert(
        "settings".into(),
        json!({
            "model": inputs.settings.driver.number(),
            "mode": match inputs.settings.mode { Mode::Physics => "physics", Mode::Thesis => "thesis" },
            "feed_forward": inputs.settings.feed_forward,
            "cycle": inputs.cycle_path.display().to_string(),
            "vehicle": inputs.vehicle_path.display().to_string(),
            "motor": inputs.motor_path.display().to_string(),
            "envelope": inputs.envelope_source,
            "losses": { "p_base_w": l.p_base_w, "k_t": l.k_t, "k_i": l.k_i, "k_w": l.k_w },
        }),
    );
    Value::Object(map)
}

/// The bundled cycles, for `--cycle all`.
const BUNDLED_CYCLES: [&str; 6] = [
    "data/cycles/wltc_class3b.csv",
    "data/cycles/wltc_class3a.csv",
    "data/cycles/nedc.csv",
    "data/cycles/udds.csv",
    "data/cycles/hwfet.csv",
    "data/cycles/us06.csv",
];

/// Battery energy with the motor map's own losses (interpolated), when the map allows it [J].
/// The motor map's own losses, interpolated; `None` when the map has too few points.
fn map_losses(inputs: &SimInputs) -> Result<Option<evld_fit::LossInterpolator>> {
    let map = evld_io::read_motor_map(&inputs.motor_path)
        .context("reading the motor map for --efficiency-from map")?;
    let loss_map = evld_fit::LossMap::from_map(&map.map, evld_fit::Quadrants::Both);
    Ok(evld_fit::LossInterpolator::new(&loss_map))
}

/// Battery energy of `trace` with the map's own losses [J].
fn map_energy_j(losses: Option<&evld_fit::LossInterpolator>, trace: &SimTrace) -> Option<f64> {
    losses.map(|i| battery_energy_with(trace, |t, w| i.loss_w(t, w)))
}

/// `--cycle all`: every bundled cycle, one consumption row each.
fn run_all(args: &SimulateArgs) -> Result<()> {
    let mut table = TextTable::new(&[
        "cycle",
        "distance [km]",
        "battery [Wh]",
        "Wh/km (model)",
        "Wh/km (map)",
        "regenerated [Wh]",
        "at limit [s]",
        "final SOC [%]",
        "range [km]",
    ]);
    let mut csv = String::from(
        "cycle,distance_km,battery_energy_wh,consumption_wh_per_km,map_consumption_wh_per_km,regenerated_energy_wh,time_at_limit_s,final_soc_pct,range_km\n",
    );
    // Vehicle, motor and map losses are read once; only the cycle changes.
    let mut first = args.clone();
    first.cycle = Some(crate::data::bundled(BUNDLED_CYCLES[0]));
    let mut inputs = SimInputs::load(&first)?;
    let losses = map_losses(&inputs)?;
    let capacity_kwh = inputs.vehicle.battery().capacity_j() / 3.6e6;
    for relative in BUNDLED_CYCLES {
        inputs.cycle_path = crate::data::bundled(relative);
        inputs.cycle = read_cycle(&inputs.cycle_path).context("reading the driving cycle")?;
        let trace = simulate(&inputs.vehicle, &inputs.motor, &inputs.cycle, &inputs.settings)
            .with_context(|| format!("simulating {}", inputs.cycle_path.display()))?;
        let s = Summary::of(&trace);
        let km = s.distance_m / 1000.0;
        let map_wh_km = map_energy_j(losses.as_ref(), &trace).map(|j| j_to_wh(j) / km);
        let at_limit_s: f64 = trace
            .limits()
            .zip(trace.step_durations_s())
            .filter(|(limit, _)| limit.flag() != 0)
            .map(|(_, dt)| dt)
            .sum();
        let consumption = j_to_wh(s.consumption_j_per_m) * 1000.0;
        let range = s.range_m.map(|r| r / 1000.0);
        table.row(vec![
            inputs.cycle.name().to_owned(),
            format!("{km:.3}"),
            format!("{:.1}", j_to_wh(s.battery_energy_j)),
            format!("{consumption:.2}"),
            map_wh_km.map_or_else(|| "—".into(), |v| format!("{v:.2}")),
            format!("{:.1}", j_to_wh(s.regenerated_energy_j)),
            format!("{at_limit_s:.0}"),
            format!("{:.2}", frac_to_pct(s.final_soc_frac)),
            range.map_or_else(|| "—".into(), |r| format!("{r:.1}")),
        ]);
        let _ = writeln!(
            csv,
            "{},{km:.6},{:.4},{consumption:.4},{},{:.4},{at_limit_s},{:.4},{}",
            inputs.cycle.name(),
            j_to_wh(s.battery_energy_j),
            map_wh_km.map_or_else(String::new, |v| format!("{v:.4}")),
            j_to_wh(s.regenerated_energy_j),
            frac_to_pct(s.final_soc_frac),
            range.map_or_else(String::new, |r| format!("{r:.4}"))
        );
    }
    crate::say!(
        "EV Model {} on every bundled cycle (range for the {capacity_kwh:.1} kWh pack of the vehicle file)",
        match args.model {
            ModelArg::One => 1,
            ModelArg::Two => 2,
        }
    );
    crate::say!("{}", table.render().trim_end());
    let mut out = OutputSet::new();
    out.add(args.out.join("consumption.csv"), csv.into_bytes());
    for p in crate::commit::commit(out)? {
        crate::say!("wrote {}", p.display());
    }
    Ok(())
}

pub fn run(args: &SimulateArgs) -> Result<()> {
    if args.cycle.as_deref().is_some_and(|c| c.as_os_str() == "all") {
        return run_all(args);
    }
    let inputs = SimInputs::load(args)?;
    let trace = simulate(&inputs.vehicle, &inputs.motor, &inputs.cycle, &inputs.settings)
        .with_context(|| format!("simulating {}", inputs.cycle_path.display()))?;
    let summary = Summary::of(&trace);
    crate::say!(
        "EV Model {} ({}) on {}: {} samples, {:.0} s",
        inputs.settings.driver.number(),
        if args.thesis { "printed thesis program" } else { "physics" },
        inputs.cycle.name(),
        inputs.cycle.len(),
        inputs.cycle.duration_s()
    );
    print_table(&summary, inputs.settings.driver);
    let map_energy = if args.efficiency_from == EfficiencySourceArg::Map {
        let e = map_energy_j(map_losses(&inputs)?.as_ref(), &trace);
        match e {
            Some(j) => crate::say!(
                "with the motor map's own losses: battery energy {:.1} Wh, {:.2} Wh/km",
                j_to_wh(j),
                j_to_wh(j) / (summary.distance_m / 1000.0)
            ),
            None => eprintln!("warning: the motor map is not laid out on speed lines: no map-based energy"),
        }
        e
    } else {
        None
    };
    let mut out = OutputSet::new();
    out.add(args.out.join("trace.csv"), trace_csv(&trace));
    let mut summary_value = summary_json(&inputs, &summary);
    if let (Some(j), Value::Object(m)) = (map_energy, &mut summary_value) {
        m.insert("battery_energy_map_wh".into(), json!(j_to_wh(j)));
    }
    let mut json = serde_json::to_vec_pretty(&summary_value)?;
    json.push(b'\n');
    out.add(args.out.join("summary.json"), json);
    if !args.no_report {
        let report = report(&inputs, &trace, &summary);
        for (name, bytes) in evld_report::simulate_report(&report).context("drawing the report")? {
            out.add(args.out.join(name), bytes);
        }
    }
    let written = crate::commit::commit(out)?;
    for path in &written {
        crate::say!("wrote {}", path.display());
    }
    if let Some(index) = written.iter().find(|p| p.ends_with("index.html")) {
        crate::say!("report: {}", index.display());
    }
    Ok(())
}

fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// The simulate report's content, in display units.
fn report(inputs: &SimInputs, trace: &SimTrace, summary: &Summary) -> SimulateReport {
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
        ("motor", file_name(&inputs.motor_path)),
        ("losses", format!("P_base = {} W, K_T = {}, K_I = {}, K_W = {}", l.p_base_w, l.k_t, l.k_i, l.k_w)),
        ("evld version", env!("CARGO_PKG_VERSION").to_owned()),
    ] {
        header.row(vec![k.to_owned(), v]);
    }
    let mut table = Table::new(
        "Summary beside the thesis's Table 5",
        &["quantity", "evld", "thesis Table 5", "difference"],
    );
    for (key, label, value, thesis) in summary_with_thesis(summary, inputs.settings.driver) {
        let _ = key;
        table.row(vec![
            label.to_owned(),
            format_value(value),
            thesis.map(format_value).unwrap_or_default(),
            thesis.map(|r| format!("{:+.2} %", (value - r) / r * 100.0)).unwrap_or_default(),
        ]);
    }
    table.row(vec![
        "limited steps (traction/braking)".into(),
        format!("{}/{}", summary.traction_limited_steps, summary.braking_limited_steps),
        String::new(),
        String::new(),
    ]);
    let steps: Vec<StepRecord> = trace.steps().collect();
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
    };
    // The limit lines as drawn: the trace's own (they are the thesis's in --thesis mode).
    let mut lines: Vec<(f64, f64, f64)> = steps
        .iter()
        .map(|s| (radps_to_rpm(s.shaft_speed_radps), s.torque_limit_line_nm, s.power_limit_line_w / 1000.0))
        .collect();
    lines.sort_by(|a, b| a.0.total_cmp(&b.0));
    lines.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-9);
    SimulateReport {
        title: format!("EV Model {} on {}", inputs.settings.driver.number(), inputs.cycle.name()),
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
    }
}
