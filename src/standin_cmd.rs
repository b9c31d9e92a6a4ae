//! `evld standin`: regenerate the bundled stand-in motor files, byte for byte.

use crate::cli::StandinArgs;
use anyhow::Result;
use evld_io::{OutputSet, standin};

pub fn run(args: &StandinArgs) -> Result<()> {
    let xlsx = args.out.join("s3m3_standin.xlsx");
    let mut set = OutputSet::new();
    set.add(&xlsx, standin::standin_xlsx(&xlsx)?);
    set.add(args.out.join("s3m3_standin_map.csv"), standin::map_csv());
    set.add(args.out.join("s3m3_standin_envelope.csv"), standin::envelope_csv());
    for path in crate::commit::commit(set)? {
        crate::say!("wrote {}", path.display());
    }
    Ok(())
}
