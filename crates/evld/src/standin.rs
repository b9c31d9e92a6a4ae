//! `standin`: the bundled stand-in motor files (data/motors/s3m3_standin*), byte for byte.

use crate::error::Result;
use evld_io::{OutputSet, standin};
use std::path::Path;

/// The stand-in's three files under `out` (nothing is written until the set is committed).
pub fn standin_outputs(out: &Path) -> Result<OutputSet<'static>> {
    let xlsx = out.join("s3m3_standin.xlsx");
    let mut set = OutputSet::new();
    set.add(&xlsx, standin::standin_xlsx(&xlsx)?);
    set.add(out.join("s3m3_standin_map.csv"), standin::map_csv());
    set.add(out.join("s3m3_standin_envelope.csv"), standin::envelope_csv());
    Ok(set)
}
