//! Where an input's bytes come from: a file; a file bundled into the program at build time
//! (`bundled:cycles/wltc_class3b.csv`), so that an installed binary or wheel carries its
//! default car, cycles and stand-in map wherever it is copied; or bytes in memory given a
//! name for the length of one read ([`with_input_bytes`]: a DataFrame handed over by Python).
//! Each is read through the same readers as a file on disk, by its name: every message and
//! output names it, and `evld bundled --extract DIR` writes the bundled files out for editing.

use std::cell::RefCell;
use std::io::{Cursor, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::IoError;

/// The prefix of a bundled file's name.
pub const BUNDLED_PREFIX: &str = "bundled:";

/// A file compiled into the program.
#[derive(Debug, Clone, Copy)]
pub struct BundledFile {
    /// Its name, `bundled:` and its path under the repository's `data/`.
    pub name: &'static str,
    /// What it is, in a few words.
    pub what: &'static str,
    /// Its bytes.
    pub bytes: &'static [u8],
}

impl BundledFile {
    /// Its path under `data/` (the name without `bundled:`).
    pub fn relative_path(&self) -> &'static str {
        &self.name[BUNDLED_PREFIX.len()..]
    }
}

macro_rules! bundle {
    ($relative:literal, $what:literal) => {
        BundledFile {
            name: concat!("bundled:", $relative),
            what: $what,
            bytes: include_bytes!(concat!("../../../data/", $relative)),
        }
    };
}

/// Every bundled file.
pub const BUNDLED_FILES: &[BundledFile] = &[
    bundle!("cycles/wltc_class3b.csv", "WLTC class 3b (UN GTR No. 15), the default cycle"),
    bundle!("cycles/wltc_class3a.csv", "WLTC class 3a (UN GTR No. 15)"),
    bundle!("cycles/nedc.csv", "NEDC (UNECE R101)"),
    bundle!("cycles/udds.csv", "EPA UDDS (city)"),
    bundle!("cycles/hwfet.csv", "EPA HWFET (highway)"),
    bundle!("cycles/us06.csv", "EPA US06 (aggressive)"),
    bundle!("cycles/SOURCES.md", "where the cycles come from"),
    bundle!("vehicles/thesis_city_car.toml", "the thesis's city car, the default vehicle"),
    bundle!("vehicles/epa_test_car_example.toml", "a vehicle file from EPA test-car-list fields"),
    bundle!(
        "vehicles/epa/22-tstcar-dev-electric.csv",
        "EPA's 2022 test car list, battery-electric development rows"
    ),
    bundle!("vehicles/epa/SOURCES.md", "where the EPA test car list comes from"),
    bundle!("motors/s3m3_standin.xlsx", "the stand-in motor map (thesis workbook layout), the default motor"),
    bundle!("motors/s3m3_standin_map.csv", "the stand-in map as a long CSV"),
    bundle!("motors/s3m3_standin_envelope.csv", "the stand-in's torque envelope"),
    bundle!("motors/README.md", "what the stand-in map is"),
    bundle!(
        "motors/generic/fastsim_bolt_ev_power_curve.csv",
        "FASTSim's 2020 Bolt EV η(P) curve (certify's generic motor)"
    ),
    bundle!("motors/generic/SOURCES.md", "where the generic curve comes from"),
    bundle!("certify/calibration.toml", "certify's bundled calibration (drive factor, AC/DC)"),
    bundle!(
        "fastsim/2022_Renault_Zoe_ZE50_R135.yaml",
        "FASTSim 3.1's 2022 Renault Zoe (export --to fastsim3's base vehicle)"
    ),
    bundle!("fastsim/SOURCES.md", "where the FASTSim vehicle comes from, its licence"),
];

/// The bundled file `path` names, if it names one.
pub fn bundled_file(path: &Path) -> Option<&'static BundledFile> {
    let name = path.to_str()?;
    BUNDLED_FILES.iter().find(|f| f.name == name)
}

/// True when `path` is written as a bundled name (`bundled:…`), known or not.
pub fn is_bundled_name(path: &Path) -> bool {
    path.to_str().is_some_and(|p| p.starts_with(BUNDLED_PREFIX))
}

