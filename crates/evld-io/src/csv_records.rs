//! The one CSV tokenizer of evld: the records of a text table, read by the csv crate in the
//! table's delimiter, each with the file line it starts on. Every text input — maps, grids,
//! digitized contours, envelopes, cycles — is split into fields here.
//!
//! Rules, the same for every input: a line whose first non-blank character is `#` is a
//! comment, and a blank line is no record; `"` quotes a field (a doubled `""` is a quote
//! character inside it) and a quoted field may span line ends; LF, CRLF and bare CR end lines.
//! Fields are given as written (untrimmed); readers trim what they read.
//!
//! A large text without quotes is cut at line ends into parts ([`Part::cut`]) that can be read in
//! parallel: no record then spans two parts, and each part knows its first line's number.

use crate::error::IoError;
use std::path::Path;

/// Texts above this many bytes are cut into parallel parts.
const PARALLEL_BYTES: usize = 4 << 20;

/// A run of whole lines of a text, and the 1-based file line it starts on.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Part<'a> {
    pub bytes: &'a [u8],
    pub first_line: usize,
    /// The whole text's line-end byte ([`line_end_of`]).
    pub line_end: u8,
}

/// The line-end byte of a text: LF (or CRLF); a text without any LF ends lines in bare CR.
pub(crate) fn line_end_of(bytes: &[u8]) -> u8 {
    if memchr::memchr(b'\n', bytes).is_some() { b'\n' } else { b'\r' }
}

/// How many times `byte` occurs in `data`.
pub(crate) fn count_byte(data: &[u8], byte: u8) -> usize {
    memchr::memchr_iter(byte, data).count()
}

impl<'a> Part<'a> {
    /// The text `bytes` from byte `from` on, which is on file line `first_line`.
    pub fn from(bytes: &'a [u8], from: usize, first_line: usize) -> Self {
        Part { bytes: &bytes[from.min(bytes.len())..], first_line, line_end: line_end_of(bytes) }
    }

    /// The part whole, or — when it is large and holds no quote — cut into about two parts per
    /// worker thread, each ending just after a line end.
    pub fn cut(self) -> Vec<Part<'a>> {
        let data = self.bytes;
        let mut bounds = vec![0];
        if data.len() > PARALLEL_BYTES && memchr::memchr(b'"', data).is_none() {
            let count = rayon::current_num_threads().clamp(1, 8) * 2;
            for k in 1..count {
                let from = (k * data.len() / count).max(*bounds.last().unwrap_or(&0));
                if let Some(offset) = memchr::memchr(self.line_end, &data[from..]) {
                    bounds.push(from + offset + 1);
                }
            }
        }
        bounds.push(data.len());
        bounds.dedup();
        let mut line = self.first_line;
        bounds
            .windows(2)
            .map(|w| {
                let part = Part { bytes: &data[w[0]..w[1]], first_line: line, line_end: self.line_end };
                line += count_byte(part.bytes, self.line_end);
                part
            })
            .collect()
    }
}

/// The most fields a record may hold: an xlsx sheet's 16 384 columns (so that a column index
/// always fits the `u16` a location or a workbook cell takes).
pub const MAX_COLUMNS: usize = 16_384;

/// A record of `fields` fields on `line`, wider than [`MAX_COLUMNS`].
fn too_wide(path: &Path, line: usize, fields: usize) -> IoError {
    IoError::Format {
        path: path.to_owned(),
        reason: format!(
            "line {line} has {fields} fields, more than the {MAX_COLUMNS} columns evld reads (an xlsx sheet's limit): is the delimiter right?"
        ),
    }
}

/// Call `each` with every record of `part` (comments and blank lines skipped) and the file
/// line it starts on; stop at the first error `each` returns.
pub(crate) fn for_each_record(
    path: &Path,
    part: Part<'_>,
    delimiter: u8,
    mut each: impl FnMut(usize, &csv::ByteRecord) -> Result<(), IoError>,
) -> Result<(), IoError> {
    let mut reader = reader(delimiter, part.bytes);
    let mut lines = LineCounter::new(part);
    let mut record = csv::ByteRecord::new();
    loop {
        match reader.read_byte_record(&mut record) {
            Ok(false) => return Ok(()),
            Ok(true) => {}
            Err(e) => {
                return Err(IoError::Format {
                    path: path.to_owned(),
                    reason: format!(
                        "not a readable CSV file: {e} (in or after line {} of the file)",
                        part.first_line
                    ),
                });
            }
        }
        // An indented comment (`  # note`): the csv crate sees comments only at a line's start.
        if record.get(0).is_some_and(|f| f.trim_ascii_start().starts_with(b"#")) {
            continue;
        }
        let line = lines.line_of(record.position());
        if record.len() > MAX_COLUMNS {
            return Err(too_wide(path, line, record.len()));
        }
        each(line, &record)?;
    }
}

