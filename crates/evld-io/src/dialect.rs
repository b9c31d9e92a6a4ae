//! The CSV dialect of a text table: its encoding, delimiter, decimal mark, and where the
//! header, an optional units row and the data begin.
//!
//! Excel writes `;` and a decimal comma in Italian or German locales, tab-separated text as
//! "Unicode text" (UTF-16 with a byte-order mark), and Latin-1/Windows-1252 where a header
//! holds `°` or `µ`; dynamometer and Motor-CAD exports put `#` comments or title lines above
//! the header and a row of units under it. All of that is detected here from the first lines,
//! and said in a note when it is not plain UTF-8 comma-separated text.

use crate::csv_records::LineSplitter;
use crate::error::IoError;
use crate::vocabulary::Unit;
use std::borrow::Cow;
use std::path::Path;

/// How the cells of a text table are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Dialect {
    /// Field delimiter: `,`, `;` or tab.
    pub delimiter: u8,
    /// True when numbers are written with a decimal comma (`93,2`).
    pub decimal_comma: bool,
}

/// The text of a file, decoded, with a note when the encoding was not plain UTF-8.
pub(crate) struct Decoded<'a> {
    pub text: Cow<'a, str>,
    pub note: Option<String>,
}

/// Decode a text file: UTF-8 with or without BOM, UTF-16 with BOM, else Windows-1252
/// (a superset of Latin-1 on its printable range) when the bytes are not UTF-8.
pub(crate) fn decode<'a>(path: &Path, bytes: &'a [u8]) -> Result<Decoded<'a>, IoError> {
    let not_text = |why: &str| IoError::Format {
        path: path.to_owned(),
        reason: format!("not a text (CSV) file: {why}"),
    };
    // UTF-32's byte-order marks begin as UTF-16's (FF FE 00 00): told apart first, and
    // refused (no spreadsheet writes it; read as UTF-16 it would be NUL characters).
    if bytes.starts_with(&[0xFF, 0xFE, 0, 0]) || bytes.starts_with(&[0, 0, 0xFE, 0xFF]) {
        return Err(not_text("it is UTF-32 text (its byte-order mark says so): save it as UTF-8"));
    }
    if let Some((encoding, bom)) = encoding_rs::Encoding::for_bom(bytes) {
        let body = &bytes[bom..];
        if encoding == encoding_rs::UTF_8 {
            let text = std::str::from_utf8(body)
                .map_err(|e| not_text(&format!("it starts with a UTF-8 byte-order mark but {e}")))?;
            return Ok(Decoded { text: Cow::Borrowed(text), note: None });
        }
        let text = encoding.decode_without_bom_handling_and_without_replacement(body).ok_or_else(|| {
            not_text(&format!(
                "it starts with a {} byte-order mark but is not valid {}",
                encoding.name(),
                encoding.name()
            ))
        })?;
        return Ok(Decoded {
            text: Cow::Owned(text.into_owned()),
            note: Some(format!("{}: read as {} (byte-order mark)", path.display(), encoding.name())),
        });
    }
    if bytes.contains(&0) {
        return Err(not_text("it holds NUL bytes (a binary file, or UTF-16 without a byte-order mark)"));
    }
    if let Ok(text) = std::str::from_utf8(bytes) {
        Ok(Decoded { text: Cow::Borrowed(text), note: None })
    } else {
        {
            let (text, _) = encoding_rs::WINDOWS_1252.decode_without_bom_handling(bytes);
            Ok(Decoded {
                text: Cow::Owned(text.into_owned()),
                note: Some(format!(
                    "{}: not UTF-8: read as Windows-1252 (Latin-1); save it as UTF-8 to be sure of its symbols",
                    path.display()
                )),
            })
        }
    }
}

/// One line of the text: its 1-based line number, its byte range and its text (no line end).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Line<'a> {
    pub number: usize,
    pub start: usize,
    pub end: usize,
    pub text: &'a str,
}

