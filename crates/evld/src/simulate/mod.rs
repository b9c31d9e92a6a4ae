//! `simulate`: EV Model 1 or 2 over a driving cycle, its summary, trace check and report,
//! and the consumption on every bundled cycle.

mod all_cycles;
mod batch;
mod figures;
mod fit_motor;
mod inputs;
mod motor_map;
mod report;
mod settings;
pub mod summary;
mod verdict;

pub use all_cycles::{CONSUMPTION_COLUMNS, Consumption, CycleOutcome, all_cycles, consumption_csv};
pub use batch::{BATCH_COLUMNS, BatchRun, batch_summary, simulate_batch};
pub use figures::RunFigures;
pub use fit_motor::FitStanding;
pub(crate) use fit_motor::fit_read;
pub use inputs::{SimInputs, load_envelope};
pub use settings::{
    EfficiencySource, Gains, GearRatio, Losses, MissingQuadrant, SimulateSettings, TraceMissPolicy,
    loss_model,
};

use crate::error::{Context, Result, refuse};
use crate::warning::{Warning, WarningKind};
use evld_io::units::j_to_wh;
use evld_io::{OutputSet, trace_csv};
use evld_sim::{LossCoverage, SimTrace, Summary, TraceCheck, TraceTolerances, battery_energy_with};
use std::path::Path;
use summary::SummaryJson;

/// A finished simulation: its inputs, trace, summary and checks.
#[derive(Debug)]
pub struct SimRun {
    /// What was simulated.
    pub inputs: SimInputs,
    /// Every sample's record.
    pub trace: SimTrace,
    /// The run's figures (the thesis's Table 5 and more).
    pub summary: Summary,
    /// Whether the run followed the cycle.
    pub check: TraceCheck,
    /// The summary and the check in output units (Wh/km, km, the trace's misses).
    pub figures: RunFigures,
    /// Time the losses were taken outside the map's points.
    pub coverage: LossCoverage,
    /// With [`EfficiencySource::Map`]: the battery energy with the map's own losses [J].
    pub map_energy_j: Option<f64>,
    /// Warnings about the run, in order (the inputs' are in [`SimInputs::warnings`]).
    pub warnings: Vec<Warning>,
    /// What the run found physically impossible, in words: a battery that cannot deliver
    /// the power asked, a battery run empty, a car that did not move (warnings, or with
    /// [`SimulateSettings::strict`] the run's refusal).
    pub impossible: Vec<String>,
}

/// Simulate with `settings`: read the inputs, run, check the trace (a miss is a warning, an
/// error or nothing, by [`SimulateSettings::on_trace_miss`]).
pub fn simulate(settings: &SimulateSettings) -> Result<SimRun> {
    let run = SimRun::new(SimInputs::load(settings)?, settings)?;
    run.enforce(settings)?;
    Ok(run)
}

impl SimRun {
    /// Run the simulation of `inputs` (the trace policy is not applied: [`SimRun::enforce`]).
    pub fn new(inputs: SimInputs, settings: &SimulateSettings) -> Result<Self> {
        let trace = evld_sim::simulate(&inputs.vehicle, &inputs.motor, &inputs.cycle, &inputs.settings)
            .with_context(|| simulating(&inputs))?;
        let summary = Summary::of(&trace);
        let check = TraceCheck::of(&trace, TraceTolerances::default());
        let figures = RunFigures::of(&trace, &summary, &check);
        let coverage = trace.loss_coverage(&inputs.motor.losses);
        let mut warnings = Vec::new();
        if coverage.warns() {
            warnings.push(Warning::new(
                WarningKind::Extrapolated,
                extrapolated_text(&coverage, inputs.losses_source),
            ));
        }
        let impossible = impossible_texts(&trace, &check, inputs.cycle.duration_s());
        warnings.extend(impossible.iter().map(|text| Warning::new(WarningKind::Trace, text.clone())));
        if let Some(text) = trace_miss_text(&check)
            && settings.on_trace_miss == TraceMissPolicy::Warn
        {
            warnings.push(Warning::new(WarningKind::Trace, text));
        }
        let map_energy_j = if settings.efficiency_from == EfficiencySource::Map {
            let e = map_energy_j(map_losses(&inputs)?.as_ref(), &trace);
            if e.is_none() {
                warnings.push(Warning::new(
                    WarningKind::Input,
                    "the motor map is not laid out on speed lines: no map-based energy",
                ));
            }
            e
        } else {
            None
        };
        Ok(Self { inputs, trace, summary, check, figures, coverage, map_energy_j, warnings, impossible })
    }