/// The first `count` records of `bytes` (comments and blank lines skipped), fields trimmed.
pub(crate) fn first_records(
    path: &Path,
    bytes: &[u8],
    delimiter: u8,
    count: usize,
) -> Result<Vec<Vec<String>>, IoError> {
    let mut reader = reader(delimiter, bytes);
    let mut record = csv::StringRecord::new();
    let mut out = Vec::with_capacity(count);
    while out.len() < count {
        let more = reader.read_record(&mut record).map_err(|e| IoError::Format {
            path: path.to_owned(),
            reason: format!("not a readable CSV file: {e} (in its first {count} records)"),
        })?;
        if !more {
            break;
        }
        if record.get(0).is_some_and(|f| f.trim_start().starts_with('#')) {
            continue;
        }
        if record.len() > MAX_COLUMNS {
            let line = record.position().map_or(0, |p| usize::try_from(p.line()).unwrap_or(usize::MAX));
            return Err(too_wide(path, line, record.len()));
        }
        out.push(record.iter().map(|f| f.trim().trim_start_matches('\u{feff}').trim().to_owned()).collect());
    }
    Ok(out)
}

/// Splits single lines into trimmed fields (for sniffing a table's first lines), by the csv
/// crate's own parser (`csv-core`), built once for all the lines it splits: building one
/// per line cost a small map's whole read.
pub(crate) struct LineSplitter {
    reader: csv_core::Reader,
    output: Vec<u8>,
    ends: Vec<usize>,
}

impl LineSplitter {
    pub fn new(delimiter: u8) -> Self {
        Self {
            reader: csv_core::ReaderBuilder::new().delimiter(delimiter).build(),
            output: vec![0; 1024],
            ends: vec![0; 64],
        }
    }

    /// The fields of `line`; a quote left open takes the rest of the line into its field.
    pub fn fields(&mut self, line: &str) -> Vec<String> {
        use csv_core::ReadRecordResult as R;
        self.reader.reset();
        let (mut input, mut written, mut ended) = (line.as_bytes(), 0, 0);
        loop {
            let (result, read, out, end) =
                self.reader.read_record(input, &mut self.output[written..], &mut self.ends[ended..]);
            input = &input[read..];
            written += out;
            ended += end;
            match result {
                R::InputEmpty => {} // the next call, with no input, ends the record
                R::OutputFull => self.output.resize(self.output.len() * 2, 0),
                R::OutputEndsFull => self.ends.resize(self.ends.len() * 2, 0),
                R::Record | R::End => break,
            }
        }
        if ended == 0 {
            return vec![String::new()]; // an empty line: one empty field
        }
        let mut start = 0;
        self.ends[..ended]
            .iter()
            .map(|&end| {
                let field = String::from_utf8_lossy(&self.output[start..end]).trim().to_owned();
                start = end;
                field
            })
            .collect()
    }
}

fn reader(delimiter: u8, bytes: &[u8]) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .delimiter(delimiter)
        .comment(Some(b'#'))
        .from_reader(bytes)
}

/// File line numbers of records, counted from their byte positions.
///
/// The csv crate's own line numbers do not serve: they run one behind on CRLF files (it
/// counts the LF of a CRLF when it reads the next record), leave out the blank lines it
/// skips and stay at 1 with bare-CR line ends. So rows are numbered by counting line ends up
/// to each record's first byte (past any CR/LF the record position points at).
struct LineCounter<'a> {
    data: &'a [u8],
    line_end: u8,
    /// The file line at byte `counted_to` of `data`.
    line: usize,
    counted_to: usize,
}

impl<'a> LineCounter<'a> {
    fn new(part: Part<'a>) -> Self {
        Self { data: part.bytes, line_end: part.line_end, line: part.first_line, counted_to: 0 }
    }

