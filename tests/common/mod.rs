//! Helpers for the end-to-end tests: run the built `evld` binary in a temp folder.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root (where `data/` lives).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A bundled file's absolute path.
pub fn data(relative: &str) -> PathBuf {
    root().join(relative)
}

/// Run evld with `args` in `dir`.
pub fn evld(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_evld")).args(args).current_dir(dir).output().expect("evld runs")
}

/// Stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Assert failure with exit code 2 and a message containing every `needle`; return stderr.
pub fn assert_fails_with(o: &Output, needles: &[&str]) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "expected exit 2; stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// Write `text` to `dir/name`, return the path as a string.
pub fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// A report page is self-contained and fit for a phone and for print: the viewport meta, the
/// bundled font beside it by `@font-face`, print rules, every `src`/`href` a relative file
/// that exists beside it, and an SVG beside every PNG.
pub fn assert_report_page(dir: &Path) {
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    for needle in [
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">",
        "@font-face{font-family:'DejaVu Sans';src:url('DejaVuSans.ttf')",
        "@media print{",
        "break-inside:avoid",
        "<div class=\"scroll\"><table>",
        "<h2>Abbreviations</h2>",
        // A long path in a warning wraps instead of widening a phone's page.
        "p,h1,h2,figcaption,dd{overflow-wrap:break-word}",
    ] {
        assert!(html.contains(needle), "{needle} missing from {}", dir.display());
    }
    assert!(dir.join("DejaVuSans.ttf").exists() && dir.join("LICENSE-DejaVu.txt").exists());
    for attr in ["src=\"", "href=\""] {
        for piece in html.split(attr).skip(1) {
            let target = &piece[..piece.find('"').unwrap()];
            assert!(!target.starts_with('/') && !target.contains("://"), "{target}: not relative");
            assert!(dir.join(target).exists(), "{target} does not exist beside the page");
        }
    }
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "png") {
            let svg = path.with_extension("svg");
            let text =
                std::fs::read_to_string(&svg).unwrap_or_else(|_| panic!("{} has no SVG", path.display()));
            assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"), "{}", svg.display());
        }
    }
}
