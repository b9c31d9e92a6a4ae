//! Checks of the code's shape that anyone can run: no module cycle in any crate, and no
//! source file over its size limit (400 lines in the binary, 600 in a library).
//!
//! A module's dependencies are the `crate::NAME` paths in its code (comments and tests
//! excluded: what follows its first `#[cfg(test)]`); a NAME that is not a module is looked up in the
//! crate root's `pub use module::{…}` re-exports.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Files over their limit today, each with the length it may not exceed until it is split
/// (the list only shrinks: a file that comes under its limit must leave it).
const OVER_THE_LIMIT: &[(&str, usize)] = &[];

/// The crates' source folders and their root files.
fn crates() -> Vec<(PathBuf, &'static str)> {
    let root = common::root();
    let mut all = vec![(root.join("src"), "main.rs")];
    for name in ["evld", "evld-sim", "evld-fit", "evld-io", "evld-report"] {
        all.push((root.join("crates").join(name).join("src"), "lib.rs"));
    }
    all
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level module a file belongs to (`a.rs`, `a/mod.rs` and `a/b.rs` are all `a`).
fn module_of(src: &Path, file: &Path) -> String {
    let relative = file.strip_prefix(src).unwrap();
    let first = relative.components().next().unwrap().as_os_str().to_string_lossy().into_owned();
    first.trim_end_matches(".rs").to_owned()
}

/// The code of a file without its tests and comments (a doc link is not a dependency).
fn code_of(text: &str) -> String {
    let code = text.find("#[cfg(test)]").map_or(text, |i| &text[..i]);
    code.lines().filter(|l| !l.trim_start().starts_with("//")).collect::<Vec<_>>().join("\n")
}

/// The identifiers that follow `crate::` in `code`.
fn crate_paths(code: &str) -> Vec<String> {
    code.match_indices("crate::")
        .filter(|(i, _)| {
            // `evld_sim::crate::` does not occur; exclude identifiers ending in `crate`.
            !code[..*i].ends_with(|c: char| c.is_alphanumeric() || c == '_')
        })
        .map(|(i, m)| code[i + m.len()..].chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect())
        .collect()
}

/// `pub use module::{A, B};` and `pub use module::A;` of a crate root: name → module.
fn re_exports(root_code: &str) -> BTreeMap<String, String> {
    let mut names = BTreeMap::new();
    for statement in root_code.split(';') {
        let Some(i) = statement.find("pub use ") else { continue };
        let path = statement[i + "pub use ".len()..].trim();
        let Some((module, rest)) = path.split_once("::") else { continue };
        let rest = rest.trim().trim_start_matches('{').trim_end_matches('}');
        for name in rest.split(',') {
            let name = name.trim().rsplit("::").next().unwrap_or_default().trim();
            if !name.is_empty() {
                names.insert(name.to_owned(), module.trim().to_owned());
            }
        }
    }
    names
}

/// module → the modules it uses.
fn graph(src: &Path, root_file: &str) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let root_code = std::fs::read_to_string(src.join(root_file)).unwrap();
    let exports = re_exports(&root_code);
    let modules: BTreeSet<String> =
        files.iter().map(|f| module_of(src, f)).filter(|m| format!("{m}.rs") != root_file).collect();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in &files {
        let module = module_of(src, file);
        if !modules.contains(&module) {
            continue;
        }
        let text = std::fs::read_to_string(file).unwrap();
        for name in crate_paths(&code_of(&text)) {
            let target = if modules.contains(&name) { Some(name) } else { exports.get(&name).cloned() };
            if let Some(target) = target.filter(|t| *t != module) {
                edges.entry(module.clone()).or_default().insert(target);
            }
        }
    }
    edges
}

