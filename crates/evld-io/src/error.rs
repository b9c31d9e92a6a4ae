//! The one error type of the input/output crate: every variant says where.

use evld_sim::SimError;
use std::fmt;
use std::path::PathBuf;

/// Where in an input a value sits: file, sheet (workbooks only), 1-based row, column.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file.
    pub path: PathBuf,
    /// Worksheet name, for workbooks.
    pub sheet: Option<String>,
    /// 1-based row as a spreadsheet or text editor shows it.
    pub row: usize,
    /// Column: a letter for workbooks ("C"), number and header name for CSV ("3 (efficiency_pct)").
    pub column: String,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(sheet) = &self.sheet {
            write!(f, ", sheet '{sheet}'")?;
        }
        write!(f, ", row {}, column {}", self.row, self.column)
    }
}

/// Spreadsheet column letters of a 0-based column index: 0 → "A", 26 → "AA".
pub fn column_letters(index: usize) -> String {
    let mut n = index + 1;
    let mut letters = Vec::new();
    while n > 0 {
        let rem = (n - 1) % 26;
        letters.push(char::from(b'A' + rem as u8));
        n = (n - 1) / 26;
    }
    letters.iter().rev().collect()
}

/// Everything that can go wrong reading or writing evld's files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IoError {
    /// The file could not be opened or read.
    #[error("{}: cannot read the file: {source}", path.display())]
    Open {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is not in a format evld reads.
    #[error("{}: {reason}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, and what was expected.
        reason: String,
    },
    /// A worksheet the layout needs is not in the workbook.
    #[error("{}: no sheet named '{sheet}' (the workbook has: {})", path.display(), available.join(", "))]
    MissingSheet {
        /// The file.
        path: PathBuf,
        /// The sheet looked for.
        sheet: String,
        /// The sheets present.
        available: Vec<String>,
    },
    /// The header row lacks a required column, or names a unit evld does not know.
    #[error("{}{}: {reason} (the header has: {})", path.display(), sheet.as_ref().map(|s| format!(", sheet '{s}'")).unwrap_or_default(), listed(found))]
    Header {
        /// The file.
        path: PathBuf,
        /// Worksheet name, for workbooks.
        sheet: Option<String>,
        /// What is missing or unknown, and what is accepted.
        reason: String,
        /// The header cells found.
        found: Vec<String>,
    },
    /// One cell holds something unusable.
    #[error("{location}: {}", shortened(reason))]
    BadCell {
        /// Where.
        location: Location,
        /// The value and the rule it breaks.
        reason: String,
    },
    /// A parameter file (TOML) is malformed or out of range.
    #[error("{}: {reason}", path.display())]
    Parameter {
        /// The file.
        path: PathBuf,
        /// The parameter, value and rule.
        reason: String,
    },
    /// The values read are individually fine but together break a model rule.
    #[error("{}: {source}", path.display())]
    Model {
        /// The file.
        path: PathBuf,
        /// The model's objection.
        source: SimError,
    },
    /// An output could not be written; nothing of it was left behind.
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// The output file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// An output would replace an input of the run, or is not a file evld may replace;
    /// nothing was written.
    #[error("{}: {reason}; nothing was written", path.display())]
    Refused {
        /// The output file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The workbook writer failed.
    #[error("{}: cannot build the workbook: {reason}", path.display())]
    Workbook {
        /// The output file.
        path: PathBuf,
        /// The writer's reason.
        reason: String,
    },
}

/// The error for an input above a record limit: more than `max` `what` (e.g. "map points").
pub(crate) fn too_many(path: &std::path::Path, max: usize, what: &str) -> IoError {
    IoError::Format {
        path: path.to_owned(),
        reason: format!("more than {max} {what}: evld refuses inputs above this limit"),
    }
}

/// A number as a message shows it: as Rust writes it (`12000`, `0.35`), or in scientific
/// notation beyond 10^15 or below 10^-4 (`1e308`, not 309 digits): evld-sim's, one rule.
pub(crate) use evld_sim::number_text;

/// A cell's message as said: whole, or its first 240 characters when a cell runs on (an
/// unclosed quote swallows the rest of a file into one field).
fn shortened(reason: &str) -> String {
    const SHOWN: usize = 240;
    match reason.char_indices().nth(SHOWN) {
        None => reason.to_owned(),
        Some((cut, _)) => format!("{}… ({} characters in all)", &reason[..cut], reason.chars().count()),
    }
}

/// Header names for a message: all of them, or the first 24 and how many there are.
fn listed(names: &[String]) -> String {
    const SHOWN: usize = 24;
    if names.len() <= SHOWN {
        names.join(", ")
    } else {
        format!("{}, … ({} columns in all)", names[..SHOWN].join(", "), names.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_stay_short() {
        assert_eq!(number_text(12000.0), "12000");
        assert_eq!(number_text(0.35), "0.35");
        assert_eq!(number_text(-2.5), "-2.5");
        assert_eq!(number_text(0.0), "0");
        assert_eq!(number_text(1e308), "1e308");
        assert_eq!(number_text(-1.7e308), "-1.7e308");
        assert_eq!(number_text(2.5e-7), "2.5e-7");
    }

    #[test]
    fn column_letters_follow_spreadsheet_convention() {
        assert_eq!(column_letters(0), "A");
        assert_eq!(column_letters(2), "C");
        assert_eq!(column_letters(25), "Z");
        assert_eq!(column_letters(26), "AA");
        assert_eq!(column_letters(27), "AB");
        assert_eq!(column_letters(701), "ZZ");
        assert_eq!(column_letters(702), "AAA");
    }

    #[test]
    fn location_reads_like_the_conventions_say() {
        let l = Location {
            path: "motor_map.xlsx".into(),
            sheet: Some("map".into()),
            row: 14,
            column: "C".into(),
        };
        assert_eq!(l.to_string(), "motor_map.xlsx, sheet 'map', row 14, column C");
    }
}