/// The lines of `text` from byte `from`, numbered from `first_number` (for sniffing the
/// dialect; records are read by [`crate::csv_records`]).
pub(crate) fn lines_from(text: &str, from: usize, first_number: usize) -> impl Iterator<Item = Line<'_>> {
    let bytes = text.as_bytes();
    let end_byte = crate::csv_records::line_end_of(bytes);
    let mut at = from.min(bytes.len());
    let mut number = first_number;
    std::iter::from_fn(move || {
        if at >= bytes.len() {
            return None;
        }
        let start = at;
        let stop = memchr::memchr(end_byte, &bytes[at..]).map_or(bytes.len(), |i| at + i);
        at = stop + 1;
        let mut line_end = stop;
        if line_end > start && bytes[line_end - 1] == b'\r' {
            line_end -= 1;
        }
        let line = Line { number, start, end: at.min(bytes.len()), text: &text[start..line_end] };
        number += 1;
        Some(line)
    })
}

/// The most physical lines one quoted field may span while the dialect is sniffed.
const MAX_LINES_PER_RECORD: usize = 16;

/// The first `count` records of `text` as the sniffer sees them: its lines, but a line whose
/// quotes are left open joined with the next ones until they close (a quoted line break: a
/// wrapped Excel header, a note column), at most [`MAX_LINES_PER_RECORD`]. A line whose quote
/// does not close within that stays alone, for [`prelude`] to report it at its line.
pub(crate) fn records_from(text: &str, count: usize) -> Vec<Line<'_>> {
    let lines: Vec<Line<'_>> = lines_from(text, 0, 1).take(count * MAX_LINES_PER_RECORD).collect();
    let odd = |l: &Line<'_>| memchr::memchr_iter(b'"', l.text.as_bytes()).count() % 2 == 1;
    let mut records = Vec::with_capacity(count.min(lines.len()));
    let mut i = 0;
    while i < lines.len() && records.len() < count {
        let first = &lines[i];
        let mut open = odd(first);
        let mut last = i;
        while open && last + 1 < lines.len() && last + 1 - i < MAX_LINES_PER_RECORD {
            last += 1;
            open ^= odd(&lines[last]);
        }
        if open || last == i {
            records.push(*first);
            i += 1;
        } else {
            let end_line = &lines[last];
            records.push(Line {
                number: first.number,
                start: first.start,
                end: end_line.end,
                text: &text[first.start..end_line.start + end_line.text.len()],
            });
            i = last + 1;
        }
    }
    records
}

/// A number as a cell writes it: `93.2`, `93,2` (decimal comma), `87.76%`, `1e3`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WrittenNumber {
    /// The value as written (for `87.76%`: 87.76).
    pub value: f64,
    /// True when the cell ends in `%`.
    pub percent: bool,
}

/// Read a cell as a number in the dialect, or `None` when it is not one. Digits grouped in
/// thousands are not numbers (a separator evld does not guess at): a cell with both a `.`
/// and the decimal comma, and, in a decimal-comma file, `1.000` (German Excel's one
/// thousand, which a plain parse would take for 1).
pub(crate) fn parse_number(cell: &str, decimal_comma: bool) -> Option<WrittenNumber> {
    // The usual cell, a plain number without spaces: one parse, nothing else looked at.
    if let Ok(value) = fast_float2::parse::<f64, _>(cell.as_bytes()) {
        let grouped = decimal_comma && is_grouped(cell.trim());
        return (!grouped).then_some(WrittenNumber { value, percent: false });
    }
    let cell = cell.trim();
    let (body, percent) = match cell.strip_suffix('%') {
        Some(b) => (b.trim_end(), true),
        None => (cell, false),
    };
    if body.is_empty() {
        return None;
    }
    let bytes = body.as_bytes();
    let value = if decimal_comma && bytes.contains(&b',') {
        if bytes.contains(&b'.') || bytes.len() > 64 {
            return None;
        }
        let mut buffer = [0u8; 64];
        let copy = &mut buffer[..bytes.len()];
        copy.copy_from_slice(bytes);
        for b in copy.iter_mut() {
            if *b == b',' {
                *b = b'.';
            }
        }
        fast_float2::parse::<f64, _>(&*copy).ok()?
    } else if decimal_comma && is_grouped(body) {
        return None;
    } else {
        fast_float2::parse::<f64, _>(bytes).ok()?
    };
    Some(WrittenNumber { value, percent })
}

