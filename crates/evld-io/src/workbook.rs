//! Opening a workbook with errors that say what the file is: a zip bomb refused from its
//! directory's sizes, a workbook of one kind named as another, a text file named as a
//! workbook, a sheet calamine cannot read.

use crate::error::IoError;
use crate::input::{MAX_INPUT_BYTES, check_regular};
use crate::source::{InputReader, Workbook, open_workbook_by_name};
use std::path::Path;
use std::sync::atomic::Ordering;

/// Refuse a zip-based workbook (xlsx, xlsm, xlsb, ods) whose parts inflate beyond the limit,
/// from the sizes its central directory declares, before anything is decompressed. A file
/// that is not a zip archive (xls) passes to its reader.
fn check_inflated_size(path: &Path) -> Result<(), IoError> {
    let limit = MAX_INPUT_BYTES.load(Ordering::Relaxed);
    let Ok(mut archive) = zip::ZipArchive::new(InputReader::open(path)?) else { return Ok(()) };
    let (mut total, mut largest) = (0_u64, (0_u64, String::new()));
    for i in 0..archive.len() {
        let Ok(part) = archive.by_index_raw(i) else { continue };
        let name = part.name().map_or_else(|_| format!("part {i}"), std::borrow::Cow::into_owned);
        total = total.saturating_add(part.size());
        if part.size() > largest.0 {
            largest = (part.size(), name.clone());
        }
        // Numbers compress about 5–20 to 1; a part that inflates 100-fold to over 50 MB holds
        // the same bytes over and over (five million identical rows, one enormous cell).
        let ratio = part.size() / part.compressed_size().max(1);
        if part.size() > 50_000_000 && ratio > 100 {
            return Err(IoError::Format {
                path: path.to_owned(),
                reason: format!(
                    "its part {} inflates {ratio}-fold, from {:.1} MB to {:.0} MB: a zip bomb or a sheet of one row repeated, not a motor map",
                    name,
                    part.compressed_size() as f64 / 1e6,
                    part.size() as f64 / 1e6
                ),
            });
        }
    }
    if total > limit {
        return Err(IoError::Format {
            path: path.to_owned(),
            reason: format!(
                "the workbook inflates to {:.1} MB ({} alone to {:.1} MB), beyond the {:.0} MB limit: a zip bomb, or a sheet far larger than a motor map; --max-input-mb raises the limit",
                total as f64 / 1e6,
                largest.1,
                largest.0 as f64 / 1e6,
                limit as f64 / 1e6
            ),
        });
    }
    Ok(())
}

/// A worksheet calamine could not read. A part that inflates past the size the workbook's
/// zip directory declares for it (a forged size hiding a zip bomb from
/// [`check_inflated_size`]) is stopped by the zip reader at that size; the message says so
/// in words instead of as the zip crate's I/O error.
pub(crate) fn unreadable_sheet(path: &Path, sheet: &str, error: &dyn std::fmt::Display) -> IoError {
    let text = error.to_string();
    let reason = if text.contains("larger than its declared uncompressed size") {
        format!(
            "sheet '{sheet}' cannot be read: it inflates beyond the size the workbook's zip directory declares for it (a forged or damaged workbook; reading stopped at the declared size)"
        )
    } else {
        format!("sheet '{sheet}' cannot be read: {text}")
    };
    IoError::Format { path: path.to_owned(), reason }
}

/// Open a workbook, with errors that say what the file is not.
pub(crate) fn open_workbook(path: &Path) -> Result<Workbook, IoError> {
    if !crate::source::is_held(path)
        && let Err(source) = std::fs::metadata(path)
    {
        return Err(IoError::Open { path: path.to_owned(), source });
    }
    check_regular(path)?;
    check_inflated_size(path)?;
    open_workbook_by_name(path)?.map_err(|e| {
        let named = path.extension().map(|x| x.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
        let reason = match workbook_kind(path) {
            // A workbook of one kind under another's name (an .ods saved as .xlsx).
            Some(kind) if kind != named => {
                format!("the file is an {} workbook named .{named}: rename it .{kind}", kind.to_uppercase())
            }
            // A text file (a CSV saved under a workbook's name): say so.
            _ if looks_like_text(path) => format!(
                "the file is text, not a workbook (no zip or OLE container): if it is a table of values, name it .csv (it was read as .{named})"
            ),
            _ => format!("not a readable spreadsheet (xlsx, xlsm, xls, xlsb or ods): {e}"),
        };
        IoError::Format { path: path.to_owned(), reason }
    })
}

/// Whether the file's first 4 KiB are UTF-8 text without NUL bytes (a workbook is a zip or an
/// OLE container: binary from its first bytes).
fn looks_like_text(path: &Path) -> bool {
    use std::io::Read as _;
    let mut head = Vec::with_capacity(4096);
    let Ok(reader) = InputReader::open(path) else { return false };
    if reader.take(4096).read_to_end(&mut head).is_err() || head.is_empty() {
        return false;
    }
    // The last character may be cut by the 4 KiB limit.
    let valid = match std::str::from_utf8(&head) {
        Ok(_) => true,
        Err(e) => e.error_len().is_none(),
    };
    valid && !head.contains(&0)
}

/// The kind of a zip-based workbook by its parts (`xlsx`, `xlsb`, `ods`), whatever its name.
fn workbook_kind(path: &Path) -> Option<&'static str> {
    let archive = zip::ZipArchive::new(InputReader::open(path).ok()?).ok()?;
    let has = |name: &str| archive.file_names().any(|n| n.is_ok_and(|n| n == name));
    if has("content.xml") && has("mimetype") {
        Some("ods")
    } else if has("xl/workbook.bin") {
        Some("xlsb")
    } else if has("xl/workbook.xml") {
        Some("xlsx")
    } else {
        None
    }
}