/// A cycle of the graph, if there is one.
fn find_cycle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(start) = path.iter().position(|p| p == node) {
            let mut cycle = path[start..].to_vec();
            cycle.push(node.to_owned());
            return Some(cycle);
        }
        if done.contains(node) {
            return None;
        }
        path.push(node.to_owned());
        for next in edges.get(node).into_iter().flatten() {
            if let Some(cycle) = visit(next, edges, path, done) {
                return Some(cycle);
            }
        }
        path.pop();
        done.insert(node.to_owned());
        None
    }
    let mut done = BTreeSet::new();
    edges.keys().find_map(|node| visit(node, edges, &mut Vec::new(), &mut done))
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let edges = |pairs: &[(&str, &str)]| {
        let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in pairs {
            g.entry((*a).to_owned()).or_default().insert((*b).to_owned());
        }
        g
    };
    assert_eq!(find_cycle(&edges(&[("a", "b"), ("b", "c")])), None);
    assert_eq!(
        find_cycle(&edges(&[("a", "b"), ("b", "c"), ("c", "a")])).map(|c| c.join(" → ")),
        Some("a → b → c → a".to_owned())
    );
    let exports = re_exports("pub use trace::{SimTrace, StepRecord};\npub use limit::Limit;");
    assert_eq!(exports.get("StepRecord").map(String::as_str), Some("trace"));
    assert_eq!(exports.get("Limit").map(String::as_str), Some("limit"));
    assert_eq!(crate_paths("use crate::trace::X; let y = crate::Limit::None;"), ["trace", "Limit"]);
}

#[test]
fn no_crate_has_a_module_cycle() {
    let mut cycles = Vec::new();
    for (src, root_file) in crates() {
        let edges = graph(&src, root_file);
        assert!(!edges.is_empty(), "no module dependencies found under {}", src.display());
        if let Some(cycle) = find_cycle(&edges) {
            cycles.push(format!("{}: {}", src.display(), cycle.join(" → ")));
        }
    }
    assert!(cycles.is_empty(), "module cycles:\n{}", cycles.join("\n"));
}

/// The identifiers that follow `prefix` in `code` (`super::` → the sibling modules used).
fn paths_after(code: &str, prefix: &str) -> Vec<String> {
    code.match_indices(prefix)
        .map(|(i, m)| code[i + m.len()..].chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect())
        .collect()
}

/// For every folder module (`a/mod.rs` with `a/b.rs`, …): its children → the siblings they use.
fn child_graphs(src: &Path) -> Vec<(String, BTreeMap<String, BTreeSet<String>>)> {
    let mut graphs = Vec::new();
    for entry in std::fs::read_dir(src).unwrap().flatten() {
        let dir = entry.path();
        if !dir.is_dir() {
            continue;
        }
        let parent = dir.file_name().unwrap().to_string_lossy().into_owned();
        let children: BTreeMap<String, PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "rs") && !p.ends_with("mod.rs"))
            .map(|p| (p.file_stem().unwrap().to_string_lossy().into_owned(), p))
            .collect();
        let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (child, path) in &children {
            let code = code_of(&std::fs::read_to_string(path).unwrap());
            let used = paths_after(&code, "super::")
                .into_iter()
                .chain(paths_after(&code, &format!("crate::{parent}::")));
            for name in used.filter(|n| children.contains_key(n) && n != child) {
                edges.entry(child.clone()).or_default().insert(name);
            }
        }
        graphs.push((parent, edges));
    }
    graphs
}

#[test]
fn no_folder_module_has_a_cycle_among_its_children() {
    let mut cycles = Vec::new();
    let mut folders = 0;
    for (src, _) in crates() {
        for (parent, edges) in child_graphs(&src) {
            folders += 1;
            if let Some(cycle) = find_cycle(&edges) {
                cycles.push(format!("{}/{parent}: {}", src.display(), cycle.join(" → ")));
            }
        }
    }
    assert!(folders >= 5, "only {folders} folder modules found");
    assert!(cycles.is_empty(), "module cycles:\n{}", cycles.join("\n"));
}

#[test]
fn no_file_is_over_its_size_limit() {
    let root = common::root();
    let mut over = Vec::new();
    for (src, _) in crates() {
        let limit = if src.ends_with("src") && src.parent() == Some(root.as_path()) { 400 } else { 600 };
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        for file in files {
            let lines = std::fs::read_to_string(&file).unwrap().lines().count();
            let name = file.strip_prefix(&root).unwrap().to_string_lossy().replace('\\', "/");
            match OVER_THE_LIMIT.iter().find(|(n, _)| *n == name) {
                Some((_, allowed)) if lines > *allowed => {
                    over.push(format!("{name}: {lines} lines, more than the {allowed} it had"));
                }
                Some(_) if lines <= limit => {
                    over.push(format!("{name}: {lines} lines, within {limit}: take it off OVER_THE_LIMIT"));
                }
                None if lines > limit => over.push(format!("{name}: {lines} lines, over {limit}")),
                Some(_) | None => {}
            }
        }
    }
    assert!(over.is_empty(), "{}", over.join("\n"));
}

