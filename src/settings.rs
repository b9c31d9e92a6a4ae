//! The parsed command line converted into the library's settings, at the edge: every clap
//! choice becomes the library's own type here, and no clap type goes further.

use crate::args::{
    CalibrateArgs, DuplicatesArg, EfficiencySourceArg, ExportArgs, ExportFormatArg, FastsimWeightingArg,
    FeedForwardArg, GainsArg, MapFormatArg, MissingQuadrantArg, ModelArg, ModelFamilyArg, QuadrantsArg,
    RegionsArg, ShapeArg, SimulateArgs, SolverArg, TraceMissArg, TuneArgs, WeightsArg,
};
use evld::calibrate::{CalibrateSettings, ModelChoice, ReaderSettings, RegionCount, Weights};
use evld::export::{ExportFormat, ExportSettings, FastsimWeighting};
use evld::fit::Family;
use evld::simulate::{
    EfficiencySource, Gains, GearRatio, Losses, MissingQuadrant, SimulateSettings, TraceMissPolicy,
};

fn driver(model: ModelArg) -> evld::sim::DriverModel {
    match model {
        ModelArg::One => evld::sim::DriverModel::Pedal,
        ModelArg::Two => evld::sim::DriverModel::Force,
    }
}

fn quadrants(q: QuadrantsArg) -> evld::fit::Quadrants {
    match q {
        QuadrantsArg::Both => evld::fit::Quadrants::Both,
        QuadrantsArg::Motoring => evld::fit::Quadrants::Motoring,
        QuadrantsArg::Generating => evld::fit::Quadrants::Generating,
    }
}

fn model_choice(model: ModelFamilyArg) -> ModelChoice {
    match model {
        ModelFamilyArg::Thesis => ModelChoice::Family(Family::Thesis),
        ModelFamilyArg::Auckland => ModelChoice::Family(Family::Auckland),
        ModelFamilyArg::Polito => ModelChoice::Family(Family::Polito),
        ModelFamilyArg::ThesisFw => ModelChoice::Family(Family::ThesisFw),
        ModelFamilyArg::Poly3 => ModelChoice::Family(Family::Poly3),
        ModelFamilyArg::Custom => ModelChoice::Custom,
        ModelFamilyArg::Auto => ModelChoice::Auto,
    }
}

/// `evld calibrate`'s arguments as the library's settings.
pub fn calibrate(args: &CalibrateArgs) -> CalibrateSettings {
    CalibrateSettings {
        envelope: args.envelope.clone(),
        envelope_sheet: args.envelope_sheet.clone(),
        envelope_tolerance_pct: args.envelope_tolerance,
        keep_off_envelope: args.keep_off_envelope,
        grid_step_rpm: args.grid_step_rpm,
        grid_step_nm: args.grid_step_nm,
        efficiency_range_pct: args.efficiency_range,
        reader: ReaderSettings {
            sheet: args.sheet.clone(),
            columns: args.columns.clone(),
            units: args.units.clone(),
            duplicates: match args.duplicates {
                DuplicatesArg::Error => evld::io::Duplicates::Error,
                DuplicatesArg::Mean => evld::io::Duplicates::Mean,
            },
            format: match args.format {
                MapFormatArg::Auto => evld::io::MapFormat::Auto,
                MapFormatArg::Wpd => evld::io::MapFormat::Wpd,
            },
        },
        regions: args.regions.map(|r| match r {
            RegionsArg::One => RegionCount::One,
            RegionsArg::Two => RegionCount::Two,
        }),
        // The later of --continuity/--no-continuity wins (clap's overrides_with).
        continuity: if args.no_continuity {
            Some(false)
        } else if args.continuity {
            Some(true)
        } else {
            None
        },
        base_speed_rpm: args.base_speed_rpm,
        weights: match args.weights {
            WeightsArg::Uniform => Weights::Uniform,
            WeightsArg::Relative => Weights::Relative,
            WeightsArg::Efficiency => Weights::Efficiency,
            WeightsArg::Cycle => Weights::Cycle,
        },
        cycle: args.cycle.clone(),
        vehicle: args.vehicle.clone(),
        quadrants: args.quadrants.map(quadrants),
        iron_exponent: args.iron_exponent,
        model: model_choice(args.model),
        terms: args.terms.clone(),
        fit_iron_exponent: args.fit_iron_exponent,
        fit_base_speed: args.fit_base_speed,
        shape: match args.shape {
            ShapeArg::None => evld::fit::Shape::None,
            ShapeArg::Nonnegative => evld::fit::Shape::Nonnegative,
            ShapeArg::Monotone => evld::fit::Shape::Monotone,
        },
        solver: match args.solver {
            SolverArg::Auto => evld::fit::Solver::Auto,
            SolverArg::Clarabel => evld::fit::Solver::Clarabel,
        },
        folds: args.folds,
        report: !args.no_report,
        map_winding_temp_c: args.map_winding_temp_c,
    }
}

