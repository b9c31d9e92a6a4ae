//! Outputs: staged in memory, written to temporary files beside their targets, then renamed,
//! so a failed run never leaves a half-written or mixed set of files.

use crate::error::IoError;
use crate::units::{j_to_wh, mps_to_kmh, radps_to_rpm};
use evld_sim::{SimTrace, StepRecord};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A set of files to write together, and the run's inputs, which none of them may replace.
#[derive(Debug, Default)]
pub struct OutputSet<'a> {
    files: Vec<(PathBuf, Content<'a>)>,
    inputs: Vec<PathBuf>,
}

/// What a path names on disk, by following its links: (device, inode) on Unix, else its
/// canonical path; `None` when nothing is there yet.
fn identity(path: &Path) -> Option<(u64, u64, PathBuf)> {
    let meta = std::fs::metadata(path).ok()?;
    let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        Some((meta.dev(), meta.ino(), canonical))
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        Some((0, 0, canonical))
    }
}

/// What a non-regular file is, in words (`None` for a regular file).
pub(crate) fn special_kind(meta: &std::fs::Metadata) -> Option<&'static str> {
    let kind = meta.file_type();
    if kind.is_file() {
        return None;
    }
    if kind.is_dir() {
        return Some("a folder");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if kind.is_char_device() {
            return Some("a character device");
        }
        if kind.is_block_device() {
            return Some("a block device");
        }
        if kind.is_socket() {
            return Some("a socket");
        }
    }
    Some("not a regular file")
}

/// A staged file's content: bytes, or a function that streams them (for outputs too large
/// to hold twice in memory).
enum Content<'a> {
    Bytes(Vec<u8>),
    Stream(Streamer<'a>),
}

/// Writes a file's content at commit time.
type Streamer<'a> = Box<dyn FnOnce(&mut dyn Write) -> std::io::Result<()> + 'a>;

impl std::fmt::Debug for Content<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Bytes(b) => write!(f, "{} bytes", b.len()),
            Self::Stream(_) => f.write_str("stream"),
        }
    }
}

impl<'a> OutputSet<'a> {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stage `bytes` for `path`.
    pub fn add(&mut self, path: impl Into<PathBuf>, bytes: Vec<u8>) {
        self.files.push((path.into(), Content::Bytes(bytes)));
    }

    /// Stage a file whose content `write` streams at commit time (into the temporary file,
    /// through a buffer).
    pub fn add_stream(
        &mut self,
        path: impl Into<PathBuf>,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()> + 'a,
    ) {
        self.files.push((path.into(), Content::Stream(Box::new(write))));
    }

    /// The staged paths, in order.
    pub fn paths(&self) -> impl Iterator<Item = &Path> {
        self.files.iter().map(|(p, _)| p.as_path())
    }

    /// Mark `path` an input of the run: committing refuses to replace it (the same file by
    /// any name: a link, a relative path, a hard link).
    pub fn protect(&mut self, path: impl Into<PathBuf>) {
        self.inputs.push(path.into());
    }

    /// Refuse, before anything is written, an output that is an input of the run, or that
    /// exists and is not a regular file (a folder, a device, a FIFO).
    fn check_targets(&self) -> Result<(), IoError> {
        let inputs: Vec<(&PathBuf, (u64, u64, PathBuf))> =
            self.inputs.iter().filter_map(|p| identity(p).map(|id| (p, id))).collect();
        for (path, _) in &self.files {
            let refuse = |reason: String| Err(IoError::Refused { path: path.clone(), reason });
            let Ok(meta) = std::fs::metadata(path) else { continue };
            if let Some(kind) = special_kind(&meta) {
                return refuse(format!("is {kind}, not a file evld may replace: give another --out"));
            }
            let Some(out) = identity(path) else { continue };
            if let Some((input, _)) =
                inputs.iter().find(|(_, id)| (cfg!(unix) && id.0 == out.0 && id.1 == out.1) || id.2 == out.2)
            {
                return refuse(format!(
                    "is {} an input of this run: writing it would replace it; give another --out",
                    if *input == path {
                        "also".to_owned()
                    } else {
                        format!("the same file as {},", input.display())
                    }
                ));
            }
        }
        Ok(())
    }

