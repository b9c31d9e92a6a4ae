//! The bundled data (data/ of the repository), found relative to the working directory (a
//! clone's root) or, failing that, in the source tree this crate was built from.

use std::path::{Path, PathBuf};

/// Bundled WLTC class 3b.
pub const WLTC_3B: &str = "data/cycles/wltc_class3b.csv";
/// Bundled vehicle.
pub const THESIS_CAR: &str = "data/vehicles/thesis_city_car.toml";
/// Bundled stand-in motor map.
pub const STANDIN_MAP: &str = "data/motors/s3m3_standin.xlsx";

/// The bundled cycles, for `--cycle all`.
pub const BUNDLED_CYCLES: [&str; 6] = [
    "data/cycles/wltc_class3b.csv",
    "data/cycles/wltc_class3a.csv",
    "data/cycles/nedc.csv",
    "data/cycles/udds.csv",
    "data/cycles/hwfet.csv",
    "data/cycles/us06.csv",
];

/// The path of a bundled file: as given if it exists from here, else under the source tree.
pub fn bundled(relative: &str) -> PathBuf {
    let here = Path::new(relative);
    if here.exists() { here.to_owned() } else { source_tree().join(relative) }
}

/// The repository this crate was built from (two levels above its manifest).
pub fn source_tree() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `given`, or the bundled default.
pub fn or_bundled(given: Option<&Path>, relative: &str) -> PathBuf {
    given.map_or_else(|| bundled(relative), Path::to_owned)
}
