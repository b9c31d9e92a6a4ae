//! The bundled data: the default car, cycles and stand-in map, compiled into the program
//! ([`evld_io::source`]) and named `bundled:…` wherever they are read, so that an installed
//! binary or wheel needs no clone. A file the user gives always wins.

use std::path::{Path, PathBuf};

/// Bundled WLTC class 3b.
pub const WLTC_3B: &str = "bundled:cycles/wltc_class3b.csv";
/// Bundled vehicle.
pub const THESIS_CAR: &str = "bundled:vehicles/thesis_city_car.toml";
/// Bundled stand-in motor map.
pub const STANDIN_MAP: &str = "bundled:motors/s3m3_standin.xlsx";
/// FASTSim 3.1's 2022 Renault Zoe, the base of `export --to fastsim3`.
pub const FASTSIM3_BASE_VEHICLE: &str = "bundled:fastsim/2022_Renault_Zoe_ZE50_R135.yaml";

/// The bundled cycles, for `--cycle all`.
pub const BUNDLED_CYCLES: [&str; 6] = [
    "bundled:cycles/wltc_class3b.csv",
    "bundled:cycles/wltc_class3a.csv",
    "bundled:cycles/nedc.csv",
    "bundled:cycles/udds.csv",
    "bundled:cycles/hwfet.csv",
    "bundled:cycles/us06.csv",
];

/// The path that names a bundled file to the readers.
pub fn bundled(name: &str) -> PathBuf {
    PathBuf::from(name)
}

/// `given`, or the bundled default.
pub fn or_bundled(given: Option<&Path>, name: &str) -> PathBuf {
    given.map_or_else(|| bundled(name), Path::to_owned)
}

/// Every bundled file under `dir`, by its path under the repository's `data/` (nothing is
/// written until the set is committed).
pub fn extract_outputs(dir: &Path) -> evld_io::OutputSet<'static> {
    let mut set = evld_io::OutputSet::new();
    for file in evld_io::source::BUNDLED_FILES {
        set.add(dir.join(file.relative_path()), file.bytes.to_vec());
    }
    set
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_default_names_a_bundled_file() {
        for name in [WLTC_3B, THESIS_CAR, STANDIN_MAP, FASTSIM3_BASE_VEHICLE].iter().chain(&BUNDLED_CYCLES) {
            assert!(evld_io::source::bundled_file(&bundled(name)).is_some(), "{name}");
        }
    }
}