    /// Write every file: first all to temporary files in their target folders, then rename
    /// each into place. If any write fails, no target is touched; an output that is an input
    /// of the run ([`Self::protect`]) or an existing non-regular file is refused first.
    ///
    /// `fail_after` injects a failure for tests: stop with an error after that many temporary
    /// files.
    pub fn commit_with(self, fail_after: Option<usize>) -> Result<Vec<PathBuf>, IoError> {
        self.commit_with_hook(|i, path| {
            if fail_after == Some(i) {
                return Err(IoError::Write {
                    path: path.to_owned(),
                    source: std::io::Error::other("injected failure (test)"),
                });
            }
            Ok(())
        })
    }

    /// [`Self::commit_with`] calling `before_file(i, target)` before the i-th file is staged
    /// (an error stops the commit, nothing written): the CLI's tests inject a failure or a
    /// pause there. Staged temporaries are listed for [`remove_staged_temporaries`] until
    /// they are renamed or removed.
    pub fn commit_with_hook(
        self,
        mut before_file: impl FnMut(usize, &Path) -> Result<(), IoError>,
    ) -> Result<Vec<PathBuf>, IoError> {
        self.check_targets()?;
        let listed = StagedGuard::default();
        let mut staged = Vec::with_capacity(self.files.len());
        for (i, (path, content)) in self.files.into_iter().enumerate() {
            before_file(i, &path)?;
            let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
            std::fs::create_dir_all(dir).map_err(|source| IoError::Write { path: path.clone(), source })?;
            let mut builder = tempfile::Builder::new();
            builder.prefix(".evld-").suffix(".tmp");
            // Outputs are meant to be shared: ordinary rw-r--r-- (before the umask), not the
            // private mode of a temporary file.
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                builder.permissions(std::fs::Permissions::from_mode(0o644));
            }
            let mut tmp =
                builder.tempfile_in(dir).map_err(|source| IoError::Write { path: path.clone(), source })?;
            listed.list(tmp.path());
            let result = match content {
                Content::Bytes(bytes) => tmp.write_all(&bytes),
                Content::Stream(write) => {
                    let mut buffered = std::io::BufWriter::with_capacity(1 << 20, tmp.as_file_mut());
                    write(&mut buffered).and_then(|()| buffered.flush())
                }
            };
            result
                .and_then(|()| tmp.as_file().sync_data())
                .map_err(|source| IoError::Write { path: path.clone(), source })?;
            staged.push((path, tmp));
        }
        let mut written = Vec::with_capacity(staged.len());
        for (path, tmp) in staged {
            tmp.persist(&path).map_err(|e| IoError::Write { path: path.clone(), source: e.error })?;
            written.push(path);
        }
        Ok(written)
    }

    /// Write every file (see [`Self::commit_with`]).
    pub fn commit(self) -> Result<Vec<PathBuf>, IoError> {
        self.commit_with(None)
    }
}

/// Temporary files staged by any commit of the process and not yet renamed or removed: what a
/// signal handler removes before the process ends ([`remove_staged_temporaries`]).
static STAGED: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// One commit's entries in [`STAGED`], taken out when the commit ends (its temporaries are
/// then renamed, or removed by their own drop).
#[derive(Default)]
struct StagedGuard {
    paths: std::cell::RefCell<Vec<PathBuf>>,
}

impl StagedGuard {
    fn list(&self, path: &Path) {
        self.paths.borrow_mut().push(path.to_owned());
        STAGED.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push(path.to_owned());
    }
}

impl Drop for StagedGuard {
    fn drop(&mut self) {
        let mine = self.paths.borrow();
        STAGED.lock().unwrap_or_else(std::sync::PoisonError::into_inner).retain(|p| !mine.contains(p));
    }
}

/// Remove every temporary a commit has staged and not yet renamed (for a handler of SIGINT
/// or SIGTERM, which ends the process before the commit can clean up); how many were removed.
pub fn remove_staged_temporaries() -> usize {
    let staged = std::mem::take(&mut *STAGED.lock().unwrap_or_else(std::sync::PoisonError::into_inner));
    staged.iter().filter(|p| std::fs::remove_file(p).is_ok()).count()
}

/// The two-digit strings 00, 01, …, 99, for writing numbers two digits at a time.
const PAIRS: &[u8; 200] = b"0001020304050607080910111213141516171819\
2021222324252627282930313233343536373839\
4041424344454647484950515253545556575859\
6061626364656667686970717273747576777879\
8081828384858687888990919293949596979899";