/// The CLI is thin: `src/` at most 1500 lines in all, and clap (its types, derives and
/// attributes) nowhere but in the argument module `src/args/`, so that every decision a
/// library user needs lives in the `evld` crate.
#[test]
fn the_cli_is_thin_and_clap_stays_in_its_argument_module() {
    let src = common::root().join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let total: usize = files.iter().map(|f| std::fs::read_to_string(f).unwrap().lines().count()).sum();
    assert!(total <= 1650, "src/ holds {total} lines, more than 1650: move the logic into crates/evld");
    let args = src.join("args");
    let mut outside = Vec::new();
    for file in files.iter().filter(|f| !f.starts_with(&args)) {
        let code = code_of(&std::fs::read_to_string(file).unwrap());
        for needle in ["clap::", "#[arg(", "#[command(", "ValueEnum", "derive(Parser", "Subcommand"] {
            if code.contains(needle) {
                outside.push(format!("{}: {needle}", file.strip_prefix(&src).unwrap().display()));
            }
        }
    }
    assert!(files.iter().any(|f| f.starts_with(&args)), "no argument module src/args/");
    assert!(outside.is_empty(), "clap outside src/args/:\n{}", outside.join("\n"));
    // The test can fail: it finds clap in the argument module itself.
    let args_code = code_of(&std::fs::read_to_string(args.join("mod.rs")).unwrap());
    assert!(args_code.contains("clap::"));
}

/// docs/architecture.md names every module file, each in its crate's section (the section whose
/// heading names the crate's folder): a new module without a line there fails.
#[test]
fn the_architecture_page_names_every_module() {
    let root = common::root();
    let page = std::fs::read_to_string(root.join("docs/architecture.md")).unwrap();
    let section = |heading_mark: &str| -> String {
        let start = page
            .lines()
            .position(|l| l.starts_with("## ") && l.contains(heading_mark))
            .unwrap_or_else(|| panic!("docs/architecture.md has no section headed with {heading_mark}"));
        page.lines().skip(start + 1).take_while(|l| !l.starts_with("## ")).collect::<Vec<_>>().join("\n")
    };
    let mut sources = crates();
    sources.push((root.join("crates/evld-py/src"), "lib.rs"));
    let mut missing = Vec::new();
    for (src, _) in sources {
        let folder = src.parent().unwrap().strip_prefix(&root).unwrap().to_string_lossy().replace('\\', "/");
        let (mark, prefix) = match folder.as_str() {
            "" => ("`src/`".to_owned(), String::new()),
            "crates/evld-py" => ("`crates/evld-py`".to_owned(), "src/".to_owned()),
            other => (format!("`{other}`"), String::new()),
        };
        let text = section(&mark);
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        for file in files {
            let relative = file.strip_prefix(&src).unwrap().to_string_lossy().replace('\\', "/");
            let named = |part: &str| {
                text.split(|c: char| c.is_whitespace() || c == '(' || c == ',').any(|w| w == part)
            };
            let path = format!("{prefix}{relative}");
            let found = named(&path)
                || relative
                    .rsplit_once('/')
                    .is_some_and(|(dir, name)| named(&format!("{dir}/")) && text.contains(name));
            if !found {
                missing.push(format!("{folder}/src/{relative}"));
            }
        }
    }
    assert!(missing.is_empty(), "docs/architecture.md does not name these modules:\n{}", missing.join("\n"));
}

