//! `evld certify`: one car through EPA's procedure, or a whole test car list.

use crate::args::CertifyArgs;
use crate::text_table::TextTable;
use anyhow::{Result, bail};
use evld::certify::list::{ListSettings, certify_list};
use evld::certify::text::{CAR_HEADER, STATS_HEADER};
use evld::certify::{certify, generic, procedure_cycles};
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
        // The generic motor needs only the car; a fit.json or map is read as `simulate` reads
        // it (with the procedure's UDDS as its cycle: no bundled file is needed).
        let (vehicle, motor, motor_text, inputs_read) = if let Some(kw) = args.rated_power_kw {
            let vehicle = evld::io::read_vehicle(vehicle)?;
            let motor = generic::generic_motor(kw * 1000.0, vehicle.tau_per_m())?;
            (vehicle, motor, generic::describe(kw), vec![args.vehicle.clone().unwrap_or_default()])
        } else {
            let [(_, udds), _] = procedure_cycles()?;
            let inputs = SimInputs::load(&SimulateSettings {
                vehicle: Some(vehicle.clone()),
                given_cycle: Some(udds),
                motor: args.motor.clone(),
                envelope: args.envelope.clone(),
                losses: args.losses.clone().map_or(Losses::Default, Losses::FitFile),
                report: false,
                ..SimulateSettings::default()
            })?;
            crate::print_warnings(&inputs.warnings);
            let text = inputs.motor_line();
            (inputs.vehicle, inputs.motor, text, inputs.input_files)
        };
        let done = certify(&vehicle, &motor)?;
        for p in &inputs_read {
            set.protect(p);
        }
        set.add(args.out.join("certify.json"), done.json()?);
        let mut lines = done.heading(&vehicle);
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