    /// Apply the trace policy and strictness: with [`TraceMissPolicy::Error`], a run that
    /// misses its trace is an error naming the tolerances broken; with
    /// [`SimulateSettings::strict`], a run that found something physically impossible.
    pub fn enforce(&self, settings: &SimulateSettings) -> Result<()> {
        if settings.on_trace_miss == TraceMissPolicy::Error
            && let Some(text) = trace_miss_text(&self.check)
        {
            refuse!("{text} (--on-trace-miss error; nothing written)");
        }
        if settings.strict && !self.impossible.is_empty() {
            refuse!("{} (--strict; nothing written)", self.impossible.join("; "));
        }
        Ok(())
    }

    /// summary.json's bytes.
    pub fn summary_json(&self) -> Result<Vec<u8>> {
        let energy = evld_sim::EnergyBreakdown::of(&self.trace);
        Ok(SummaryJson::new(
            &self.inputs,
            &self.summary,
            &energy,
            &self.check,
            self.map_energy_j,
            &self.coverage,
        )
        .to_vec_pretty()?)
    }

    /// trace.csv's bytes.
    pub fn trace_csv(&self) -> Vec<u8> {
        trace_csv(&self.trace)
    }

    /// The battery energy with the map's own losses [Wh], and per km, when computed.
    pub fn map_energy_wh(&self) -> Option<(f64, f64)> {
        self.map_energy_j.map(|j| (j_to_wh(j), j_to_wh(j) / (self.summary.distance_m / 1000.0)))
    }

    /// Every output file under `out`: trace.csv, summary.json and, with `report`, the report.
    pub fn outputs(&self, out: &Path, report: bool) -> Result<OutputSet<'static>> {
        let mut set = OutputSet::new();
        for input in &self.inputs.input_files {
            set.protect(input);
        }
        set.add(out.join("trace.csv"), self.trace_csv());
        set.add(out.join("summary.json"), self.summary_json()?);
        if report {
            let report = report::report(
                &self.inputs,
                &self.trace,
                &self.summary,
                &self.check,
                &self.figures,
                &self.coverage,
            );
            for (name, bytes) in evld_report::simulate_report(&report).context("drawing the report")? {
                set.add(out.join(name), bytes);
            }
        }
        Ok(set)
    }
}

/// The context of a failed run: the cycle, and the gear ratio that would let the motor's top
/// speed cover it when it cannot.
pub(crate) fn simulating(inputs: &SimInputs) -> String {
    let cycle = inputs.cycle_path.display();
    let top_mps = inputs.cycle.max_speed_mps();
    if inputs.vehicle.tau_per_m() * top_mps > inputs.motor.envelope.max_speed_radps()
        && let Some(ratio) = crate::gearing::ratio_for(&inputs.vehicle, top_mps, &inputs.motor.envelope)
    {
        if inputs.machines.is_some() {
            return format!(
                "simulating {cycle}: the machines' top speed cannot reach the cycle's (neither machine may overspeed); lower the [[motors]]' gear ratios (the first's to {ratio:.2}, 5 % margin, and the other's in proportion)"
            );
        }
        return format!(
            "simulating {cycle}: the motor's top speed cannot reach the cycle's; --gear-ratio auto gears the car to {ratio:.2} (5 % margin; the vehicle's is {:.2}), or give a motor with a higher top speed",
            inputs.vehicle.params().gear_ratio
        );
    }
    format!("simulating {cycle}")
}

/// What a run found physically impossible, in words ([`SimRun::impossible`]): a battery run
/// empty, a car that did not move, a battery that cannot deliver the power asked.
pub(crate) fn impossible_texts(trace: &SimTrace, check: &TraceCheck, duration_s: f64) -> Vec<String> {
    let mut impossible = Vec::new();
    if let Some(t) = check.battery_empty_at_s {
        impossible.push(format!(
        "battery empty at t = {t:.0} s: the state of charge falls below 0 % (the figures after it assume a battery that cannot be)"
        ));
    }
    if let Some(text) = check.not_moved_text() {
        impossible.push(text);
    }
    if check.undeliverable_s > 0.0 {
        let b = trace.battery();
        impossible.push(
        format!(
            "the battery cannot deliver the power asked for {:.0} s ({:.1} % of the cycle): the most it gives is V²/(4R) = {:.1} kW ({} V, {} Ω); there the figures assume a battery that could",
            check.undeliverable_s,
            100.0 * check.undeliverable_s / duration_s.max(f64::MIN_POSITIVE),
            b.open_circuit_voltage_v.powi(2) / (4.0 * b.internal_resistance_ohm) / 1000.0,
            b.open_circuit_voltage_v,
            b.internal_resistance_ohm
        ),
        );
    }
    impossible
}

