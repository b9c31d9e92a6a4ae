//! Every command the README and docs/ show is run, so that none goes stale.
//!
//! The harness reads the fenced `sh` and `console` blocks of README.md and docs/*.md:
//! - an `evld …` or `cargo run --release -- …` line (after `$ ` in a console block; `\` joins
//!   lines; a trailing `# comment` is dropped) is run with the built binary, each file's
//!   commands in order in one scratch folder holding `data/` and `docs/`, so a worked example
//!   may use what an earlier command wrote. `/tmp/…` paths are taken inside the scratch folder.
//!   It must exit 0, unless its comment says `exits N`;
//! - in a console block, the lines after a command are its expected output (stdout and
//!   stderr as interleaved): each must equal the next line printed, `…` stands for any number
//!   of lines and `[..]` for any text within a line;
//! - a `just RECIPE` line must name a recipe of the justfile (just is not installed here);
//! - the other commands a page shows (cargo test/bench, pip, the tools/ scripts, …) are of a
//!   kind listed in [`NOT_RUN_HERE`] with the reason, and any other kind fails the test.

mod common;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// Commands shown in the docs that this test does not run, each with why.
const NOT_RUN_HERE: &[(&str, &str)] = &[
    ("cargo test", "the test suite itself"),
    ("cargo bench", "benchmarks: minutes each, measured by hand (docs/performance.md)"),
    ("cargo install", "installs a tool from crates.io"),
    ("cargo deny", "needs cargo-deny installed"),
    ("cargo machete", "needs cargo-machete installed"),
    ("cargo fmt", "run by .ci/run"),
    ("cargo clippy", "run by .ci/run"),
    ("pip install", "the Python package: built and tested by .ci/run (pytest)"),
    ("python3 tools/", "the table scripts need the Python cross-check venv (.ci/run)"),
    ("valgrind", "instruction counts, by hand"),
    ("perf", "perf counters, by hand"),
    ("/usr/bin/time", "whole-process timing, by hand"),
    ("fuzz/run.sh", "needs cargo-fuzz and minutes per target"),
    (".ci/run", "CI itself"),
    ("INSTA_UPDATE=", "re-records snapshots"),
    ("EVLD_RECORD_DOCS=", "re-records the docs' figures"),
    ("tools/", "helper scripts over headless Chromium (tools/*.sh)"),
    ("../shared/", "the workplace's report-shots tool"),
];

/// One command a page shows.
#[derive(Debug)]
struct Shown {
    /// Where: file and 1-based line.
    at: String,
    /// The command line as shown (without `$ ` and the comment).
    text: String,
    /// The exit code it must have.
    exit_code: i32,
    /// The output a console block shows after it, if any.
    expected: Vec<String>,
}

fn doc_files() -> Vec<PathBuf> {
    let root = common::root();
    let mut files = vec![root.join("README.md")];
    let mut docs: Vec<PathBuf> = fs::read_dir(root.join("docs"))
        .expect("docs/ exists")
        .map(|e| e.expect("docs/ entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

/// The shell words of a line (double and single quotes, backslash escapes outside them).
fn shell_words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut quote: Option<char> = None;
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => word.push(c),
            (None, '"' | '\'') => {
                quote = Some(c);
                in_word = true;
            }
            (None, '\\') => {
                if let Some(next) = chars.next() {
                    word.push(next);
                }
                in_word = true;
            }
            (None, c) if c.is_whitespace() => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            (None, c) => {
                word.push(c);
                in_word = true;
            }
        }
    }
    if in_word {
        words.push(word);
    }
    words
}

/// The line without a trailing `# comment` (a `#` after whitespace, outside quotes), and the
/// comment.
fn split_comment(line: &str) -> (&str, &str) {
    let mut quote: Option<char> = None;
    let mut previous = ' ';
    for (k, c) in line.char_indices() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (None, '"' | '\'') => quote = Some(c),
            (None, '#') if previous.is_whitespace() => return (line[..k].trim_end(), &line[k + 1..]),
            _ => {}
        }
        previous = c;
    }
    (line.trim_end(), "")
}

fn exit_code_in(comment: &str) -> i32 {
    comment
        .split("exits ")
        .nth(1)
        .and_then(|rest| rest.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|digits| digits.parse().ok())
        .unwrap_or(0)
}

