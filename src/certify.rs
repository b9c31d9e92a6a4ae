//! `evld certify`: one car through EPA's procedure, or a whole test car list.

use crate::args::CertifyArgs;
use crate::text_table::TextTable;
use anyhow::{Result, bail};
use evld::certify::list::{ListSettings, certify_list};
use evld::certify::text::{CAR_HEADER, STATS_HEADER};
use evld::certify::{certify, generic};
use evld::io::OutputSet;
use evld::simulate::{Losses, SimInputs, SimulateSettings};

pub(crate) fn run(args: &CertifyArgs) -> Result<()> {
    let mut set = OutputSet::new();
    let (lines, header, rows): (Vec<String>, &[&str], _) = if let Some(list) = &args.list {
        let settings = ListSettings {
            calibrate: args.calibrate,
            calibration: args.calibration.clone(),
            variants: args.variants,
        };
        let done = certify_list(list, &settings)?;
        let notes: Vec<_> =
            done.unreadable.iter().map(|r| evld::Warning::note(format!("left out: {r}"))).collect();
        crate::print_warnings(&notes);
        set.protect(list);
        set.add(args.out.join("certify.csv"), done.csv()?);
        set.add(args.out.join("certify.json"), done.json()?);
        if let Some(p) = &args.save_calibration {
            set.add(p, done.calibration.to_toml(&done.provenance(args.calibrate)).into_bytes());
        }
        (done.heading(), &STATS_HEADER, done.stats_rows())
    } else {
        let Some(vehicle) = &args.vehicle else {
            bail!("evld certify needs EPA's test car list (LIST.csv) or one car (--vehicle CAR.toml)");
        };
        let inputs = SimInputs::load(&SimulateSettings {
            vehicle: Some(vehicle.clone()),
            motor: args.motor.clone(),
            envelope: args.envelope.clone(),
            losses: args.losses.clone().map_or(Losses::Default, Losses::FitFile),
            report: false,
            ..SimulateSettings::default()
        })?;
        crate::print_warnings(&inputs.warnings);
        let (motor, motor_text) = match args.rated_power_kw {
            Some(kw) => {
                (generic::generic_motor(kw * 1000.0, inputs.vehicle.tau_per_m())?, generic::describe(kw))
            }
            None => (inputs.motor.clone(), inputs.motor_line()),
        };
        let done = certify(&inputs.vehicle, &motor)?;
        for p in &inputs.input_files {
            set.protect(p);
        }
        set.add(args.out.join("certify.json"), done.json()?);
        let mut lines = done.heading(&inputs.vehicle);
        lines.insert(1, format!("motor: {motor_text}"));
        lines.push(format!("range on the usable energy (label, combined): {:.0} km", done.range_km()));
        (lines, &CAR_HEADER, done.table_rows())
    };
    let mut table = TextTable::new(header);
    for r in rows {
        table.row(r);
    }
    // The list's table closes its heading; the car's range line follows its table.
    let split = if header == CAR_HEADER { lines.len() - 1 } else { lines.len() };
    for l in &lines[..split] {
        crate::say!("{l}");
    }
    crate::say!("{}", table.render().trim_end());
    for l in &lines[split..] {
        crate::say!("{l}");
    }
    for path in crate::commit::commit(set)? {
        crate::say!("wrote {}", path.display());
    }
    Ok(())
}
