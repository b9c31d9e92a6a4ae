//! Outputs: staged in memory, written to temporary files beside their targets, then renamed,
//! so a failed run never leaves a half-written or mixed set of files.

use crate::error::IoError;
use crate::units::{j_to_wh, mps_to_kmh, radps_to_rpm};
use evld_sim::SimTrace;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A set of files to write together.
#[derive(Debug, Default)]
pub struct OutputSet<'a> {
    files: Vec<(PathBuf, Content<'a>)>,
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

    /// Write every file: first all to temporary files in their target folders, then rename
    /// each into place. If any write fails, no target is touched.
    ///
    /// `fail_after` is a test hook: stop with an error after that many temporary files.
    pub fn commit_with(self, fail_after: Option<usize>) -> Result<Vec<PathBuf>, IoError> {
        let mut staged = Vec::with_capacity(self.files.len());
        for (i, (path, content)) in self.files.into_iter().enumerate() {
            if fail_after == Some(i) {
                return Err(IoError::Write {
                    path,
                    source: std::io::Error::other("injected failure (test hook EVLD_FAIL_AFTER_FILES)"),
                });
            }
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
        let fail_after = std::env::var("EVLD_FAIL_AFTER_FILES").ok().and_then(|v| v.parse().ok());
        self.commit_with(fail_after)
    }
}

/// Append `value` with `decimals` decimals, as `format!("{value:.decimals$}")` would (except
/// that exact binary ties round away from zero), but by integer arithmetic: std's exact float formatting falls back to a slow big-number path for
/// many values, which dominated writing million-row outputs.
pub fn push_fixed(out: &mut String, value: f64, decimals: u32) {
    use std::fmt::Write as _;
    let scale = 10_f64.powi(i32::try_from(decimals).unwrap_or(i32::MAX));
    let scaled = (value * scale).round();
    if decimals > 15 || !scaled.is_finite() || scaled.abs() >= 9.0e15 {
        let _ = write!(out, "{value:.prec$}", prec = decimals as usize);
        return;
    }
    let n = scaled as i64;
    let unit = 10_i64.pow(decimals);
    if n < 0 {
        out.push('-');
    }
    let m = n.unsigned_abs();
    let (int, frac) = (m / unit as u64, m % unit as u64);
    push_digits(out, int, 0);
    if decimals > 0 {
        out.push('.');
        push_digits(out, frac, decimals as usize);
    }
}

/// Decimal digits of `n`, left-padded with zeros to `width`.
fn push_digits(out: &mut String, mut n: u64, width: usize) {
    let mut buf = [0_u8; 20];
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    for _ in (buf.len() - i)..width {
        out.push('0');
    }
    for &d in &buf[i..] {
        out.push(char::from(d));
    }
}

/// trace.csv: one row per sample, SI units in the header names (plus km/h and rpm columns for
/// reading by eye).
pub fn trace_csv(trace: &SimTrace) -> Vec<u8> {
    use std::fmt::Write as _;
    let mut out = String::with_capacity(trace.steps.len() * 400);
    out.push_str(
        "time_s,reference_speed_mps,speed_mps,speed_kmh,speed_error_mps,proportional,integral,derivative,command,\
shaft_speed_radps,shaft_speed_rpm,road_load_n,traction_limit_n,braking_limit_n,demanded_force_n,applied_force_n,\
available_torque_nm,torque_nm,limit_flag,torque_limit_line_nm,power_limit_line_w,base_loss_w,copper_loss_w,\
iron_loss_w,windage_loss_w,total_loss_w,efficiency_frac,mechanical_power_w,battery_power_w,battery_current_a,\
soc_frac,battery_energy_wh\n",
    );
    let mut energy_j = 0.0;
    for (s, dt) in trace.steps.iter().zip(trace.step_durations_s()) {
        let efficiency = s.efficiency_frac.map(|e| format!("{e:.6}")).unwrap_or_default();
        let _ = writeln!(
            out,
            "{},{:.6},{:.6},{:.4},{:.6},{:.6},{:.6},{:.6},{:.6},{:.4},{:.2},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{:.4},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{},{:.3},{:.3},{:.4},{:.8},{:.6}",
            s.time_s,
            s.reference_speed_mps,
            s.speed_mps,
            mps_to_kmh(s.speed_mps),
            s.speed_error_mps,
            s.proportional,
            s.integral,
            s.derivative,
            s.command,
            s.shaft_speed_radps,
            radps_to_rpm(s.shaft_speed_radps),
            s.road_load_n,
            s.traction_limit_n,
            s.braking_limit_n,
            s.demanded_force_n,
            s.applied_force_n,
            s.available_torque_nm,
            s.torque_nm,
            s.limit.flag(),
            s.torque_limit_line_nm,
            s.power_limit_line_w,
            s.losses.base_w,
            s.losses.copper_w,
            s.losses.iron_w,
            s.losses.windage_w,
            s.losses.total_w,
            efficiency,
            s.mechanical_power_w,
            s.battery_power_w,
            s.battery_current_a,
            s.soc_frac,
            j_to_wh(energy_j),
        );
        energy_j += s.battery_power_w * dt;
    }
    out.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_formatting_matches_std() {
        for v in [0.0, 1.5, -1.5, 123.456_789, -0.000_04, 2.5e-7, 1e10 / 3.0, -7.0, 0.1, 299.999_95, 80.874] {
            for d in [0_u32, 2, 4] {
                let mut s = String::new();
                push_fixed(&mut s, v, d);
                let want = format!("{v:.prec$}", prec = d as usize);
                // std rounds half to even on the exact binary value; both agree away from ties,
                // and "-0.0000" is printed as "0.0000".
                let want = if want.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
                    want.trim_start_matches('-').to_owned()
                } else {
                    want
                };
                assert_eq!(s, want, "{v} with {d} decimals");
            }
        }
        // Exact binary ties round away from zero (std rounds them to even).
        let mut s = String::new();
        push_fixed(&mut s, 0.125, 2);
        assert_eq!(s, "0.13");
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