/// Digits grouped in thousands by `.`, `,`, a space or a no-break space (`1.000`, `12,345.5`,
/// `1 000`): a sign, one to three digits not starting with 0, then groups of a separator and
/// exactly three digits, then anything (a decimal part).
pub(crate) fn is_grouped(text: &str) -> bool {
    let text = text.strip_prefix(['-', '+']).unwrap_or(text);
    let lead = text.bytes().take_while(u8::is_ascii_digit).count();
    if !(1..=3).contains(&lead) || text.starts_with('0') {
        return false;
    }
    let mut rest = &text[lead..];
    let mut groups = 0;
    while let Some(separator) =
        rest.chars().next().filter(|c| matches!(c, '.' | ',' | ' ' | '\u{a0}' | '\u{202f}'))
    {
        let after = &rest[separator.len_utf8()..];
        let digits = after.bytes().take_while(u8::is_ascii_digit).count();
        if digits != 3 {
            break;
        }
        rest = &after[3..];
        groups += 1;
    }
    groups > 0 && !rest.starts_with(|c: char| c.is_ascii_digit())
}

/// Why `text` in column `name` is not a number; a cell that runs over line ends is a quote
/// left open, said so.
/// What a cell whose text `text` reads as the non-finite `value` is: `NaN` or `inf` as
/// written, or a number beyond a double's range (a 400-digit number reads as inf: its
/// first digits shown, not `inf`).
pub(crate) fn not_finite(name: &str, value: f64, text: &str) -> String {
    let t = text.trim();
    if t.is_empty() && value.is_infinite() {
        // The cell's text is gone (a parsed cell): either is possible.
        return format!("{name} is infinite (inf, or a number beyond a double's range, about 1.8e308)");
    }
    let written = t.trim_start_matches(['+', '-']).to_ascii_lowercase();
    if value.is_nan() || written.starts_with("inf") {
        return format!("{name} {value} is not a finite number");
    }
    let shown: String = t.chars().take(17).collect();
    let more = t.chars().count().saturating_sub(17);
    let shown = if more > 0 { format!("{shown}… ({more} more characters)") } else { shown };
    format!("{name} {shown} is beyond the largest number a double holds (about 1.8e308)")
}

pub(crate) fn not_a_number(name: &str, text: &str) -> String {
    if text.contains(['\n', '\r']) {
        let first_line = text.lines().next().unwrap_or_default();
        format!(
            "{name} \"{first_line}…\" runs over line ends: the quote (\") that opens this cell is not closed"
        )
    } else if is_grouped(text) {
        format!(
            "{name} \"{text}\" is not a number: its digits look grouped in thousands; write numbers without separators (1000, not 1.000, 1,000 or 1 000)"
        )
    } else {
        format!("{name} \"{text}\" is not a number")
    }
}

/// Where a text table's parts are.
#[derive(Debug, Clone)]
pub(crate) struct Prelude {
    pub dialect: Dialect,
    /// The header cells, with a units row's units appended as ` [unit]`.
    pub header: Vec<String>,
    /// Byte offset of the first data line, and its 1-based line number.
    pub data_start: usize,
    pub data_line: usize,
    /// What was detected that a user should know (delimiter, decimal comma, skipped lines).
    pub notes: Vec<String>,
}

/// How many lines are looked at to find the header and the dialect.
const SAMPLE_LINES: usize = 64;
/// How many lines after a header candidate must agree with its field count.
const AGREEING_LINES: usize = 3;

fn is_skippable(line: &str) -> bool {
    let t = line.trim();
    t.is_empty() || t.starts_with('#')
}

fn is_units_row(fields: &[String]) -> bool {
    fields.iter().any(|f| !f.is_empty()) && fields.iter().all(|f| f.trim().is_empty() || is_unit_label(f))
}

/// A units row's cell: a unit (`rpm`, `[Nm]`, `(%)`), not a number (`1` is a number, though
/// it also names the unit of a fraction).
pub(crate) fn is_unit_label(text: &str) -> bool {
    let unit = text.trim().trim_start_matches(['[', '(']).trim_end_matches([']', ')']);
    parse_number(text, false).is_none() && Unit::parse(unit).is_some()
}