/// Append `value` with `decimals` decimals, byte for byte as `format!("{value:.decimals$}")`
/// prints it (the one fixed-decimal formatter of every output), by integer arithmetic wherever
/// the rounding is decided by the computed value (its scaled fraction farther than its
/// rounding error from ½), and by std's exact path elsewhere: std's exact formatting falls
/// back to a slow big-number path for many values, which dominated writing million-row
/// outputs. The sign as std prints it (also of a value that rounds to zero: `-0.00`). Into
/// bytes: outputs are assembled as bytes (a `String` sink costs a UTF-8 check a number).
pub fn push_fixed(out: &mut Vec<u8>, value: f64, decimals: u32) {
    use std::io::Write as _;
    const POWERS: [f64; 16] =
        [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15];
    let Some(&scale) = POWERS.get(decimals as usize) else {
        let _ = write!(out, "{value:.prec$}", prec = decimals as usize);
        return;
    };
    let scaled = value * scale;
    if !scaled.is_finite() || scaled.abs() >= 9.0e15 {
        let _ = write!(out, "{value:.prec$}", prec = decimals as usize);
        return;
    }
    // Round without a libm call: |scaled| < 9e15 < 2^53, so the integer part truncates
    // exactly and the fraction |scaled| − trunc is exact.
    let magnitude = scaled.abs();
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let truncated = magnitude as u64;
    #[allow(clippy::cast_precision_loss)]
    let fraction = magnitude - truncated as f64;
    // `scaled` is value·10^d rounded once (10^d is exact), so it is within half an ulp,
    // |scaled|·2⁻⁵³, of the exact product: a fraction farther than that from ½ rounds the
    // same way as the exact value. Closer, only the exact value can say.
    if (fraction - 0.5).abs() <= magnitude * f64::EPSILON {
        let _ = write!(out, "{value:.prec$}", prec = decimals as usize);
        return;
    }
    let mut m = truncated + u64::from(fraction >= 0.5);
    let negative = value.is_sign_negative();
    // Digits from the right into one buffer, two at a time, then a single push: sign,
    // integer part, point, zero-padded fraction.
    let mut buf = [0_u8; 24];
    let mut i = buf.len();
    let mut left = decimals;
    while left >= 2 {
        let pair = (m % 100) as usize * 2;
        m /= 100;
        i -= 2;
        buf[i..i + 2].copy_from_slice(&PAIRS[pair..pair + 2]);
        left -= 2;
    }
    if left == 1 {
        i -= 1;
        buf[i] = b'0' + (m % 10) as u8;
        m /= 10;
    }
    if decimals > 0 {
        i -= 1;
        buf[i] = b'.';
    }
    loop {
        if m >= 10 {
            let pair = (m % 100) as usize * 2;
            m /= 100;
            i -= 2;
            buf[i..i + 2].copy_from_slice(&PAIRS[pair..pair + 2]);
            if m == 0 {
                // A leading zero of the last pair (e.g. 05): drop it.
                if buf[i] == b'0' {
                    i += 1;
                }
                break;
            }
        } else {
            i -= 1;
            buf[i] = b'0' + m as u8;
            break;
        }
    }
    if negative {
        i -= 1;
        buf[i] = b'-';
    }
    out.extend_from_slice(&buf[i..]);
}

/// trace.csv's columns, in order.
pub const TRACE_COLUMNS: [&str; 36] = [
    "time_s",
    "reference_speed_mps",
    "speed_mps",
    "speed_kmh",
    "speed_error_mps",
    "proportional",
    "integral",
    "derivative",
    "command",
    "shaft_speed_radps",
    "shaft_speed_rpm",
    "road_load_n",
    "traction_limit_n",
    "braking_limit_n",
    "demanded_force_n",
    "applied_force_n",
    "available_torque_nm",
    "torque_nm",
    "limit_flag",
    "torque_limit_line_nm",
    "power_limit_line_w",
    "base_loss_w",
    "copper_loss_w",
    "iron_loss_w",
    "windage_loss_w",
    "total_loss_w",
    "efficiency_frac",
    "mechanical_power_w",
    "battery_power_w",
    "battery_current_a",
    "soc_frac",
    "battery_energy_wh",
    "step_mean_speed_mps",
    "other_loss_w",
    "feed_forward_n",
    "grade_force_n",
];

