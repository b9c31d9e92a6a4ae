//! Writing a command's outputs, all or none ([`evld_io::OutputSet`]).

use evld_io::{IoError, OutputSet};
use std::path::PathBuf;

/// Write `outputs`. The end-to-end test that a failed run leaves the previous outputs intact
/// sets `EVLD_FAIL_AFTER_FILES=N` to fail after N staged files; the library takes the
/// failure as a parameter ([`OutputSet::commit_with`]) and reads no environment.
pub fn commit(outputs: OutputSet) -> Result<Vec<PathBuf>, IoError> {
    let fail_after = std::env::var("EVLD_FAIL_AFTER_FILES").ok().and_then(|v| v.parse().ok());
    outputs.commit_with(fail_after)
}
