//! `evld export FIT.json --to FORMAT`: the fitted model in another tool's form.

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use evld_io::export::{ExportHeader, LookupTable, LutGrid, fastsim, lut_csv_files, lut_xlsx, matlab, python};
use evld_io::units::rpm_to_radps;
use evld_io::{OutputSet, read_fit_file};
use std::path::{Path, PathBuf};

/// `evld export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// A fit.json written by `evld calibrate` (schema version 1 or later).
    pub fit: PathBuf,
    /// The output format.
    #[arg(long, value_enum)]
    pub to: ExportFormat,
    /// Where to write [default: beside FIT.json: motor_loss.m, motor_loss.py, lut/,
    /// motor_loss_lut.xlsx, fastsim_mc.yaml, model.json]; a folder for lut-csv.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Speed step of the lookup table's breakpoints [rpm].
    #[arg(long, default_value_t = 100.0)]
    pub grid_step_rpm: f64,
    /// Torque step of the lookup table's breakpoints [N·m].
    #[arg(long, default_value_t = 5.0)]
    pub grid_step_nm: f64,
}

/// Where the model goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ExportFormat {
    /// A MATLAB/GNU Octave function file `motor_loss(T_nm, w_radps)`.
    Matlab,
    /// A Python module with `motor_loss(T_nm, w_radps)` (floats or numpy arrays).
    Python,
    /// Simulink 2-D lookup table as CSV files (loss, efficiency, breakpoints, envelope).
    LutCsv,
    /// The same lookup table as one xlsx workbook.
    LutXlsx,
    /// FASTSim 2's electric machine fields (mc_max_kw, mc_pwr_out_perc, mc_eff_map), YAML.
    Fastsim,
    /// The model alone: fit.json's `model` object.
    Json,
}

pub fn run(args: &ExportArgs) -> Result<()> {
    let fit = read_fit_file(&args.fit).context("reading the fitted model")?;
    let losses = fit.model.losses(args.fit.display().to_string()).context("the fitted model")?;
    let header = ExportHeader::of(&fit);
    let beside = |name: &str| args.fit.parent().unwrap_or_else(|| Path::new(".")).join(name);
    let out = args.out.clone().unwrap_or_else(|| {
        beside(match args.to {
            ExportFormat::Matlab => "motor_loss.m",
            ExportFormat::Python => "motor_loss.py",
            ExportFormat::LutCsv => "lut",
            ExportFormat::LutXlsx => "motor_loss_lut.xlsx",
            ExportFormat::Fastsim => "fastsim_mc.yaml",
            ExportFormat::Json => "model.json",
        })
    });
    let mut set = OutputSet::new();
    match args.to {
        ExportFormat::Matlab => {
            if out.file_stem().is_some_and(|s| s != "motor_loss") {
                bail!(
                    "{}: a MATLAB function file must be named after its function: motor_loss.m",
                    out.display()
                );
            }
            set.add(&out, matlab(&fit.model, &header).into_bytes());
        }
        ExportFormat::Python => set.add(&out, python(&fit.model, &header).into_bytes()),
        ExportFormat::LutCsv | ExportFormat::LutXlsx => {
            let grid = LutGrid {
                speed_step_radps: rpm_to_radps(args.grid_step_rpm),
                torque_step_nm: args.grid_step_nm,
            };
            let table = LookupTable::new(&fit.model, &losses, grid).map_err(|why| {
                anyhow::anyhow!(
                    "--grid-step-rpm {} / --grid-step-nm {}: {why}",
                    args.grid_step_rpm,
                    args.grid_step_nm
                )
            })?;
            if args.to == ExportFormat::LutCsv {
                for (name, text) in lut_csv_files(&table, &header) {
                    set.add(out.join(name), text.into_bytes());
                }
            } else {
                set.add(&out, lut_xlsx(&table, &header, &out)?);
            }
        }
        ExportFormat::Fastsim => {
            let motor = fastsim(&fit.model, &losses)
                .map_err(|why| anyhow::anyhow!("{}: {why}", args.fit.display()))?;
            set.add(&out, motor.yaml(&header).into_bytes());
        }
        ExportFormat::Json => {
            let mut bytes = serde_json::to_vec_pretty(&serde_json::to_value(&fit.model)?)?;
            bytes.push(b'\n');
            set.add(&out, bytes);
        }
    }
    for path in crate::commit::commit(set)? {
        crate::say!("wrote {}", path.display());
    }
    Ok(())
}