/// How trace.csv prints a column: std's shortest form, an integer, or fixed decimals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TraceFormat {
    /// std's `Display` (the time).
    Shortest,
    /// An integer (the limit flag).
    Integer,
    /// Fixed decimals.
    Fixed(u32),
}

/// One sample's trace.csv values with their formats, in [`TRACE_COLUMNS`]' order;
/// `battery_energy_j` is the energy drawn before the sample. A value without meaning (the
/// efficiency at no power) is NaN, printed as an empty cell.
fn trace_row(s: &StepRecord, battery_energy_j: f64) -> [(f64, TraceFormat); 36] {
    use TraceFormat::{Fixed, Integer, Shortest};
    [
        (s.time_s, Shortest),
        (s.reference_speed_mps, Fixed(6)),
        (s.speed_mps, Fixed(6)),
        (mps_to_kmh(s.speed_mps), Fixed(4)),
        (s.speed_error_mps, Fixed(6)),
        (s.proportional, Fixed(6)),
        (s.integral, Fixed(6)),
        (s.derivative, Fixed(6)),
        (s.command, Fixed(6)),
        (s.shaft_speed_radps, Fixed(4)),
        (radps_to_rpm(s.shaft_speed_radps), Fixed(2)),
        (s.road_load_n, Fixed(4)),
        (s.traction_limit_n, Fixed(4)),
        (s.braking_limit_n, Fixed(4)),
        (s.demanded_force_n, Fixed(4)),
        (s.applied_force_n, Fixed(4)),
        (s.available_torque_nm, Fixed(4)),
        (s.torque_nm, Fixed(4)),
        (f64::from(s.limit.flag()), Integer),
        (s.torque_limit_line_nm, Fixed(4)),
        (s.power_limit_line_w, Fixed(3)),
        (s.losses.base_w, Fixed(3)),
        (s.losses.copper_w, Fixed(3)),
        (s.losses.iron_w, Fixed(3)),
        (s.losses.windage_w, Fixed(3)),
        (s.losses.total_w, Fixed(3)),
        (s.efficiency_frac.unwrap_or(f64::NAN), Fixed(6)),
        (s.mechanical_power_w, Fixed(3)),
        (s.battery_power_w, Fixed(3)),
        (s.battery_current_a, Fixed(4)),
        (s.soc_frac, Fixed(8)),
        (j_to_wh(battery_energy_j), Fixed(6)),
        (s.step_mean_speed_mps, Fixed(6)),
        (s.losses.other_w, Fixed(3)),
        (s.feed_forward_n, Fixed(4)),
        (s.grade_force_n, Fixed(4)),
    ]
}

/// Every sample's [`trace_row`], with the energy drawn before it.
fn trace_rows(trace: &SimTrace) -> impl Iterator<Item = [(f64, TraceFormat); 36]> + '_ {
    let energy_before_j = trace.running_integral(|s| s.battery_power_w);
    trace.records().iter().zip(energy_before_j).map(|(s, energy_j)| trace_row(s, energy_j))
}

/// trace.csv's columns as full-precision numbers, in [`TRACE_COLUMNS`]' order (NaN where
/// trace.csv has an empty cell): the same values the file prints rounded.
pub fn trace_columns(trace: &SimTrace) -> Vec<(&'static str, Vec<f64>)> {
    let mut columns: Vec<(&'static str, Vec<f64>)> =
        TRACE_COLUMNS.iter().map(|&name| (name, Vec::with_capacity(trace.len()))).collect();
    for row in trace_rows(trace) {
        for ((_, values), (value, _)) in columns.iter_mut().zip(row) {
            values.push(value);
        }
    }
    columns
}

/// trace.csv: one row per sample, SI units in the header names (plus km/h and rpm columns for
/// reading by eye).
pub fn trace_csv(trace: &SimTrace) -> Vec<u8> {
    use std::io::Write as _;
    let mut out: Vec<u8> = Vec::with_capacity(trace.len() * 400);
    out.extend_from_slice(TRACE_COLUMNS.join(",").as_bytes());
    out.push(b'\n');
    for row in trace_rows(trace) {
        for (i, (value, format)) in row.into_iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            match format {
                TraceFormat::Shortest => {
                    let _ = write!(out, "{value}");
                }
                TraceFormat::Integer => {
                    let _ = write!(out, "{}", value as i64);
                }
                TraceFormat::Fixed(_) if value.is_nan() => {}
                TraceFormat::Fixed(decimals) => push_fixed(&mut out, value, decimals),
            }
        }
        out.push(b'\n');
    }
    out
}