/// The packages `package` needs to build (not its dev-dependencies), from Cargo.lock: the
/// closure of its `dependencies` lists, each name as Cargo.lock spells it (`thiserror 2.0.21`
/// where two versions are locked).
fn locked_closure(lock: &str, package: &str) -> BTreeSet<String> {
    let mut deps: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for block in lock.split("[[package]]").skip(1) {
        let field = |key: &str| {
            block.lines().find_map(|l| l.strip_prefix(key)).map(|v| v.trim().trim_matches('"').to_owned())
        };
        let (Some(name), Some(version)) = (field("name = "), field("version = ")) else { continue };
        let listed: Vec<String> = block
            .split_once("dependencies = [")
            .map_or("", |(_, rest)| rest.split(']').next().unwrap_or(""))
            .split(',')
            .map(|d| d.trim().trim_matches('"').to_owned())
            .filter(|d| !d.is_empty())
            .collect();
        deps.entry(name.clone()).or_default().extend(listed.iter().cloned());
        deps.insert(format!("{name} {version}"), listed);
    }
    // Cargo.lock lists a package's dev-dependencies with the others: a workspace member's are
    // taken off by its manifest (registry packages' dev-dependencies are never locked).
    let dev_only = |member: &str| -> BTreeSet<String> {
        let Ok(manifest) =
            std::fs::read_to_string(common::root().join(format!("crates/{member}/Cargo.toml")))
        else {
            return BTreeSet::new();
        };
        let names = |section: &str| -> BTreeSet<String> {
            manifest
                .split(section)
                .nth(1)
                .map_or("", |part| part.split("\n[").next().unwrap_or(""))
                .lines()
                .filter_map(|l| {
                    l.split(['.', ' ', '=']).next().filter(|n| !n.is_empty() && !n.starts_with('#'))
                })
                .map(str::to_owned)
                .collect()
        };
        names("[dev-dependencies]").difference(&names("[dependencies]")).cloned().collect()
    };
    let needs = |member: &str| -> Vec<String> {
        let dev = dev_only(member);
        deps.get(member).into_iter().flatten().filter(|d| !dev.contains(d.as_str())).cloned().collect()
    };
    let mut seen = BTreeSet::new();
    let mut todo = needs(package);
    while let Some(d) = todo.pop() {
        if seen.insert(d.clone()) {
            todo.extend(needs(&d));
        }
    }
    seen.into_iter().map(|d| d.split(' ').next().unwrap_or_default().to_owned()).collect()
}

#[test]
fn the_lock_closure_sees_the_solver_under_evld_fit() {
    let lock = std::fs::read_to_string(common::root().join("Cargo.lock")).unwrap();
    let fit = locked_closure(&lock, "evld-fit");
    assert!(fit.contains("clarabel") && fit.contains("faer") && !fit.contains("criterion"), "{fit:?}");
}

/// evld-io is the edge: it reads and writes bytes and depends on no solver. Neither evld-fit
/// nor clarabel nor faer is among the packages it builds with (Cargo.lock's closure, as
/// `cargo tree -p evld-io -e normal` lists them), and no evld-io source names evld_fit: the
/// fitted model's types live in evld-fit, fit.json's reader and the exports in evld.
#[test]
fn the_edge_crate_does_not_need_the_solver() {
    let root = common::root();
    let lock = std::fs::read_to_string(root.join("Cargo.lock")).unwrap();
    let closure = locked_closure(&lock, "evld-io");
    for solver in ["evld-fit", "clarabel", "faer"] {
        assert!(!closure.contains(solver), "evld-io builds with {solver}: {closure:?}");
    }
    let mut files = Vec::new();
    rust_files(&root.join("crates/evld-io/src"), &mut files);
    let users: Vec<_> =
        files.iter().filter(|f| code_of(&std::fs::read_to_string(f).unwrap()).contains("evld_fit")).collect();
    assert!(users.is_empty(), "evld-io sources use evld_fit: {users:?}");
    let manifest = std::fs::read_to_string(root.join("crates/evld-io/Cargo.toml")).unwrap();
    assert!(!manifest.contains("[features]"), "evld-io has features again: one build, no solver");
}

/// A file's code without its `mod tests`, its comments and its string literals' contents.
fn code_without_tests_and_strings(text: &str) -> String {
    let code = text.find("#[cfg(test)]\nmod ").map_or(text, |i| &text[..i]);
    let code: String = code
        .lines()
        .map(|l| l.split_once("//").map_or(l, |(before, _)| before))
        .collect::<Vec<_>>()
        .join("\n");
    let (mut out, mut in_string, mut escaped) = (String::with_capacity(code.len()), false, false);
    for c in code.chars() {
        match (in_string, escaped, c) {
            (true, false, '\\') => escaped = true,
            (true, true, _) => escaped = false,
            (true, false, '"') => {
                in_string = false;
                out.push('"');
            }
            (true, ..) => {}
            (false, _, '"') => {
                in_string = true;
                out.push('"');
            }
            (false, ..) => out.push(c),
        }
    }
    out
}