/// The bundled file `path` names, an error when it is written as a bundled name that no
/// bundled file has, `None` for any other path.
pub(crate) fn bundled_or_error(path: &Path) -> Result<Option<&'static BundledFile>, IoError> {
    if !is_bundled_name(path) {
        return Ok(None);
    }
    bundled_file(path).map(Some).ok_or_else(|| IoError::Format {
        path: path.to_owned(),
        reason: format!(
            "no file bundled into evld has this name; the bundled files are: {}",
            BUNDLED_FILES.iter().map(|f| f.name).collect::<Vec<_>>().join(", ")
        ),
    })
}

thread_local! {
    /// The in-memory inputs of the reads under way on this thread, by name, innermost last.
    static IN_MEMORY: RefCell<Vec<(PathBuf, Arc<[u8]>)>> = const { RefCell::new(Vec::new()) };
}

/// Run `read` with `name` standing for `bytes`: every reader given the path `name` inside it
/// reads these bytes as it would a file of that name (its extension chooses the reader; its
/// name is the file's in every message). The name is forgotten when `read` returns or
/// unwinds. The readers open their inputs on the calling thread, so the name is this thread's.
pub fn with_input_bytes<R>(name: &Path, bytes: Arc<[u8]>, read: impl FnOnce() -> R) -> R {
    struct Forget;
    impl Drop for Forget {
        fn drop(&mut self) {
            IN_MEMORY.with(|m| m.borrow_mut().pop());
        }
    }
    IN_MEMORY.with(|m| m.borrow_mut().push((name.to_owned(), bytes)));
    let _forget = Forget;
    read()
}

/// An input's bytes held by the program: a bundled file's, or an in-memory input's.
#[derive(Debug, Clone)]
pub(crate) enum HeldBytes {
    /// A bundled file's.
    Bundled(&'static [u8]),
    /// An in-memory input's ([`with_input_bytes`]).
    Memory(Arc<[u8]>),
}

impl HeldBytes {
    /// The bytes.
    pub(crate) fn as_slice(&self) -> &[u8] {
        match self {
            Self::Bundled(b) => b,
            Self::Memory(b) => b,
        }
    }
}

/// The bytes the program holds for `path` (an in-memory input of that name, else a bundled
/// file), `None` for a file to read from disk, an error for an unknown bundled name.
pub(crate) fn held_bytes(path: &Path) -> Result<Option<HeldBytes>, IoError> {
    let memory = IN_MEMORY.with(|m| m.borrow().iter().rev().find(|(n, _)| n == path).map(|(_, b)| b.clone()));
    if let Some(bytes) = memory {
        return Ok(Some(HeldBytes::Memory(bytes)));
    }
    Ok(bundled_or_error(path)?.map(|f| HeldBytes::Bundled(f.bytes)))
}

/// True when `path` names bytes the program holds or a bundled name (known or not): no file
/// system check applies to it.
pub(crate) fn is_held(path: &Path) -> bool {
    is_bundled_name(path) || IN_MEMORY.with(|m| m.borrow().iter().any(|(n, _)| n == path))
}

/// One column of a table held in memory: numbers (NaN an empty cell) or text cells (`None`
/// an empty cell).
#[derive(Debug, Clone, Copy)]
pub enum MemoryColumn<'a> {
    /// Numbers.
    Numbers(&'a [f64]),
    /// Text, as a spreadsheet or a CSV file would hold it (a units row, a note).
    Text(&'a [Option<String>]),
}

impl MemoryColumn<'_> {
    fn len(&self) -> usize {
        match self {
            Self::Numbers(v) => v.len(),
            Self::Text(v) => v.len(),
        }
    }
}

/// A table held in memory (a DataFrame's column names and columns) as the CSV file it would
/// be saved as: the header of the names, a row per element, numbers at full precision
/// (shortest round trip). Read through [`with_input_bytes`], it meets the same header
/// vocabulary, units rows and unit inference as a file, and its row *n* is the file's line
/// *n* (the names are row 1).
///
/// # Errors
/// [`IoError::Format`] naming `name` when the names and columns differ in number or the
/// columns in length.
pub fn memory_table_csv(
    name: &Path,
    names: &[String],
    columns: &[MemoryColumn<'_>],
) -> Result<Arc<[u8]>, IoError> {
    let bad = |reason: String| IoError::Format { path: name.to_owned(), reason };
    if names.len() != columns.len() {
        return Err(bad(format!("{} column names for {} columns", names.len(), columns.len())));
    }
    let rows = columns.first().map_or(0, MemoryColumn::len);
    if let Some((i, c)) = columns.iter().enumerate().find(|(_, c)| c.len() != rows) {
        return Err(bad(format!(
            "column '{}' has {} values where '{}' has {rows}: the columns must be as long as each other",
            names[i],
            c.len(),
            names[0]
        )));
    }
    let mut out = String::with_capacity(rows * columns.len() * 12 + 64);
    let push_field = |out: &mut String, field: &str| {
        if field.contains([',', '"', '\n', '\r']) {
            out.push('"');
            out.push_str(&field.replace('"', "\"\""));
            out.push('"');
        } else {
            out.push_str(field);
        }
    };
    for (i, n) in names.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        push_field(&mut out, n);
    }
    out.push('\n');
    for row in 0..rows {
        for (i, c) in columns.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            match c {
                MemoryColumn::Numbers(v) if v[row].is_nan() => {}
                MemoryColumn::Numbers(v) => {
                    use std::fmt::Write as _;
                    let _ = write!(out, "{}", v[row]);
                }
                MemoryColumn::Text(v) => push_field(&mut out, v[row].as_deref().unwrap_or("")),
            }
        }
        out.push('\n');
    }
    Ok(Arc::from(out.into_bytes()))
}

