//! Writing a command's outputs, all or none ([`evld_io::OutputSet`]).

use evld_io::{IoError, OutputSet};
use std::path::PathBuf;

/// Write `outputs`. The end-to-end tests set `EVLD_FAIL_AFTER_FILES=N` to fail after N staged
/// files (a failed run leaves the previous outputs intact) and `EVLD_PAUSE_AFTER_FILES=N` to
/// pause there (a killed run leaves no temporary); the library takes the hook as a parameter
/// ([`OutputSet::commit_with_hook`]) and reads no environment.
pub fn commit(outputs: OutputSet) -> Result<Vec<PathBuf>, IoError> {
    let hook = |name: &str| std::env::var(name).ok().and_then(|v| v.parse::<usize>().ok());
    let (fail_after, pause_after) = (hook("EVLD_FAIL_AFTER_FILES"), hook("EVLD_PAUSE_AFTER_FILES"));
    outputs.commit_with_hook(|i, path| {
        if fail_after == Some(i) {
            return Err(IoError::Write {
                path: path.to_owned(),
                source: std::io::Error::other("injected failure (test)"),
            });
        }
        // The test that a killed run leaves no temporary pauses here, with files staged.
        if pause_after == Some(i) {
            std::thread::sleep(std::time::Duration::from_secs(30));
        }
        Ok(())
    })
}

/// On SIGINT or SIGTERM, remove the temporaries a commit has staged, then end with the
/// shell's code for the signal (130): an interrupted run leaves its previous outputs and no
/// hidden `.evld-*.tmp` file.
pub fn remove_temporaries_on_signal() {
    // A handler that cannot be installed (another already is) leaves the default behaviour.
    let _ = ctrlc::set_handler(|| {
        evld_io::remove_staged_temporaries();
        std::process::exit(130);
    });
}