/// Every command shown in one page's `sh` and `console` blocks.
fn shown_commands(path: &Path) -> Vec<Shown> {
    let text = fs::read_to_string(path).expect("page reads");
    let name = path.file_name().expect("a file name").to_string_lossy().into_owned();
    let mut shown: Vec<Shown> = Vec::new();
    let mut fence: Option<String> = None;
    let mut pending = String::new();
    let mut pending_at = 0;
    let mut block_has_command = false;
    for (k, raw) in text.lines().enumerate() {
        let line = raw.trim_end();
        if let Some(lang) = line.strip_prefix("```") {
            fence = match fence {
                None => Some(lang.trim().to_owned()),
                Some(_) => None,
            };
            block_has_command = false;
            continue;
        }
        let Some(lang) = fence.as_deref() else { continue };
        if lang != "sh" && lang != "console" {
            continue;
        }
        let command_part = if lang == "console" { line.strip_prefix("$ ") } else { Some(line) };
        if !pending.is_empty() {
            pending.push(' ');
            pending.push_str(line.trim());
        } else if let Some(command) = command_part {
            if command.trim().is_empty() || command.trim_start().starts_with('#') {
                continue;
            }
            command.trim().clone_into(&mut pending);
            pending_at = k + 1;
            block_has_command = true;
        } else if block_has_command && let Some(last) = shown.last_mut() {
            last.expected.push(line.to_owned());
            continue;
        } else {
            continue;
        }
        if let Some(joined) = pending.strip_suffix('\\') {
            pending = joined.trim_end().to_owned();
            continue;
        }
        let full = std::mem::take(&mut pending);
        let (command, comment) = split_comment(&full);
        shown.push(Shown {
            at: format!("{name}:{pending_at}"),
            text: command.to_owned(),
            exit_code: exit_code_in(comment),
            expected: Vec::new(),
        });
    }
    shown
}

/// The evld arguments of a shown command, or `None` when it is not an evld command.
fn evld_arguments(command: &str) -> Option<Vec<String>> {
    let words = shell_words(command);
    let rest = if words.first().is_some_and(|w| w == "evld") {
        &words[1..]
    } else if words.len() >= 4 && words[..4] == ["cargo", "run", "--release", "--"] {
        &words[4..]
    } else {
        return None;
    };
    Some(rest.to_vec())
}

fn justfile_recipes() -> Vec<String> {
    let text = fs::read_to_string(common::root().join("justfile")).expect("justfile reads");
    text.lines()
        .filter(|l| !l.starts_with([' ', '\t', '#']) && l.contains(':'))
        .filter_map(|l| l.split([' ', ':']).next().map(str::to_owned))
        .filter(|r| !r.is_empty())
        .collect()
}

/// Does `actual` match the expected `pattern` line (`[..]` = any text)?
fn line_matches(pattern: &str, actual: &str) -> bool {
    let parts: Vec<&str> = pattern.split("[..]").collect();
    if parts.len() == 1 {
        return pattern == actual;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !actual.starts_with(first) || !actual[first.len()..].ends_with(last) {
        return false;
    }
    let mut rest = &actual[first.len()..actual.len() - last.len()];
    for middle in &parts[1..parts.len() - 1] {
        match rest.find(middle) {
            Some(at) => rest = &rest[at + middle.len()..],
            None => return false,
        }
    }
    true
}

/// Whether `actual` shows `expected` (`…` lines skip any number of lines); on a mismatch the
/// first expected line that was not found.
fn output_shows(expected: &[String], actual: &[&str]) -> Result<(), String> {
    let mut next = 0;
    let mut skipping = false;
    for want in expected {
        let want = want.trim_end();
        if want == "…" || want == "..." {
            skipping = true;
            continue;
        }
        if skipping {
            match actual[next..].iter().position(|got| line_matches(want, got.trim_end())) {
                Some(at) => next += at + 1,
                None => return Err(format!("not printed (after line {next}): {want}")),
            }
        } else {
            match actual.get(next) {
                Some(got) if line_matches(want, got.trim_end()) => next += 1,
                Some(got) => return Err(format!("line {}: expected\n  {want}\nprinted\n  {got}", next + 1)),
                None => return Err(format!("output ended before: {want}")),
            }
        }
        skipping = false;
    }
    if !skipping && next < actual.len() {
        return Err(format!("printed more than shown, from line {}: {}", next + 1, actual[next]));
    }
    Ok(())
}

/// A scratch folder with the repository's `data/` and `docs/` in it.
fn scratch() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    for folder in ["data", "docs"] {
        std::os::unix::fs::symlink(common::root().join(folder), dir.path().join(folder)).expect("symlink");
    }
    fs::create_dir(dir.path().join("tmp")).expect("tmp folder");
    dir
}

