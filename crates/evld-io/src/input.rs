//! An input's bytes, read bounded: a limit on the bytes read (not on the size the file
//! system reports), and only from a regular file (a FIFO would block, a device never ends).

use crate::error::IoError;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// The largest an input may be [bytes]: a text file's size, or a zip-based workbook's parts
/// inflated and summed. 1000 MB by default, far above any motor map (the 1 000 000-point map
/// is 60 MB of text).
pub(crate) static MAX_INPUT_BYTES: AtomicU64 = AtomicU64::new(1_000_000_000);

/// Set the limit on an input's size ([`MAX_INPUT_BYTES`]; `--max-input-mb`), for every reader
/// of the process (those running in parallel too).
pub fn set_max_input_bytes(bytes: u64) {
    MAX_INPUT_BYTES.store(bytes, Ordering::Relaxed);
}

/// The limit on an input's size [bytes] ([`set_max_input_bytes`]).
pub fn max_input_bytes() -> u64 {
    MAX_INPUT_BYTES.load(Ordering::Relaxed)
}

/// Refuse, before opening it, an input that is not a regular file: a FIFO would block the
/// read forever, a device (`/dev/zero`, `/dev/urandom`) never ends, a folder is no table.
pub(crate) fn check_regular(path: &Path) -> Result<(), IoError> {
    if crate::source::held_bytes(path)?.is_some() {
        return Ok(());
    }
    let meta = std::fs::metadata(path).map_err(|source| IoError::Open { path: path.to_owned(), source })?;
    match crate::output::special_kind(&meta) {
        None => Ok(()),
        Some(kind) => Err(IoError::Format {
            path: path.to_owned(),
            reason: format!("is {kind}, not a file evld can read: give a regular file"),
        }),
    }
}

/// An input's bytes, at most [`MAX_INPUT_BYTES`] of them: a regular file only
/// ([`check_regular`]), refused before it is read when the file system says it is larger,
/// and while it is read when it grows past the limit (the size a file system reports is not
/// always the size read).
///
/// # Errors
/// [`IoError::Open`] when it cannot be read, [`IoError::Format`] for a special file or one
/// beyond the limit.
pub fn read_input_bytes(path: &Path) -> Result<Vec<u8>, IoError> {
    use std::io::Read as _;
    let open_error = |source| IoError::Open { path: path.to_owned(), source };
    if let Some(held) = crate::source::held_bytes(path)? {
        return Ok(held.as_slice().to_vec());
    }
    check_regular(path)?;
    let limit = MAX_INPUT_BYTES.load(Ordering::Relaxed);
    let too_big = |size: u64| IoError::Format {
        path: path.to_owned(),
        reason: format!(
            "the file is {}{:.1} MB, beyond the {:.0} MB limit on an input (a motor map of a million points is about 60 MB); --max-input-mb raises the limit",
            if size > limit { "" } else { "more than " },
            size as f64 / 1e6,
            limit as f64 / 1e6
        ),
    };
    let size = std::fs::metadata(path).map_err(open_error)?.len();
    if size > limit {
        return Err(too_big(size));
    }
    let file = std::fs::File::open(path).map_err(open_error)?;
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes).map_err(open_error)?;
    if bytes.len() as u64 > limit {
        return Err(too_big(limit));
    }
    Ok(bytes)
}

/// [`read_input_bytes`] as UTF-8 text (a fit.json, a vehicle file).
///
/// # Errors
/// As [`read_input_bytes`], and [`IoError::Format`] when the bytes are not UTF-8.
pub fn read_input_text(path: &Path) -> Result<String, IoError> {
    String::from_utf8(read_input_bytes(path)?).map_err(|e| IoError::Format {
        path: path.to_owned(),
        reason: format!(
            "not UTF-8 text (byte {} of the file): expected a text file (JSON, TOML)",
            e.utf8_error().valid_up_to()
        ),
    })
}