/// `evld simulate`'s arguments as the library's settings (`--losses` parsed).
pub fn simulate(args: &SimulateArgs) -> evld::Result<SimulateSettings> {
    Ok(SimulateSettings {
        model: driver(args.model),
        cycle: args.cycle.clone(),
        given_cycle: None,
        vehicle: args.vehicle.first().cloned(),
        given_vehicle: None,
        motor: args.motor.first().cloned(),
        envelope: args.envelope.clone(),
        // Several fit.json files (one per motor) are paired by the batch (simulate::batch).
        losses: match args.losses.as_slice() {
            [one] => Losses::parse(one)?,
            _ => Losses::Default,
        },
        on_missing_quadrant: match args.on_missing_quadrant {
            MissingQuadrantArg::Mirror => MissingQuadrant::Mirror,
            MissingQuadrantArg::Error => MissingQuadrant::Error,
        },
        mix_motor: args.mix_motor,
        thesis: args.thesis,
        feed_forward: match args.feed_forward {
            FeedForwardArg::RoadLoad => evld::sim::FeedForward::RoadLoad,
            FeedForwardArg::RoadLoadInertia => evld::sim::FeedForward::RoadLoadAndInertia,
        },
        gains: match args.gains {
            GainsArg::Vehicle => Gains::Vehicle,
            GainsArg::Tune => Gains::Tune,
        },
        on_trace_miss: match args.on_trace_miss {
            TraceMissArg::Warn => TraceMissPolicy::Warn,
            TraceMissArg::Error => TraceMissPolicy::Error,
            TraceMissArg::Ignore => TraceMissPolicy::Ignore,
        },
        efficiency_from: match args.efficiency_from {
            EfficiencySourceArg::Model => EfficiencySource::Model,
            EfficiencySourceArg::Map => EfficiencySource::Map,
        },
        gear_ratio: args.gear_ratio.as_deref().map(GearRatio::parse).transpose()?,
        winding_temp_c: args.winding_temp_c,
        report: !args.no_report,
        strict: args.strict,
    })
}

/// `evld tune`'s arguments as the library's request.
pub fn tune(args: &TuneArgs) -> evld::tune::TuneRequest {
    evld::tune::TuneRequest {
        model: driver(args.model),
        cycle: args.cycle.clone(),
        vehicle: args.vehicle.clone(),
        motor: args.motor.clone(),
        envelope: args.envelope.clone(),
        oscillation_weight: args.oscillation_weight,
        thesis: args.thesis,
    }
}

/// `evld export`'s arguments as the library's settings.
pub fn export(args: &ExportArgs) -> ExportSettings {
    ExportSettings {
        fit: args.fit.clone(),
        to: match args.to {
            ExportFormatArg::Matlab => ExportFormat::Matlab,
            ExportFormatArg::Python => ExportFormat::Python,
            ExportFormatArg::LutCsv => ExportFormat::LutCsv,
            ExportFormatArg::LutXlsx => ExportFormat::LutXlsx,
            ExportFormatArg::Mat => ExportFormat::Mat,
            ExportFormatArg::Fastsim => ExportFormat::Fastsim,
            ExportFormatArg::Fastsim3 => ExportFormat::Fastsim3,
            ExportFormatArg::Json => ExportFormat::Json,
        },
        out: args.out.clone(),
        grid_step_rpm: args.grid_step_rpm,
        grid_step_nm: args.grid_step_nm,
        weighting: match args.weighting {
            FastsimWeightingArg::Use => FastsimWeighting::Use,
            FastsimWeightingArg::Envelope => FastsimWeighting::Envelope,
        },
        vehicle: args.vehicle.clone(),
        cycle: args.cycle.clone(),
        base_vehicle: args.base_vehicle.clone(),
    }
}

/// `evld scale`'s arguments as the library's targets.
pub fn scale(args: &crate::args::ScaleArgs) -> evld::scale::ScaleTargets {
    evld::scale::ScaleTargets {
        torque_factor: args.torque_factor,
        speed_factor: args.speed_factor,
        peak_torque_nm: args.peak_torque_nm,
        top_speed_rpm: args.top_speed_rpm,
        peak_power_kw: args.peak_power_kw,
        base_speed_rpm: args.base_speed_rpm,
    }
}

/// `evld sweep`'s arguments as the library's base run and axes.
pub fn sweep(args: &crate::args::SweepArgs) -> evld::Result<(SimulateSettings, Vec<evld::sweep::SweepAxis>)> {
    use evld::sweep::{SweepAxis, SweepVariable, parse_range};
    let base = SimulateSettings {
        model: driver(args.model),
        cycle: args.cycle.clone(),
        vehicle: args.vehicle.clone(),
        motor: args.motor.clone(),
        envelope: args.envelope.clone(),
        losses: args.losses.as_deref().map_or(Ok(Losses::Default), Losses::parse)?,
        feed_forward: match args.feed_forward {
            FeedForwardArg::RoadLoad => evld::sim::FeedForward::RoadLoad,
            FeedForwardArg::RoadLoadInertia => evld::sim::FeedForward::RoadLoadAndInertia,
        },
        report: false,
        ..SimulateSettings::default()
    };
    let mut axes = Vec::new();
    for (flag, spec, variable) in [
        ("--gear-ratio", &args.gear_ratio, SweepVariable::GearRatio),
        ("--mass-kg", &args.mass_kg, SweepVariable::MassKg),
        ("--torque-factor", &args.torque_factor, SweepVariable::TorqueFactor),
        ("--speed-factor", &args.speed_factor, SweepVariable::SpeedFactor),
    ] {
        if let Some(spec) = spec {
            axes.push(SweepAxis { variable, values: parse_range(flag, spec)? });
        }
    }
    Ok((base, axes))
}