/// Run one page's evld commands in order; the failures, each naming its line.
fn run_page(path: &Path, recipes: &[String]) -> (usize, Vec<String>) {
    let dir = scratch();
    let scratch_tmp = format!("{}/tmp/", dir.path().display());
    let mut failures = Vec::new();
    let mut ran = 0;
    for shown in shown_commands(path) {
        let Some(args) = evld_arguments(&shown.text) else {
            if let Some(recipe) = shown.text.strip_prefix("just ") {
                let name = recipe.split_whitespace().next().unwrap_or("");
                if !recipes.iter().any(|r| r == name) {
                    failures.push(format!("{}: `just {name}`: no such recipe in the justfile", shown.at));
                }
            } else if !NOT_RUN_HERE.iter().any(|(prefix, _)| shown.text.starts_with(prefix)) {
                failures.push(format!(
                    "{}: `{}` is neither an evld command nor a kind listed in NOT_RUN_HERE",
                    shown.at, shown.text
                ));
            }
            continue;
        };
        let args: Vec<String> = args.iter().map(|a| a.replace("/tmp/", &scratch_tmp)).collect();
        let log_path = dir.path().join("tmp").join(".console");
        let log = fs::File::create(&log_path).expect("console file");
        let status = Command::new(env!("CARGO_BIN_EXE_evld"))
            .args(&args)
            .current_dir(dir.path())
            .stdin(Stdio::null())
            .stdout(log.try_clone().expect("handle"))
            .stderr(log)
            .status()
            .expect("evld runs");
        ran += 1;
        let printed = fs::read_to_string(&log_path).expect("console reads").replace(&scratch_tmp, "/tmp/");
        let code = status.code().unwrap_or(-1);
        if code != shown.exit_code {
            failures.push(format!(
                "{}: `{}` exited {code}, the page says {}:\n{printed}",
                shown.at, shown.text, shown.exit_code
            ));
            continue;
        }
        if printed.contains("panicked") {
            failures.push(format!("{}: `{}` panicked:\n{printed}", shown.at, shown.text));
            continue;
        }
        if !shown.expected.is_empty() {
            let lines: Vec<&str> = printed.lines().collect();
            if let Err(why) = output_shows(&shown.expected, &lines) {
                failures.push(format!(
                    "{}: `{}`: the shown output is not what it prints: {why}\nprinted:\n{printed}",
                    shown.at, shown.text
                ));
            }
        }
    }
    (ran, failures)
}

#[test]
fn every_command_the_docs_show_runs_and_prints_what_they_show() {
    let recipes = justfile_recipes();
    let pages = doc_files();
    let results: Vec<(usize, Vec<String>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = pages.iter().map(|page| scope.spawn(|| run_page(page, &recipes))).collect();
        handles.into_iter().map(|h| h.join().expect("page thread")).collect()
    });
    let ran: usize = results.iter().map(|r| r.0).sum();
    let failures: Vec<&String> = results.iter().flat_map(|r| &r.1).collect();
    assert!(ran >= 20, "only {ran} evld commands found in the docs: is the harness reading them?");
    assert!(
        failures.is_empty(),
        "{} of the docs' commands fail:\n\n{}",
        failures.len(),
        failures.iter().map(|f| f.as_str()).collect::<Vec<_>>().join("\n\n")
    );
}

#[test]
fn the_output_matcher_skips_and_wildcards_as_documented() {
    let printed = ["a 1", "b 2", "c 3", "d 4"];
    let shown = |lines: &[&str]| lines.iter().map(|&l| l.to_owned()).collect::<Vec<_>>();
    assert!(output_shows(&shown(&["a 1", "…", "d 4"]), &printed).is_ok());
    assert!(output_shows(&shown(&["a [..]", "b 2", "…"]), &printed).is_ok());
    assert!(output_shows(&shown(&["a 1", "c 3", "…"]), &printed).is_err(), "a missing line is caught");
    assert!(output_shows(&shown(&["a 1", "b 2"]), &printed).is_err(), "unshown trailing output is caught");
    assert!(output_shows(&shown(&["…", "e 5"]), &printed).is_err());
    assert_eq!(shell_words(r#"calibrate --terms "1, T^2" a\ b"#), ["calibrate", "--terms", "1, T^2", "a b"]);
    assert_eq!(split_comment("evld simulate  # Model 1 # x"), ("evld simulate", " Model 1 # x"));
    assert_eq!(exit_code_in(" refused: exits 2"), 2);
}
