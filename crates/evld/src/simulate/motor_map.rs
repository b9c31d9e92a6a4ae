//! The motor map a run reads, read once: its envelope, its own losses and its points' hash
//! are taken from one read of the file.

use crate::error::{Context, Result};
use evld_io::MotorMapInput;
use std::cell::OnceCell;
use std::path::{Path, PathBuf};

/// The map at one path, read on first use and kept for the run.
#[derive(Debug, Default)]
pub(crate) struct MapOnce {
    read: OnceCell<(PathBuf, MotorMapInput)>,
}

impl MapOnce {
    /// The map at `path`: read the first time, the same read after (a run asks for one
    /// motor's map; another path is read without being kept).
    pub(crate) fn get(&self, path: &Path, context: &str) -> Result<std::borrow::Cow<'_, MotorMapInput>> {
        if let Some((kept, map)) = self.read.get()
            && kept == path
        {
            return Ok(std::borrow::Cow::Borrowed(map));
        }
        let map = evld_io::read_motor_map(path).context(context)?;
        if self.read.get().is_some() {
            return Ok(std::borrow::Cow::Owned(map));
        }
        let (_, kept) = self.read.get_or_init(|| (path.to_owned(), map));
        Ok(std::borrow::Cow::Borrowed(kept))
    }
}