/// A reader over an input's bytes: a file on disk (buffered, streamed) or bytes the program
/// holds ([`held_bytes`]).
#[derive(Debug)]
pub(crate) enum InputReader {
    /// A file on disk.
    File(std::io::BufReader<std::fs::File>),
    /// A bundled file's bytes.
    Bundled(Cursor<&'static [u8]>),
    /// An in-memory input's bytes.
    Memory(Cursor<Arc<[u8]>>),
}

impl InputReader {
    /// Open `path`: the bytes the program holds for it, else the file.
    pub(crate) fn open(path: &Path) -> Result<Self, IoError> {
        match held_bytes(path)? {
            Some(HeldBytes::Bundled(b)) => return Ok(Self::Bundled(Cursor::new(b))),
            Some(HeldBytes::Memory(b)) => return Ok(Self::Memory(Cursor::new(b))),
            None => {}
        }
        let file =
            std::fs::File::open(path).map_err(|source| IoError::Open { path: path.to_owned(), source })?;
        Ok(Self::File(std::io::BufReader::new(file)))
    }
}

impl Read for InputReader {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        match self {
            Self::File(f) => f.read(buf),
            Self::Bundled(c) => c.read(buf),
            Self::Memory(c) => c.read(buf),
        }
    }
}

impl Seek for InputReader {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        match self {
            Self::File(f) => f.seek(pos),
            Self::Bundled(c) => c.seek(pos),
            Self::Memory(c) => c.seek(pos),
        }
    }
}

/// A workbook being read, from a file or a bundled file.
pub(crate) type Workbook = calamine::Sheets<InputReader>;