/// Find the dialect and the header of a text table.
pub(crate) fn prelude(path: &Path, text: &str) -> Result<Prelude, IoError> {
    let sample: Vec<Line<'_>> = records_from(text, SAMPLE_LINES);
    let content: Vec<&Line<'_>> = sample.iter().filter(|l| !is_skippable(l.text)).collect();
    if content.is_empty() {
        return Err(IoError::Format {
            path: path.to_owned(),
            reason: "the file is empty: a header row and data are needed".to_owned(),
        });
    }
    // For each delimiter, the first line whose field count (≥ 2) the next lines share.
    let mut best: Option<(usize, usize, u8)> = None; // (field count, header index in content, delimiter)
    for delimiter in [b'\t', b';', b','] {
        let mut splitter = LineSplitter::new(delimiter);
        let counts: Vec<usize> = content.iter().map(|l| splitter.fields(l.text).len()).collect();
        let found = (0..counts.len()).find(|&i| {
            counts[i] >= 2 && counts[i + 1..].iter().take(AGREEING_LINES).all(|&c| c == counts[i])
        });
        if let Some(i) = found {
            let better = match best {
                None => true,
                Some((count, at, _)) => i < at || (i == at && counts[i] > count),
            };
            if better {
                best = Some((counts[i], i, delimiter));
            }
        }
    }
    let Some((_, header_index, delimiter)) = best else {
        return Err(IoError::Format {
            path: path.to_owned(),
            reason: "no table found: no line and the lines after it split into the same number (2 or more) of fields at ',', ';' or tab".to_owned(),
        });
    };
    // A quote opened and not closed makes every line after it one field: say where it is.
    let unclosed = content
        .iter()
        .take(header_index + AGREEING_LINES + 1)
        .find(|l| memchr::memchr_iter(b'"', l.text.as_bytes()).count() % 2 == 1);
    if let Some(line) = unclosed {
        return Err(IoError::Format {
            path: path.to_owned(),
            reason: format!(
                "line {} opens a quote (\") it does not close: a field that starts with \" ends with \" (write \"\" for a quote inside it)",
                line.number
            ),
        });
    }
    let header_line = content[header_index];
    let mut splitter = LineSplitter::new(delimiter);
    let mut header: Vec<String> = splitter
        .fields(header_line.text)
        .iter()
        .map(|f| f.trim_start_matches('\u{feff}').to_owned())
        .collect();
    let mut notes = Vec::new();
    let skipped = content[..header_index].len();
    if skipped > 0 {
        notes.push(format!(
            "{}: {skipped} title line(s) above the header on line {} skipped",
            path.display(),
            header_line.number
        ));
    }
    // A units row directly under the header.
    let mut data_index = header_index + 1;
    if let Some(next) = content.get(header_index + 1) {
        let fields = splitter.fields(next.text);
        if is_units_row(&fields) {
            for (name, unit) in header.iter_mut().zip(&fields) {
                let unit = unit.trim().trim_start_matches(['[', '(']).trim_end_matches([']', ')']);
                if !unit.is_empty() {
                    *name = format!("{name} [{unit}]");
                }
            }
            data_index += 1;
            notes.push(format!(
                "{}: units read from the row under the header (line {})",
                path.display(),
                next.number
            ));
        }
    }
    // Decimal comma: only where the delimiter is not a comma, and some number has one.
    let decimal_comma = delimiter != b','
        && content[data_index.min(content.len())..].iter().take(SAMPLE_LINES).any(|l| {
            splitter.fields(l.text).iter().any(|f| {
                let f = f.trim().trim_end_matches('%');
                f.contains(',') && !f.contains('.') && parse_number(f, true).is_some()
            })
        });
    let delimiter_name = match delimiter {
        b'\t' => "tab",
        b';' => "';'",
        _ => "','",
    };
    if delimiter != b',' || decimal_comma {
        notes.push(format!(
            "{}: fields separated by {delimiter_name}{}",
            path.display(),
            if decimal_comma { ", decimal comma" } else { "" }
        ));
    }
    let (data_start, data_line) = match content.get(data_index) {
        Some(l) => (l.start, l.number),
        // Only a header (and units) in the sample: data, if any, after the last sampled line.
        None => sample.last().map_or((text.len(), 1), |l| {
            let after_units = content.get(data_index - 1).map_or(l.end, |u| u.end);
            (after_units, content.get(data_index - 1).map_or(l.number, |u| u.number) + 1)
        }),
    };
    Ok(Prelude { dialect: Dialect { delimiter, decimal_comma }, header, data_start, data_line, notes })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pre(text: &str) -> Prelude {
        prelude(Path::new("t.csv"), text).unwrap()
    }

    #[test]
    fn each_delimiter_and_the_decimal_comma_are_found() {
        let p = pre("speed_rpm,torque_nm,efficiency_pct\n1000,10.5,93.2\n2000,10,94\n");
        assert_eq!(p.dialect, Dialect { delimiter: b',', decimal_comma: false });
        let p = pre("speed_rpm;torque_nm;efficiency_pct\n1000;10,5;93,2\n2000;10;94\n");
        assert_eq!(p.dialect, Dialect { delimiter: b';', decimal_comma: true });
        let p = pre("speed_rpm\ttorque_nm\tefficiency_pct\r\n1000\t10,5\t93,2\r\n");
        assert_eq!(p.dialect, Dialect { delimiter: b'\t', decimal_comma: true });
        let p = pre("speed_rpm;torque_nm;efficiency_pct\n1000;10.5;93.2\n");
        assert_eq!(p.dialect, Dialect { delimiter: b';', decimal_comma: false });
        assert_eq!(p.header, ["speed_rpm", "torque_nm", "efficiency_pct"]);
    }

    #[test]
    fn comments_titles_and_a_units_row_are_read_around_the_header() {
        let p = pre(
            "# exported by a dyno\nMotor map, test 4\n\nspeed,torque,eff\nrpm,Nm,%\n1000,10,90\n2000,10,91\n",
        );
        assert_eq!(p.header, ["speed [rpm]", "torque [Nm]", "eff [%]"]);
        assert_eq!(p.data_line, 6);
        assert!(p.notes.iter().any(|n| n.contains("title line")), "{:?}", p.notes);
    }

    #[test]
    fn numbers_are_read_in_the_dialect() {
        assert_eq!(parse_number("93,2", true), Some(WrittenNumber { value: 93.2, percent: false }));
        assert_eq!(parse_number(" 87.76% ", false), Some(WrittenNumber { value: 87.76, percent: true }));
        assert_eq!(parse_number("1.234,5", true), None);
        assert_eq!(parse_number("abc", false), None);
        assert_eq!(parse_number("", false), None);
        assert_eq!(parse_number("-1e3", false).map(|n| n.value), Some(-1000.0));
        // Thousands grouped with a dot in a decimal-comma file are refused, not read as 1.
        assert_eq!(parse_number("1.000", true), None);
        assert_eq!(parse_number("12.500", true), None);
        assert_eq!(parse_number("1.000", false).map(|n| n.value), Some(1.0));
        assert_eq!(parse_number("0.950", true).map(|n| n.value), Some(0.95));
        assert_eq!(parse_number("1.5", true).map(|n| n.value), Some(1.5));
        assert_eq!(parse_number("1.000 %", true), None);
    }

    #[test]
    fn digits_grouped_in_thousands_are_recognised() {
        for grouped in ["1.000", "12,345", "1 000", "-1.000.000", "1\u{a0}000,5", "123,456.7", "9\u{202f}999"]
        {
            assert!(is_grouped(grouped), "{grouped}");
        }
        for plain in ["1000", "1.5", "0.950", "1.0000", "1234.567", "10,5", "", "-", ".000", "1.00"] {
            assert!(!is_grouped(plain), "{plain}");
        }
    }

    #[test]
    fn encodings_are_decoded_and_said() {
        let latin1 = b"speed [min\xb9],torque [N\xb7m]\n";
        let d = decode(Path::new("l.csv"), latin1).unwrap();
        assert!(d.text.contains("N·m") && d.note.unwrap().contains("Windows-1252"));
        let mut utf16 = vec![0xff, 0xfe];
        for u in "a,b\n1,2\n".encode_utf16() {
            utf16.extend_from_slice(&u.to_le_bytes());
        }
        let d = decode(Path::new("u.csv"), &utf16).unwrap();
        assert_eq!(d.text, "a,b\n1,2\n");
        let d = decode(Path::new("b.csv"), b"\xef\xbb\xbfa,b\n").unwrap();
        assert_eq!(d.text, "a,b\n");
        assert!(d.note.is_none());
        assert!(decode(Path::new("p.csv"), b"\x89PNG\0\0").is_err());
    }
}
