//! A complete FASTSim 3 vehicle file with the fitted machine: a battery-electric vehicle's
//! YAML (FASTSim's own 2022 Renault Zoe by default) with its electric machine's
//! `eff_interp_achieved`, `eff_interp_at_max_input` and `pwr_out_max_watts` set from the fit,
//! every other line of the file as it was.
//!
//! FASTSim 3 (`ElectricMachine`) looks the efficiency up at the signed output-power fraction
//! (`eff_interp_achieved`: regenerating below 0) and finds the largest output from the
//! largest input through `eff_interp_at_max_input`, whose grid is the input fraction f/η.

use super::{ExportHeader, FastsimMotor};
use std::fmt::Write as _;

/// The keys set in the base file's `pt_type.BEV.em`.
const SET_KEYS: [&str; 3] = ["eff_interp_achieved", "eff_interp_at_max_input", "pwr_out_max_watts"];

/// The base vehicle `base` (YAML as FASTSim 3 writes it, named `base_name` in messages) with
/// `motor`'s curve and peak power in its electric machine, `header` in comments at the top.
///
/// # Errors
/// When the base is not a block-style FASTSim 3 battery-electric vehicle (no
/// `pt_type: BEV: em:` with the three keys).
pub fn fastsim3_vehicle(
    base: &str,
    base_name: &str,
    motor: &FastsimMotor,
    header: &ExportHeader,
) -> Result<String, String> {
    let lines: Vec<&str> = base.lines().collect();
    let whole = 0..lines.len();
    let refuse = |what: &str| {
        format!(
            "{base_name}: {what}: a FASTSim 3 battery-electric vehicle file (YAML, as FASTSim writes it) is needed"
        )
    };
    let pt_type = child(&lines, whole.clone(), "pt_type").ok_or_else(|| refuse("no `pt_type`"))?;
    let pt_types = children(&lines, pt_type.clone());
    let Some(bev) = child(&lines, pt_type.clone(), "BEV") else {
        let kinds: Vec<&str> = pt_types.iter().map(|&i| key_of(lines[i])).collect();
        return Err(refuse(&format!(
            "its powertrain is {}, not BEV",
            if kinds.is_empty() { "not stated in block style".to_owned() } else { kinds.join(", ") }
        )));
    };
    let em = child(&lines, bev, "em").ok_or_else(|| refuse("no `pt_type.BEV.em`"))?;
    let indent = children(&lines, em.clone()).first().map(|&i| indent_of(lines[i])).unwrap_or_default();
    let mut replaced: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    for key in SET_KEYS {
        let range = child(&lines, em.clone(), key)
            .map(|r| (r.start - 1)..r.end)
            .ok_or_else(|| refuse(&format!("no `pt_type.BEV.em.{key}`")))?;
        replaced.push((range, block(key, indent, motor)));
    }
    replaced.sort_by_key(|(r, _)| r.start);
    let mut out = String::new();
    out.push_str("# FASTSim 3 vehicle file: the electric machine of the loss model fitted by evld.\n");
    let _ = writeln!(
        out,
        "# Set from the fit: pt_type.BEV.em.{} (the rest is {base_name}'s, as it was).",
        SET_KEYS.join(", pt_type.BEV.em.")
    );
    out.push_str(
        "# eff_interp_achieved: the efficiency at the signed output-power fraction (regenerating below 0);\n\
         # eff_interp_at_max_input: the same curve's driving side, mirrored, on the input fraction f/eta.\n",
    );
    for line in header.lines() {
        let _ = writeln!(out, "# {line}");
    }
    out.push_str("# Load with fastsim.Vehicle.from_file.\n");
    let mut next = 0;
    for (range, text) in &replaced {
        for line in &lines[next..range.start] {
            out.push_str(line);
            out.push('\n');
        }
        out.push_str(text);
        next = range.end;
    }
    for line in &lines[next..] {
        out.push_str(line);
        out.push('\n');
    }
    Ok(out)
}

/// The YAML of `key` at `indent` spaces.
fn block(key: &str, indent: usize, motor: &FastsimMotor) -> String {
    let pad = " ".repeat(indent);
    let (grid, values) = motor.signed_curve();
    let (grid, values) = match key {
        "eff_interp_achieved" => (grid, values),
        "eff_interp_at_max_input" => {
            // The driving side mirrored, on the input fraction f/η.
            let driving: Vec<f64> =
                grid.iter().zip(&values).filter(|(f, _)| **f >= 0.0).map(|(_, e)| *e).collect();
            let mirrored: Vec<f64> = driving.iter().skip(1).rev().chain(&driving).copied().collect();
            let input = grid.iter().zip(&mirrored).map(|(f, e)| f / e).collect();
            (input, mirrored)
        }
        _ => return format!("{pad}{key}: {}\n", super::number(motor.mc_max_kw * 1000.0)),
    };
    let list = |v: &[f64]| v.iter().map(|x| super::number(*x)).collect::<Vec<_>>().join(", ");
    let n = grid.len();
    format!(
        "{pad}{key}:\n{pad}  data:\n{pad}    grid:\n{pad}      - v: 1\n{pad}        dim: [{n}]\n{pad}        data: [{}]\n{pad}    values:\n{pad}      v: 1\n{pad}      dim: [{n}]\n{pad}      data: [{}]\n{pad}  strategy: Linear\n{pad}  extrapolate: Error\n",
        list(&grid),
        list(&values)
    )
}

