//! Numbers and names as the outputs write them for people.

use std::path::Path;

/// A coefficient for people: fixed notation in 1e-3..1e5, scientific outside.
pub fn format_coefficient(v: f64) -> String {
    if v.abs() >= 1e-3 && v.abs() < 1e5 || evld_sim::exact::is_zero(v) {
        format!("{v:.6}")
    } else {
        format!("{v:.4e}")
    }
}

/// A path's file name, for labels (the whole path when it has none).
pub fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned())
}