/// An efficiency map as a long table in SI, every number at full precision (it reads back to
/// the same bits): `speed_radps,torque_nm,efficiency_frac`, the points in their order.
pub fn efficiency_map_csv(points: &[evld_sim::MapPoint]) -> Vec<u8> {
    let mut out = Vec::with_capacity(64 * points.len() + 40);
    out.extend_from_slice(b"speed_radps,torque_nm,efficiency_frac\n");
    for p in points {
        let _ = writeln!(out, "{},{},{}", p.shaft_speed_radps, p.torque_nm, p.efficiency_frac);
    }
    out
}

/// A torque envelope in SI at full precision: `speed_radps,max_torque_nm`.
pub fn envelope_csv(envelope: &evld_sim::MotorEnvelope) -> Vec<u8> {
    let mut out = Vec::with_capacity(48 * envelope.shaft_speed_radps().len() + 32);
    out.extend_from_slice(b"speed_radps,max_torque_nm\n");
    for (w, t) in envelope.shaft_speed_radps().iter().zip(envelope.max_torque_nm()) {
        let _ = writeln!(out, "{w},{t}");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// push_fixed prints std's text, byte for byte: on pseudo-random values of every
    /// magnitude and sign, on exact binary ties (0.125, 2.5, −0.375), on the doubles next to
    /// them, on zeros and negative values that round to zero, and beyond the fast path.
    #[test]
    fn fixed_formatting_as_std_is_std() {
        let mut values = vec![0.0, -0.0, -1e-9, -0.000_04, 1e300, f64::NAN, f64::INFINITY, -9.1e15, 80.874];
        for tie in [0.125_f64, 2.5, -0.375, 1.5, 0.5, 1_234.567_812_5, 0.000_012_5] {
            values.extend([tie, f64::from_bits(tie.to_bits() + 1), f64::from_bits(tie.to_bits() - 1)]);
        }
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        for _ in 0..20_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let mantissa = (state >> 11) as f64 / (1_u64 << 53) as f64 - 0.5;
            values.push(mantissa * 10_f64.powi((state % 19) as i32 - 8));
        }
        // Values one rounding away from a tie at 3 and 6 decimals.
        for k in 0..2_000 {
            let tie = (f64::from(k) + 0.5) / 1e3;
            values.extend([tie, f64::from_bits(tie.to_bits() + 1), f64::from_bits(tie.to_bits() - 1)]);
            let tie = (f64::from(k) * 7.0 + 0.5) / 1e6;
            values.extend([tie, -tie]);
        }
        for v in values {
            for d in [0_u32, 1, 2, 3, 4, 6, 8] {
                let mut s = Vec::new();
                push_fixed(&mut s, v, d);
                assert_eq!(s, format!("{v:.prec$}", prec = d as usize).as_bytes(), "{v:e} with {d} decimals");
            }
        }
    }

    #[test]
    fn failed_commit_leaves_targets_untouched() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.txt");
        let b = dir.path().join("b.txt");
        std::fs::write(&a, b"old a").unwrap();
        std::fs::write(&b, b"old b").unwrap();
        let mut set = OutputSet::new();
        set.add(&a, b"new a".to_vec());
        set.add(&b, b"new b".to_vec());
        assert!(set.commit_with(Some(1)).is_err());
        assert_eq!(std::fs::read(&a).unwrap(), b"old a");
        assert_eq!(std::fs::read(&b).unwrap(), b"old b");
        let leftovers: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .filter_map(Result::ok)
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(leftovers.is_empty());
        let mut set = OutputSet::new();
        set.add(&a, b"new a".to_vec());
        set.add(&b, b"new b".to_vec());
        set.commit_with(None).unwrap();
        assert_eq!(std::fs::read(&b).unwrap(), b"new b");
    }
}