/// "the run misses the cycle's trace: …" when it does.
fn trace_miss_text(check: &TraceCheck) -> Option<String> {
    let misses: Vec<String> = check.misses().into_iter().map(|m| check.describe(m)).collect();
    (!misses.is_empty()).then(|| format!("the run misses the cycle's trace: {}", misses.join("; ")))
}

/// The motor map's own losses, interpolated; `None` when the map has too few points.
pub fn map_losses(inputs: &SimInputs) -> Result<Option<evld_fit::LossInterpolator>> {
    if !inputs.motor_has_map {
        refuse!(
            "the motor {} has no map ({} was scaled without one: its source map could not be read): no map-based energy; scale again where the source map is",
            inputs.motor_name,
            inputs.motor_path.display()
        );
    }
    // A map a fit.json names is read only when it is the file the fit was made from: a
    // fit.json is not trusted to name any file to read.
    if let Some(expected) = &inputs.motor_sha256 {
        let got = evld_io::sha256_hex(&inputs.motor_path)
            .context("reading the motor map for --efficiency-from map")?;
        if &got != expected {
            refuse!(
                "{}: not the map the fit.json was fitted to (its SHA-256 differs from the one the fit.json records): no map-based energy; give the map with --motor (and --mix-motor if it is another)",
                inputs.motor_path.display()
            );
        }
    }
    let map = evld_io::read_motor_map(&inputs.motor_path)
        .context("reading the motor map for --efficiency-from map")?;
    let loss_map = evld_fit::LossMap::from_map(&map.map, evld_fit::Quadrants::Both);
    Ok(evld_fit::LossInterpolator::new(&loss_map))
}

/// Battery energy of `trace` with the map's own losses [J].
pub fn map_energy_j(losses: Option<&evld_fit::LossInterpolator>, trace: &SimTrace) -> Option<f64> {
    losses.map(|i| battery_energy_with(trace, |t, w| i.loss_w(t, w)))
}

/// What the loss source does outside its points, by [`SimInputs::losses_source`].
fn outside_rule(losses_source: &str) -> &'static str {
    match losses_source {
        "map" => "there the loss is held at the nearest measured torque or speed line, never 0 W",
        "power curve" => "there the curve's end point's efficiency is held",
        _ => "there the fitted model extrapolates its formula",
    }
}

/// Whose points the losses were made from, by [`SimInputs::losses_source`].
fn points_of(losses_source: &str) -> &'static str {
    match losses_source {
        "map" => "the map's points",
        "power curve" => "the power curve's points",
        _ => "the fitted points",
    }
}

/// The console's and the report's line on time and loss energy spent outside the points the
/// losses were made from (`losses_source` as [`SimInputs::losses_source`]).
pub fn coverage_line(coverage: &LossCoverage, losses_source: &str) -> String {
    format!(
        "time outside {}: {:.0} s, {:.1} % of the time with torque and {:.1} % of its loss energy ({})",
        points_of(losses_source),
        coverage.outside_s,
        100.0 * coverage.outside_frac(),
        100.0 * coverage.outside_loss_frac(),
        outside_rule(losses_source)
    )
}

/// The warning of a run with more than [`LossCoverage::WARNING_LOSS_FRAC`] of its loss energy
/// outside the points.
fn extrapolated_text(coverage: &LossCoverage, losses_source: &str) -> String {
    format!(
        "{:.1} % of the run's motor loss energy is spent outside {} (above {:.0} %): the consumption rests on extrapolation there; a map measured over the torques and speeds this cycle uses is the remedy",
        100.0 * coverage.outside_loss_frac(),
        points_of(losses_source),
        100.0 * LossCoverage::WARNING_LOSS_FRAC
    )
}