/// Open a workbook by its name's extension, as `calamine::open_workbook_auto` does for a
/// path, from a file or a bundled file ([`InputReader`]). The outer error is the input's
/// (it cannot be opened), the inner one calamine's (it is no such workbook).
pub(crate) fn open_workbook_by_name(path: &Path) -> Result<Result<Workbook, calamine::Error>, IoError> {
    use calamine::{Error, Ods, Sheets, Xls, Xlsb, Xlsx, open_workbook_from_rs as from};
    let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let reader = InputReader::open(path)?;
    Ok(match extension.as_deref() {
        Some("xls" | "xla") => from::<Xls<_>, _>(reader).map(Sheets::Xls).map_err(Error::Xls),
        Some("xlsx" | "xlsm" | "xlam") => from::<Xlsx<_>, _>(reader).map(Sheets::Xlsx).map_err(Error::Xlsx),
        Some("xlsb") => from::<Xlsb<_>, _>(reader).map(Sheets::Xlsb).map_err(Error::Xlsb),
        Some("ods") => from::<Ods<_>, _>(reader).map(Sheets::Ods).map_err(Error::Ods),
        _ => {
            if let Ok(w) = from::<Xls<_>, _>(reader) {
                Ok(Sheets::Xls(w))
            } else if let Ok(w) = from::<Xlsx<_>, _>(InputReader::open(path)?) {
                Ok(Sheets::Xlsx(w))
            } else if let Ok(w) = from::<Xlsb<_>, _>(InputReader::open(path)?) {
                Ok(Sheets::Xlsb(w))
            } else if let Ok(w) = from::<Ods<_>, _>(InputReader::open(path)?) {
                Ok(Sheets::Ods(w))
            } else {
                Err(Error::Msg("Cannot detect file format"))
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_names_are_unique_and_keep_the_file_stem() {
        for (i, file) in BUNDLED_FILES.iter().enumerate() {
            assert!(BUNDLED_FILES[..i].iter().all(|f| f.name != file.name), "{}", file.name);
            let stem = Path::new(file.name).file_stem().unwrap();
            assert_eq!(Some(stem), Path::new(file.relative_path()).file_stem(), "{}", file.name);
            assert!(!file.bytes.is_empty());
        }
    }

    #[test]
    fn an_unknown_bundled_name_is_refused_with_the_list() {
        let e = bundled_or_error(Path::new("bundled:cycles/artemis.csv")).unwrap_err().to_string();
        assert!(e.starts_with("bundled:cycles/artemis.csv: no file bundled"), "{e}");
        assert!(e.contains("bundled:cycles/udds.csv"), "{e}");
        assert!(bundled_or_error(Path::new("data/cycles/udds.csv")).unwrap().is_none());
    }

    #[test]
    fn a_memory_table_is_the_csv_file_it_would_be_saved_as() {
        let name = Path::new("the map table");
        let names = ["Speed [rpm]".to_owned(), "M, shaft".to_owned(), "eta".to_owned()];
        let text = [Some("Nm".to_owned()), Some("1\"2".to_owned()), None];
        let csv = memory_table_csv(
            name,
            &names,
            &[
                MemoryColumn::Numbers(&[0.1, 1e-7, f64::NAN]),
                MemoryColumn::Text(&text),
                MemoryColumn::Numbers(&[0.93, 1.0 / 3.0, 95.0]),
            ],
        )
        .unwrap();
        assert_eq!(
            std::str::from_utf8(&csv).unwrap(),
            "Speed [rpm],\"M, shaft\",eta\n0.1,Nm,0.93\n0.0000001,\"1\"\"2\",0.3333333333333333\n,,95\n"
        );
        let e =
            memory_table_csv(name, &names[..2], &[MemoryColumn::Numbers(&[1.0]), MemoryColumn::Numbers(&[])]);
        assert!(
            e.unwrap_err().to_string().contains("column 'M, shaft' has 0 values where 'Speed [rpm]' has 1")
        );
    }

    #[test]
    fn an_in_memory_input_is_read_by_its_name_only_inside_its_scope() {
        let name = Path::new("the map table.csv");
        let bytes: Arc<[u8]> = Arc::from(&b"speed_rpm,torque_nm\n1,2\n"[..]);
        let inside = with_input_bytes(name, bytes, || {
            let mut text = String::new();
            InputReader::open(name).unwrap().read_to_string(&mut text).unwrap();
            (text, is_held(name))
        });
        assert_eq!(inside, ("speed_rpm,torque_nm\n1,2\n".to_owned(), true));
        assert!(!is_held(name));
        assert!(held_bytes(name).unwrap().is_none());
        let unwound =
            std::panic::catch_unwind(|| with_input_bytes(name, Arc::from(&b""[..]), || panic!("read")));
        assert!(unwound.is_err() && !is_held(name));
    }
}