    /// The file line of the record at `position` (records come in file order).
    fn line_of(&mut self, position: Option<&csv::Position>) -> usize {
        let byte = position.map_or(0, csv::Position::byte);
        let mut at = usize::try_from(byte).unwrap_or(usize::MAX).min(self.data.len());
        while at < self.data.len() && (self.data[at] == b'\r' || self.data[at] == b'\n') {
            at += 1;
        }
        if at > self.counted_to {
            self.line += count_byte(&self.data[self.counted_to..at], self.line_end);
            self.counted_to = at;
        }
        self.line
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_wider_than_a_sheet_is_refused_with_its_line() {
        let wide = format!("a,b\n1,2\n{}\n", vec!["1"; MAX_COLUMNS + 1].join(","));
        let e =
            for_each_record(Path::new("wide.csv"), Part::from(wide.as_bytes(), 0, 1), b',', |_, _| Ok(()))
                .unwrap_err()
                .to_string();
        assert!(e.contains("wide.csv: line 3 has 16385 fields, more than the 16384 columns"), "{e}");
        let e = first_records(Path::new("wide.csv"), wide.as_bytes(), b',', 5).unwrap_err().to_string();
        assert!(e.contains("line 3 has 16385 fields"), "{e}");
        let fits = format!("{}\n", vec!["1"; MAX_COLUMNS].join(","));
        assert!(
            for_each_record(Path::new("w.csv"), Part::from(fits.as_bytes(), 0, 1), b',', |_, _| Ok(()))
                .is_ok()
        );
    }

    fn records(text: &str, delimiter: u8) -> Vec<(usize, Vec<String>)> {
        let mut out = Vec::new();
        for part in Part::from(text.as_bytes(), 0, 1).cut() {
            for_each_record(Path::new("t.csv"), part, delimiter, |line, r| {
                out.push((line, r.iter().map(|f| String::from_utf8_lossy(f).into_owned()).collect()));
                Ok(())
            })
            .unwrap();
        }
        out
    }

    #[test]
    fn comments_blank_lines_and_quotes_follow_one_rule_with_file_lines() {
        let text = "a;b\n# note\n  # indented note\n\n1;\"x;y\"\n\"multi\nline\";2\r\n3;4\n";
        let got = records(text, b';');
        let want: Vec<(usize, Vec<String>)> = vec![
            (1, vec!["a".into(), "b".into()]),
            (5, vec!["1".into(), "x;y".into()]),
            (6, vec!["multi\nline".into(), "2".into()]),
            (8, vec!["3".into(), "4".into()]),
        ];
        assert_eq!(got, want);
        // CRLF and bare-CR files number their lines alike.
        assert_eq!(records("a,b\r\n\r\n1,2\r\n", b',')[1].0, 3);
        assert_eq!(records("a,b\r\r1,2\r", b',')[1].0, 3);
    }

    #[test]
    fn a_large_text_is_cut_at_line_ends_and_read_as_a_serial_read() {
        use std::fmt::Write as _;
        let mut text = String::from("speed,torque\n");
        for i in 0..600_000 {
            let _ = writeln!(text, "{i},{}", i % 7);
        }
        let cut = Part::from(text.as_bytes(), 0, 1).cut();
        assert!(cut.len() > 1, "{} parts", cut.len());
        assert!(cut.iter().all(|p| p.bytes.ends_with(b"\n")));
        let got = records(&text, b',');
        assert_eq!(got.len(), 600_001);
        assert!(got.iter().enumerate().all(|(k, (line, _))| *line == k + 1));
        assert_eq!(got[600_000].1, ["599999", "1"]);
    }

    #[test]
    fn one_line_splits_into_trimmed_fields() {
        assert_eq!(LineSplitter::new(b',').fields(" a ,\"b, c\" ,"), ["a", "b, c", ""]);
        assert_eq!(LineSplitter::new(b'\t').fields("x\ty"), ["x", "y"]);
        assert_eq!(LineSplitter::new(b';').fields("\"say \"\"hi\"\"\";1"), ["say \"hi\"", "1"]);
        assert_eq!(LineSplitter::new(b',').fields(""), [""]);
        assert_eq!(LineSplitter::new(b',').fields("a,\"open"), ["a", "open"]);
        let mut splitter = LineSplitter::new(b',');
        let long = "x".repeat(5000);
        let many = vec!["1"; 300].join(",");
        assert_eq!(splitter.fields(&format!("{long},2")), [long.as_str(), "2"]);
        assert_eq!(splitter.fields(&many).len(), 300);
        assert_eq!(splitter.fields("a,b"), ["a", "b"]);
    }
}