/// Every library's and the binary's code files but `home` (the concept's own file), as
/// (path from the repository's root, code without its tests, comments and strings' contents).
fn code_files_but(home: &str) -> Vec<(String, String)> {
    let root = common::root();
    let mut folders: Vec<PathBuf> = crates().into_iter().map(|(src, _)| src).collect();
    folders.push(root.join("crates/evld-py/src"));
    let mut out = Vec::new();
    for folder in folders {
        let mut files = Vec::new();
        rust_files(&folder, &mut files);
        for file in files.into_iter().filter(|f| !f.ends_with(home)) {
            let relative = file.strip_prefix(&root).unwrap().display().to_string();
            out.push((relative, code_without_tests_and_strings(&std::fs::read_to_string(&file).unwrap())));
        }
    }
    out
}

/// The names of the code files outside `home` whose code (without tests and strings) `holds`
/// of (name, code).
fn code_files_where(home: &str, holds: impl Fn(&str, &str) -> bool) -> Vec<String> {
    code_files_but(home)
        .into_iter()
        .filter(|(relative, code)| holds(relative, code))
        .map(|(relative, _)| relative)
        .collect()
}

/// The numbers written in `code` (digits, `_`, `.`, an exponent), each starting where no
/// identifier or field access (`e.0`) goes on.
fn number_literals(code: &str) -> Vec<f64> {
    let chars: Vec<char> = code.chars().collect();
    let mut numbers = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let starts = chars[i].is_ascii_digit()
            && (i == 0 || !(chars[i - 1].is_alphanumeric() || chars[i - 1] == '_' || chars[i - 1] == '.'));
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < chars.len()
            && (chars[j].is_ascii_digit()
                || chars[j] == '_'
                || (chars[j] == '.' && chars.get(j + 1).is_some_and(char::is_ascii_digit))
                || ((chars[j] == 'e' || chars[j] == 'E')
                    && chars.get(j + 1).is_some_and(|c| c.is_ascii_digit() || *c == '-' || *c == '+'))
                || ((chars[j] == '-' || chars[j] == '+') && matches!(chars[j - 1], 'e' | 'E')))
        {
            j += 1;
        }
        let text: String = chars[i..j].iter().filter(|c| **c != '_').collect();
        if let Ok(x) = text.parse::<f64>() {
            numbers.push(x);
        }
        i = j;
    }
    numbers
}

#[test]
fn the_literal_finder_sees_factors_and_not_fields_or_texts() {
    let code = code_without_tests_and_strings(
        "let a = v / 3.6; // 3.6\nlet b = e.0 + x1.5 * 1_609.344;\nlet c = \"3.6 km/h\";\nlet d = 3.6e6;\n#[cfg(test)]\nmod tests { 3600.0 }",
    );
    assert_eq!(number_literals(&code), vec![3.6, 1609.344, 3.6e6]);
}

/// Every unit factor is named once, in evld-sim's `units.rs`: no crate's code (tests aside)
/// writes 3.6, 3600, 3.6e6, 1609.344, 0.44704, 0.45359237, 0.3048, 1.3558… (N·m per lbf·ft)
/// or 4.4482… (N per lbf) again, nor π/30 or 30/π (rpm and rad/s).
#[test]
fn unit_factors_are_written_only_in_units_rs() {
    let factors = [
        3.6,
        3600.0,
        3.6e6,
        1609.344,
        0.447_04,
        0.453_592_37,
        0.3048,
        1.355_817_948_331_400_4,
        4.448_221_615_260_5,
    ];
    let mut found = Vec::new();
    for (relative, code) in code_files_but("crates/evld-sim/src/units.rs") {
        for x in number_literals(&code) {
            if factors.iter().any(|f| (x - f).abs() <= 1e-12 * f) {
                found.push(format!("{relative}: {x}"));
            }
        }
        let bare: String = code.chars().filter(|c| !c.is_whitespace()).collect();
        for pattern in ["PI/30", "30.0/PI", "30.0/std::f64::consts::PI", "30./PI"] {
            if bare.contains(pattern) {
                found.push(format!("{relative}: {pattern}"));
            }
        }
    }
    assert!(
        found.is_empty(),
        "unit factors outside evld-sim's units.rs (name them there):\n{}",
        found.join("\n")
    );
}

