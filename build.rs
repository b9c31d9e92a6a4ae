//! `cfg(evld_python)` when `EVLD_PYTHON` names the Python for the cross-checks
//! (tests/independent.rs, tests/fastsim_loop.rs, the MAT-file read back in tests/export.rs):
//! without it those tests are listed as ignored, with the reason, instead of passing having
//! compared nothing; with it a Python that lacks their packages fails them.

fn main() {
    println!("cargo:rustc-check-cfg=cfg(evld_python)");
    println!("cargo:rerun-if-env-changed=EVLD_PYTHON");
    if std::env::var_os("EVLD_PYTHON").is_some_and(|v| !v.is_empty()) {
        println!("cargo:rustc-cfg=evld_python");
    }
}
