//! `evld certify`: one car through EPA's procedure, or a whole test car list.

use crate::args::CertifyArgs;
use crate::text_table::TextTable;
use anyhow::{Result, bail};
use evld::certify::car::{CarSettings, certify_car};
use evld::certify::list::{ListSettings, certify_list};
use evld::certify::text::{CAR_HEADER, STATS_HEADER};
use evld::io::OutputSet;

pub(crate) fn run(args: &CertifyArgs) -> Result<()> {
    let (set, lines, header, rows): (OutputSet<'_>, Vec<String>, &[&str], _) = if let Some(list) = &args.list
    {
        let settings = ListSettings {
            calibrate: args.calibrate,
            calibration: args.calibration.clone(),
            variants: args.variants,
        };
        let done = certify_list(list, &settings)?;
        let notes: Vec<_> =
            done.unreadable.iter().map(|r| evld::Warning::note(format!("left out: {r}"))).collect();
        crate::print_warnings(&notes);
        let mut set = done.outputs(&args.out, !args.no_report)?;
        if let Some(p) = &args.save_calibration {
            set.add(p, done.calibration.to_toml(&done.provenance(args.calibrate)).into_bytes());
        }
        (set, done.heading(), &STATS_HEADER, done.stats_rows())
    } else {
        let Some(vehicle) = &args.vehicle else {
            bail!("evld certify needs EPA's test car list (LIST.csv) or one car (--vehicle CAR.toml)");
        };
        let done = certify_car(&CarSettings {
            vehicle: vehicle.clone(),
            rated_power_kw: args.rated_power_kw,
            losses: args.losses.clone(),
            motor: args.motor.clone(),
            envelope: args.envelope.clone(),
        })?;
        crate::print_warnings(&done.warnings);
        let set = done.outputs(&args.out)?;
        let (vehicle, motor_text) = (&done.vehicle, &done.motor_text);
        let done = &done.certification;
        let mut lines = done.heading(vehicle);
        lines.insert(1, format!("motor: {motor_text}"));
        lines.push(format!("range on the usable energy (label, combined): {:.0} km", done.range_km()));
        (set, lines, &CAR_HEADER, done.table_rows())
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