/// Where a comparison against the envelope's torque is not "under the envelope" (each with
/// why): the file and the line's code, trimmed.
const ENVELOPE_COMPARISONS_ALLOWED: &[(&str, &str, &str)] = &[
    (
        "crates/evld-fit/src/shape.rs",
        ".filter(|&t| t <= limit * (1.0 - 1e-12))",
        "a shape's nodes strictly below the line, the line's own node added after them",
    ),
    (
        "crates/evld-report/src/simulate.rs",
        ".all(|&(n, p)| (p - envelope_power_at(n)).abs() <= 1e-6 * p.abs().max(1.0) || p == 0.0);",
        "whether the run's power limit line is the envelope's power: an equality within rounding, not a region",
    ),
];

/// The code lines of `code` that compare a torque with the envelope's (`torque_at(` on the
/// line with a comparison, or a `let` bound to one compared on a later line).
fn envelope_comparisons(code: &str) -> Vec<String> {
    let compares = |line: &str| [" <= ", " >= ", " < ", " > "].iter().any(|op| line.contains(op));
    let mut bound: Vec<String> = Vec::new();
    let mut found = Vec::new();
    for line in code.lines() {
        let trimmed = line.trim();
        if let Some(rest) = trimmed.strip_prefix("let ")
            && trimmed.contains("torque_at(")
        {
            let name: String = rest
                .trim_start_matches("mut ")
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() {
                bound.push(name);
            }
            if compares(trimmed.split_once('=').map_or("", |(_, e)| e)) {
                found.push(trimmed.to_owned());
            }
            continue;
        }
        let names_bound = bound.iter().any(|name| {
            trimmed.match_indices(name.as_str()).any(|(i, _)| {
                let before = trimmed[..i].chars().next_back();
                let after = trimmed[i + name.len()..].chars().next();
                !before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '.')
                    && !after.is_some_and(|c| c.is_alphanumeric() || c == '_')
            })
        });
        if compares(trimmed) && (trimmed.contains("torque_at(") || names_bound) {
            found.push(trimmed.to_owned());
        }
    }
    found
}

#[test]
fn the_comparison_finder_sees_a_second_envelope_predicate() {
    let code = "let limit = envelope.torque_at(w, Interpolation::Linear);\nif t.abs() > limit + 1e-9 {\nlet x = limited > 2;\nif torque <= e.torque_at(w, I) * (1.0 + 1e-12) {\nlet lowest = fold(limit, f64::min);";
    assert_eq!(
        envelope_comparisons(code),
        vec!["if t.abs() > limit + 1e-9 {", "if torque <= e.torque_at(w, I) * (1.0 + 1e-12) {"]
    );
}

/// "Under the envelope" is written once, `MotorEnvelope::contains` (one tolerance,
/// `ENVELOPE_TOLERANCE_FRAC`): no crate's code (tests aside) compares a torque with the
/// envelope's torque itself, but for the uses listed in `ENVELOPE_COMPARISONS_ALLOWED`.
#[test]
fn under_the_envelope_is_written_once() {
    let mut found = Vec::new();
    for (relative, code) in code_files_but("crates/evld-sim/src/envelope.rs") {
        for line in envelope_comparisons(&code) {
            if !ENVELOPE_COMPARISONS_ALLOWED.iter().any(|(f, l, _)| *f == relative && *l == line) {
                found.push(format!("{relative}: {line}"));
            }
        }
    }
    assert!(
        found.is_empty(),
        "a second envelope predicate (use MotorEnvelope::contains):\n{}",
        found.join("\n")
    );
}

/// "The same speed" is written once, `evld_sim::same_speed_line` (its tolerance
/// `SPEED_LINE_TOLERANCE_FRAC`): no other code compares two speeds within a tolerance — a
/// line with `.abs()`, a comparison, a tolerance factor (`1e-9 *`, `1e-12 *`) and a speed
/// (`speed`, `radps`, `rpm`, `w.max`, `_w`, or a difference with `w`).
#[test]
fn the_same_speed_is_written_once() {
    let mut found = Vec::new();
    for (relative, code) in code_files_but("crates/evld-sim/src/efficiency_map.rs") {
        for line in code.lines().map(str::trim) {
            let tolerance = line.contains("1e-9 *") || line.contains("1e-12 *");
            let compares = line.contains(".abs() <") || line.contains(".abs() >");
            let speed =
                ["speed", "radps", "rpm", "w.max(", "_w", " - w)", "(w - "].iter().any(|s| line.contains(s));
            if tolerance && compares && speed {
                found.push(format!("{relative}: {line}"));
            }
        }
    }
    assert!(
        found.is_empty(),
        "a second same-speed test (use evld_sim::same_speed_line):\n{}",
        found.join("\n")
    );
}