/// The number of leading spaces.
fn indent_of(line: &str) -> usize {
    line.len() - line.trim_start_matches(' ').len()
}

/// Whether a line carries structure (not blank, not a comment, not a document marker).
fn is_content(line: &str) -> bool {
    let t = line.trim();
    !(t.is_empty() || t.starts_with('#') || t == "---" || t == "...")
}

/// A mapping line's key (`em` of `    em:`).
fn key_of(line: &str) -> &str {
    line.trim().split(':').next().unwrap_or_default()
}

/// The lines directly under the block `within` (those at its first content line's indent).
fn children(lines: &[&str], within: std::ops::Range<usize>) -> Vec<usize> {
    let mut content = within.clone().filter(|&i| is_content(lines[i]));
    let Some(first) = content.next() else { return Vec::new() };
    let indent = indent_of(lines[first]);
    std::iter::once(first).chain(content.filter(|&i| indent_of(lines[i]) == indent)).collect()
}

/// The lines under `key:` among the children of `within`: the block after its line, to the
/// next line at its indent or less; `None` when no child is `key` in block style (a value on
/// the line itself, `key: {…}`, is a value, not a block, except for a scalar key).
fn child(lines: &[&str], within: std::ops::Range<usize>, key: &str) -> Option<std::ops::Range<usize>> {
    let at = children(lines, within.clone()).into_iter().find(|&i| key_of(lines[i]) == key)?;
    let indent = indent_of(lines[at]);
    let end = (at + 1..within.end)
        .find(|&i| is_content(lines[i]) && indent_of(lines[i]) <= indent)
        .unwrap_or(within.end);
    let value = lines[at].trim().split_once(':').map_or("", |(_, v)| v.trim());
    // A block key has nothing after its colon; a scalar (`pwr_out_max_watts: 1e5`) is one line.
    (value.is_empty() || key == "pwr_out_max_watts").then_some(at + 1..end)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::FastsimAveraging;

    fn motor() -> FastsimMotor {
        FastsimMotor {
            mc_max_kw: 57.5,
            mc_pwr_out_perc: crate::export::FASTSIM_POWER_FRACTIONS.to_vec(),
            mc_eff_map: vec![0.8, 0.82, 0.85, 0.87, 0.88, 0.89, 0.91, 0.92, 0.92, 0.91, 0.9],
            weighting: FastsimAveraging::Envelope,
            unvisited: Vec::new(),
            by_direction: None,
        }
    }

    fn header() -> ExportHeader {
        ExportHeader {
            evld_version: "0".into(),
            fitted_with: "0".into(),
            input_path: "map.csv".into(),
            input_sha256: "00".into(),
            settings: Vec::new(),
            scaled_motor: None,
            standing: None,
        }
    }

    const ZOE: &str = include_str!("../../../../data/fastsim/2022_Renault_Zoe_ZE50_R135.yaml");

    #[test]
    fn the_machine_is_set_and_every_other_line_kept() {
        let out = fastsim3_vehicle(ZOE, "zoe.yaml", &motor(), &header()).unwrap();
        assert!(out.contains("      pwr_out_max_watts: 57500.0\n"), "{out}");
        assert!(out.contains("      eff_interp_achieved:\n        data:\n          grid:\n            - v: 1\n              dim: [21]\n"), "{out}");
        // The lines outside the three keys are the base's, in order.
        let kept: Vec<&str> = out.lines().filter(|l| !l.starts_with('#')).collect();
        for line in [
            "name: 2022 Renault Zoe ZE50 R135",
            "    transmission:",
            "  glider_mass_kilograms: 1502.0",
            "      save_interval: 1",
            "  mass_kilograms: .nan",
        ] {
            assert!(kept.contains(&line), "{line}");
        }
        assert!(!out.contains("0.9400000000000001"), "the Zoe's own curve is left");
        // The achieved grid runs from −1 to 1; the input grid is f/η, both rising.
        let data: Vec<Vec<f64>> = out
            .lines()
            .filter_map(|l| l.trim().strip_prefix("data: ["))
            .map(|l| l.trim_end_matches(']').split(", ").map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(data.len(), 4);
        assert_eq!((data[0][0], data[0][20]), (-1.0, 1.0));
        assert!(data[2].windows(2).all(|w| w[0] < w[1]), "{:?}", data[2]);
        assert!((data[2][20] - 1.0 / 0.9).abs() < 1e-12);
    }

    #[test]
    fn a_file_that_is_not_a_battery_electric_vehicle_is_refused() {
        let conv = ZOE.replace("  BEV:", "  Conv:");
        let e = fastsim3_vehicle(&conv, "car.yaml", &motor(), &header()).unwrap_err();
        assert!(e.contains("car.yaml: its powertrain is Conv, not BEV"), "{e}");
        let e =
            fastsim3_vehicle("{\"pt_type\": {\"BEV\": {}}}", "flow.yaml", &motor(), &header()).unwrap_err();
        assert!(e.contains("flow.yaml: no `pt_type`"), "{e}");
        let no_key = ZOE.replace("      eff_interp_at_max_input:", "      eff_at_max:");
        let e = fastsim3_vehicle(&no_key, "old.yaml", &motor(), &header()).unwrap_err();
        assert!(e.contains("no `pt_type.BEV.em.eff_interp_at_max_input`"), "{e}");
    }
}