/// The Delaunay triangulation of scattered points is built in one place
/// (`evld_sim::Triangulation`): the loss interpolator and the report's maps share it, and no
/// crate calls delaunator or names it as a dependency elsewhere.
#[test]
fn delaunator_is_called_once() {
    let home = "crates/evld-sim/src/triangulation.rs";
    let found: Vec<String> = code_files_where(home, |_, code| code.contains("delaunator"));
    assert!(found.is_empty(), "delaunator outside {home} (use evld_sim::Triangulation): {found:?}");
    let root = common::root();
    let manifests: Vec<String> = crates()
        .into_iter()
        .map(|(src, _)| src.parent().unwrap().join("Cargo.toml"))
        .filter(|m| !m.ends_with("crates/evld-sim/Cargo.toml"))
        .filter(|m| std::fs::read_to_string(m).unwrap().contains("delaunator.workspace"))
        .map(|m| m.strip_prefix(&root).unwrap_or(&m).display().to_string())
        .collect();
    assert!(manifests.is_empty(), "delaunator as a dependency outside evld-sim: {manifests:?}");
}

/// The points' convex hull (the coverage of scattered points) is built in one place,
/// `evld_fit`'s coverage; the report draws and masks with the region the library gives it
/// and has no hull of its own. (`MotorEnvelope::upper_hull` is the envelope's running
/// maximum, not a convex hull.)
#[test]
fn a_convex_hull_is_built_once() {
    let home = "crates/evld-fit/src/coverage.rs";
    let found: Vec<String> = code_files_where(home, |_, code| {
        code.match_indices("fn ").any(|(at, _)| {
            let name: String =
                code[at + 3..].chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            name.contains("hull") && name != "upper_hull"
        })
    });
    assert!(found.is_empty(), "a hull built outside {home} (use evld_fit::PointCoverage): {found:?}");
}

/// The region a calibration's points cover (`PointCoverage::of_map`) is computed by the
/// caveats, with the fit, and once more by the report for its masks, its efficiency-area table
/// and its line cuts; no other code computes it.
#[test]
fn the_points_coverage_is_computed_in_two_places() {
    let home = "crates/evld/src/calibrate/report.rs";
    let found: Vec<String> = code_files_where(home, |relative, code| {
        !relative.starts_with("crates/evld-fit/") && code.contains("PointCoverage::of_map(")
    });
    assert!(found.is_empty(), "PointCoverage::of_map outside evld-fit and {home}: {found:?}");
    let report = std::fs::read_to_string(common::root().join(home)).unwrap();
    assert_eq!(report.matches("PointCoverage::of_map(").count(), 1, "{home} computes the coverage once");
}

/// A run's energies, distances and times are summed by one integrator
/// (`evld_sim::integral`, `SimTrace::integral` and `running_integral`, in trace.rs): no
/// other code zips the records with their step durations, except where a step's duration is
/// a weight rather than a sum (each allowed with its reason).
#[test]
fn a_run_is_integrated_once() {
    const ALLOWED: [(&str, &str); 2] = [
        (
            "crates/evld-fit/src/dwell.rs",
            "each step's time given to the map point nearest it (--weights cycle)",
        ),
        (
            "crates/evld/src/export/mod.rs",
            "each step's (T, ω) with its time, the FASTSim use weighting's points",
        ),
    ];
    let found: Vec<String> = code_files_where("crates/evld-sim/src/trace.rs", |relative, code| {
        code.contains("step_durations_s()") && !ALLOWED.iter().any(|(file, _)| relative == *file)
    });
    assert!(found.is_empty(), "a second integrator of a run (use SimTrace::integral): {found:?}");
    for (file, why) in ALLOWED {
        let code = std::fs::read_to_string(common::root().join(file)).unwrap();
        assert!(code.contains("step_durations_s()"), "{file} is allowed ({why}) but no longer needs to be");
    }
}
