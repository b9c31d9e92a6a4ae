//! The reports as a reader sees them, read back from their HTML and SVG: the verdict first,
//! every map point inside the drawn measured map, colour bars that end at the tables'
//! numbers, tick labels that do not touch, and figure text of at least 11 px on a phone.

mod common;

use common::{data, evld, stderr, write};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The public maps with their envelopes.
const PUBLIC: [&str; 6] = ["ac25", "ac59", "pm100_uqm", "pm25", "pm32", "prius_jpn"];

/// An SVG element's attribute.
fn attr<'a>(element: &'a str, name: &str) -> Option<&'a str> {
    let key = format!("{name}=\"");
    let start =
        if element.starts_with(&key) { key.len() } else { element.find(&format!(" {key}"))? + key.len() + 1 };
    Some(&element[start..start + element[start..].find('"')?])
}

/// The SVG's elements of one kind, as their opening tags (and, for text, the content).
fn elements<'a>(svg: &'a str, tag: &str) -> Vec<(&'a str, &'a str)> {
    svg.split(&format!("<{tag} "))
        .skip(1)
        .map(|rest| {
            let end = rest.find('>').unwrap_or(rest.len());
            let content = rest[end + 1..].split('<').next().unwrap_or("");
            (&rest[..end], content)
        })
        .collect()
}

fn number(element: &str, name: &str) -> f64 {
    attr(element, name).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN)
}

/// Whether `p` lies inside `polygon` farther than `margin` px from its edges.
fn deep_inside(p: (f64, f64), polygon: &[(f64, f64)], margin: f64) -> bool {
    let mut inside = false;
    let mut nearest = f64::INFINITY;
    for (i, &a) in polygon.iter().enumerate() {
        let b = polygon[(i + 1) % polygon.len()];
        if (a.1 > p.1) != (b.1 > p.1) && p.0 < a.0 + (p.1 - a.1) * (b.0 - a.0) / (b.1 - a.1) {
            inside = !inside;
        }
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy).max(1e-12)).clamp(0.0, 1.0);
        nearest = nearest.min((p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy));
    }
    inside && nearest > margin
}

/// Calibrate `map` (with `envelope`) into `out` with a report; panics with evld's stderr.
fn calibrate(dir: &Path, map: &Path, envelope: Option<&Path>, extra: &[&str], out: &str) -> PathBuf {
    let mut args = vec!["calibrate".to_owned(), map.display().to_string()];
    if let Some(e) = envelope {
        args.extend(["--envelope".to_owned(), e.display().to_string()]);
    }
    args.extend(extra.iter().map(|s| (*s).to_owned()));
    args.extend(["--out".to_owned(), out.to_owned()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = evld(dir, &args);
    assert!(o.status.success(), "{}: {}", map.display(), stderr(&o));
    dir.join(out)
}

/// A map CSV of (speed [rpm], torque [N·m]) points with the efficiency of `loss_w(T, ω)`.
fn map_csv(points: impl Iterator<Item = (f64, f64)>, loss_w: impl Fn(f64, f64) -> f64) -> String {
    let mut text = String::from("speed_rpm,torque_nm,efficiency_pct\n");
    for (speed, t) in points {
        let w = speed * std::f64::consts::PI / 30.0;
        let _ = writeln!(text, "{speed},{t},{}", 100.0 * t * w / (t * w + loss_w(t, w)));
    }
    text
}

/// A map of speed lines where the first and last speeds are measured at many torques and
/// the middle at few: isolated columns, the hull's vertical sides.
fn isolated_columns_map(dir: &Path) -> PathBuf {
    let lines = [
        (1000.0, vec![10.0, 20.0, 40.0, 60.0, 80.0, 100.0]),
        (3000.0, vec![40.0, 60.0]),
        (5000.0, vec![20.0, 30.0]),
        (7000.0, vec![5.0, 10.0, 15.0, 20.0, 25.0, 30.0]),
    ];
    let points = lines.iter().flat_map(|(n, ts)| ts.iter().map(move |&t| (*n, t)));
    let text = map_csv(points, |t, w| 300.0 + 0.35 * t * t + 1.5 * w);
    PathBuf::from(write(dir, "isolated.csv", &text))
}

/// A field-weakening machine's map and envelope: 200 N·m to 3000 rpm, then constant power to
/// 9000 rpm, speed lines every 1000 rpm at five torques up to the envelope — the points'
/// hull bridges the constant-power bend above the envelope.
fn field_weakening_map(dir: &Path) -> (PathBuf, PathBuf) {
    let limit = |n: f64| if n <= 3000.0 { 200.0 } else { 200.0 * 3000.0 / n };
    let points = (1..=9).flat_map(|k| (1..=5).map(move |j| (1000.0 * f64::from(k), f64::from(j) / 5.0)));
    // A loss the thesis model does not hold exactly (a T·ω term): a real error map.
    let text = map_csv(points.map(|(n, f)| (n, f * limit(n))), |t, w| {
        400.0 + 0.05 * t * t + 1.2 * w + 0.004 * t * w
    });
    let mut envelope = String::from("speed_rpm,max_torque_nm\n");
    for k in 0..=18 {
        let n = 500.0 * f64::from(k);
        let _ = writeln!(envelope, "{n},{}", limit(n));
    }
    (PathBuf::from(write(dir, "fw.csv", &text)), PathBuf::from(write(dir, "fw_envelope.csv", &envelope)))
}

/// An envelope quadrant's chain [px], the torque axis's row [px], and whether it is the upper.
type EnvelopeChain = (Vec<(f64, f64)>, f64, bool);

/// The envelope in pixels, from the mask drawn beyond it (`#FFFFFE`): for each quadrant
/// drawn, the chain of its vertices between the frame's corners, and the torque axis's
/// row, with whether the quadrant is the upper (motoring) one.
fn envelope_chains(svg: &str) -> Vec<EnvelopeChain> {
    elements(svg, "polygon")
        .into_iter()
        .filter(|(e, _)| attr(e, "fill") == Some("#FFFFFE"))
        .map(|(e, _)| {
            let ring = points_of(e);
            // (x_lo, edge), (x_lo, T0), envelope…, (n_last, 0), (x_hi, 0), (x_hi, edge).
            let chain = ring[2..ring.len() - 3].to_vec();
            let axis_y = ring[ring.len() - 3].1;
            (chain, axis_y, ring[0].1 < axis_y)
        })
        .collect()
}

/// The distance from `p` to the polyline `chain` [px].
fn distance_to(chain: &[(f64, f64)], p: (f64, f64)) -> f64 {
    chain
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let length2 = dx * dx + dy * dy;
            let s = if length2 > 0.0 {
                (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / length2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (p.0 - a.0 - s * dx).hypot(p.1 - a.1 - s * dy)
        })
        .fold(f64::INFINITY, f64::min)
}

/// A polygon's or polyline's points [px].
fn points_of(element: &str) -> Vec<(f64, f64)> {
    attr(element, "points")
        .unwrap()
        .split_whitespace()
        .map(|xy| {
            let (x, y) = xy.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

/// No vertex of a filled field polygon (any fill but the masks' whites) lies beyond the
/// envelope by more than 1.5 px: above it (below its mirror image, generating) or beyond its
/// top speed.
fn assert_fields_under_envelope(svg: &str, name: &str) {
    let chains = envelope_chains(svg);
    assert!(!chains.is_empty(), "{name}: no envelope mask");
    let mut checked = 0;
    for (e, _) in elements(svg, "polygon") {
        let fill = attr(e, "fill").unwrap_or_default();
        if fill == "#FFFFFF" || fill == "#FFFFFE" || attr(e, "opacity") != Some("1") {
            continue;
        }
        for (x, y) in points_of(e) {
            for (chain, axis_y, upper) in &chains {
                if (*upper && y > *axis_y + 1.5) || (!*upper && y < *axis_y - 1.5) {
                    continue;
                }
                let last = chain[chain.len() - 1].0;
                assert!(
                    x <= last + 1.5,
                    "{name}: a {fill} vertex at ({x}, {y}) px beyond the top speed ({last} px)"
                );
                let at = chain.iter().position(|p| p.0 >= x).unwrap_or(chain.len() - 1);
                let edge = if at == 0 {
                    chain[0].1
                } else {
                    let (a, b) = (chain[at - 1], chain[at]);
                    if b.0 > a.0 { a.1 + (x - a.0) / (b.0 - a.0) * (b.1 - a.1) } else { b.1 }
                };
                // Beyond it, the distance to the drawn envelope (on a steep segment a pixel's
                // rounding in x is many in y).
                let beyond = if *upper { edge - y } else { y - edge };
                let distance = if beyond > 0.0 { distance_to(chain, (x, y)) } else { 0.0 };
                assert!(
                    distance <= 1.5,
                    "{name}: a {fill} vertex at ({x}, {y}) px lies {distance:.1} px beyond the envelope"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "{name}: {checked} vertices checked");
}

#[test]
fn every_map_point_lies_inside_the_drawn_measured_map() {
    let dir = tempfile::tempdir().unwrap();
    let public = data("data/motors/public");
    let mut maps: Vec<(PathBuf, Option<PathBuf>)> = PUBLIC
        .iter()
        .map(|m| {
            (
                public.join(format!("advisor_mc_{m}_grid.csv")),
                Some(public.join(format!("advisor_mc_{m}_envelope.csv"))),
            )
        })
        .collect();
    maps.push((isolated_columns_map(dir.path()), None));
    let (fw, fw_envelope) = field_weakening_map(dir.path());
    maps.push((fw, Some(fw_envelope)));
    let digitized = data("data/motors/digitized");
    maps.push((digitized.join("advisor_mc_pm25_wpd.csv"), None));
    maps.push((digitized.join("advisor_mc_prius_jpn_wpd_named.csv"), None));
    std::thread::scope(|scope| {
        for (k, (map, envelope)) in maps.iter().enumerate() {
            let dir = dir.path();
            scope.spawn(move || {
                let units: &[&str] = if map.to_string_lossy().contains("_wpd") {
                    &["--units", "speed=rpm,torque=Nm"]
                } else {
                    &[]
                };
                let out = calibrate(dir, map, envelope.as_deref(), units, &format!("r{k}"));
                assert_no_text_overlaps(&out);
                // Every measured and error field ends at the envelope (issue 37).
                for figure in ["measured_efficiency_map.svg", "efficiency_error_map.svg"] {
                    let text = std::fs::read_to_string(out.join(figure)).unwrap();
                    assert_fields_under_envelope(&text, &format!("{} {figure}", map.display()));
                }
                let svg = std::fs::read_to_string(out.join("measured_efficiency_map.svg")).unwrap();
                // The masks where the field has no data (the envelope's is #FFFFFE: a point
                // kept within the envelope's tolerance lies above it, the field ends at it).
                let masks: Vec<Vec<(f64, f64)>> = elements(&svg, "polygon")
                    .into_iter()
                    .filter(|(e, _)| attr(e, "fill") == Some("#FFFFFF") && attr(e, "opacity") == Some("1"))
                    .map(|(e, _)| points_of(e))
                    .collect();
                let points: Vec<(f64, f64)> = elements(&svg, "circle")
                    .into_iter()
                    .filter(|(e, _)| attr(e, "fill") == Some("#5A5A5A"))
                    .map(|(e, _)| (number(e, "cx"), number(e, "cy")))
                    .collect();
                assert!(
                    points.len() >= 10 && !masks.is_empty(),
                    "{}: {} points",
                    map.display(),
                    points.len()
                );
                for figure in ["efficiency_map.svg", "measured_efficiency_map.svg"] {
                    let text = std::fs::read_to_string(out.join(figure)).unwrap();
                    assert_peak_labels_clear(&text, &format!("{} {figure}", map.display()));
                }
                for p in &points {
                    assert!(
                        !masks.iter().any(|m| deep_inside(*p, m, 1.5)),
                        "{}: the map point at ({}, {}) px is under a mask",
                        map.display(),
                        p.0,
                        p.1
                    );
                }
                // The efficiency-error bar ends at the fit statistics' largest error.
                let fit: serde_json::Value =
                    serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
                let largest = fit["regions"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|r| r["efficiency_max_abs_error_pct_points"].as_f64().unwrap())
                    .fold(0.0, f64::max);
                let svg = std::fs::read_to_string(out.join("efficiency_error_map.svg")).unwrap();
                let bar = colour_bar_labels(&svg);
                let end = bar.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                // A fit exact to rounding is drawn on ±0.002 pp, the scale's least end.
                let shown = largest.max(0.002);
                let digit = 10f64.powf(shown.log10().floor() - 2.0);
                assert!(
                    (end - shown).abs() <= (0.51 * digit).max(1e-9),
                    "{}: the error bar ends at {end}, the table's largest error is {largest}",
                    map.display()
                );
                assert!(bar.len() >= 7, "{}: six bands at least: {bar:?}", map.display());
            });
        }
    });
}

/// Approximate advance of DejaVu Sans [em] (digits 0.636, most letters 0.55–0.65).
fn text_width_px(text: &str, font_px: f64) -> f64 {
    text.chars()
        .map(|c| match c {
            '.' | ',' | ':' | ' ' | 'i' | 'l' | '|' => 0.32,
            '-' | '−' => 0.36,
            _ => 0.636,
        })
        .sum::<f64>()
        * font_px
}

/// A text's box in the SVG (left, top, right, bottom) [px], from its anchor, its baseline
/// shift and the advance estimate.
fn text_box(e: &str, text: &str) -> (f64, f64, f64, f64) {
    let (x, y, size) = (number(e, "x"), number(e, "y"), number(e, "font-size"));
    let w = text_width_px(text, size);
    let (x0, x1) = match attr(e, "text-anchor") {
        Some("middle") => (x - w / 2.0, x + w / 2.0),
        Some("end") => (x - w, x),
        _ => (x, x + w),
    };
    let (y0, y1) = match attr(e, "dy") {
        Some("0.76em") => (y, y + size),
        Some("-0.5ex") => (y - size, y),
        _ => (y - size / 2.0, y + size / 2.0),
    };
    (x0, y0, x1, y1)
}

/// Every unrotated, non-empty text of an SVG with its box ([`text_box`]).
fn texts_of(svg: &str) -> Vec<(String, (f64, f64, f64, f64))> {
    elements(svg, "text")
        .into_iter()
        .filter(|(e, _)| attr(e, "transform").is_none())
        .map(|(e, t)| (t.trim().to_owned(), text_box(e, t.trim())))
        .filter(|(t, _)| !t.is_empty())
        .collect()
}

/// A colour bar's labels: the numbers written left-anchored in the figure's rightmost column
/// of such texts (the bar is as wide as its labels need).
fn colour_bar_labels(svg: &str) -> Vec<f64> {
    let labels: Vec<(f64, f64)> = elements(svg, "text")
        .into_iter()
        .filter(|(e, _)| attr(e, "transform").is_none() && attr(e, "text-anchor") == Some("start"))
        .filter_map(|(e, t)| Some((number(e, "x"), t.trim().parse::<f64>().ok()?)))
        .collect();
    let column = labels.iter().map(|l| l.0).fold(f64::NEG_INFINITY, f64::max);
    labels.iter().filter(|l| (l.0 - column).abs() < 0.5).map(|l| l.1).collect()
}

/// No two texts of any figure in `out` overlap (their boxes estimated as [`text_box`] does,
/// 1 px of slack; texts along a rotated axis are left out): labels, peak marks, legends,
/// ticks, titles (issue 37).
fn assert_no_text_overlaps(out: &Path) {
    let mut figures = 0;
    for entry in std::fs::read_dir(out).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "svg") {
            continue;
        }
        figures += 1;
        let svg = std::fs::read_to_string(&path).unwrap();
        let texts = texts_of(&svg);
        for (i, (a, ba)) in texts.iter().enumerate() {
            for (b, bb) in &texts[i + 1..] {
                let apart =
                    ba.2 - 1.0 <= bb.0 || bb.2 - 1.0 <= ba.0 || ba.3 - 1.0 <= bb.1 || bb.3 - 1.0 <= ba.1;
                assert!(apart, "{}: '{a}' {ba:?} overlaps '{b}' {bb:?}", path.display());
            }
        }
    }
    assert!(figures >= 5, "{}: {figures} figures", out.display());
}

/// No peak mark's label overlaps another text of the map (a contour label, the other peak's).
fn assert_peak_labels_clear(svg: &str, name: &str) {
    let texts = texts_of(svg);
    for (i, (a, ba)) in texts.iter().enumerate() {
        if !a.contains("peak") {
            continue;
        }
        for (j, (b, bb)) in texts.iter().enumerate() {
            let apart = ba.2 <= bb.0 || bb.2 <= ba.0 || ba.3 <= bb.1 || bb.3 <= ba.1;
            assert!(i == j || apart, "{name}: '{a}' {ba:?} overlaps '{b}' {bb:?}");
        }
    }
}

/// No two tick labels of an axis overlap: the x axis's share a baseline, the y axis's an x.
fn assert_ticks_apart(svg: &str, name: &str) {
    let texts: Vec<(f64, f64, f64, &str, String)> = elements(svg, "text")
        .into_iter()
        .filter(|(e, _)| attr(e, "transform").is_none())
        .map(|(e, t)| {
            (
                number(e, "x"),
                number(e, "y"),
                number(e, "font-size"),
                attr(e, "text-anchor").unwrap_or("start"),
                t.trim().to_owned(),
            )
        })
        .filter(|t| !t.4.is_empty() && t.4.chars().all(|c| "0123456789.-−k".contains(c)))
        .collect();
    for (i, a) in texts.iter().enumerate() {
        for b in &texts[i + 1..] {
            let span = |t: &(f64, f64, f64, &str, String)| {
                let w = text_width_px(&t.4, t.2);
                match t.3 {
                    "middle" => (t.0 - w / 2.0, t.0 + w / 2.0),
                    "end" => (t.0 - w, t.0),
                    _ => (t.0, t.0 + w),
                }
            };
            if (a.1 - b.1).abs() < 0.5 && (a.2 - b.2).abs() < 0.01 {
                let (sa, sb) = (span(a), span(b));
                assert!(
                    sa.1 <= sb.0 || sb.1 <= sa.0,
                    "{name}: tick labels '{}' and '{}' overlap at y = {}",
                    a.4,
                    b.4,
                    a.1
                );
            }
            if a.3 == "end" && b.3 == "end" && (a.0 - b.0).abs() < 0.5 {
                assert!(
                    (a.1 - b.1).abs() >= 0.9 * a.2,
                    "{name}: y tick labels '{}' and '{}' overlap",
                    a.4,
                    b.4
                );
            }
        }
    }
}

/// The page's figure minimum width and its SVGs' smallest text: at least 11 px on a phone.
fn assert_readable_on_a_phone(out: &Path) {
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let rule = html.split(".figbox img{min-width:").nth(1).expect("figures keep a minimum width");
    let min_width: f64 = rule[..rule.find("px").unwrap()].parse().unwrap();
    assert!(html.contains("<div class=\"figbox\"><img"), "each figure in its scrolling box");
    for entry in std::fs::read_dir(out).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "svg") {
            let svg = std::fs::read_to_string(&path).unwrap();
            assert!(
                svg.contains("font-family:'DejaVu Sans';src:url('DejaVuSans.ttf')"),
                "{}",
                path.display()
            );
            assert!(!svg.contains("font-family=\"sans-serif\""), "{}", path.display());
            for (e, t) in elements(&svg, "text") {
                let px = number(e, "font-size") * min_width / 1600.0;
                assert!(px >= 11.0, "{}: '{t}' is {px:.1} px at the page's {min_width} px", path.display());
            }
            assert_ticks_apart(&svg, &path.display().to_string());
        }
    }
}

/// The verdict section opens the page: before any other table or figure.
fn verdict(html: &str) -> &str {
    let start = html.find("<section class=\"verdict\">").expect("a verdict section");
    let end = start + html[start..].find("</section>").unwrap();
    let first_table = html.find("<table").unwrap();
    let first_figure = html.find("<div class=\"figbox\">").unwrap();
    assert!(start < first_table && end < first_figure, "the verdict comes first");
    &html[start..end]
}

#[test]
fn the_stand_in_opens_with_its_verdict_and_only_k_ws_interval_as_caveat() {
    let dir = tempfile::tempdir().unwrap();
    let o = evld(dir.path(), &["calibrate", "--out", "r"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("r");
    assert_no_text_overlaps(&out);
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let v = verdict(&html);
    for needle in
        ["Good fit", "thesis", "p_base_w", "k_t", "k_i", "k_w", "W/(N·m)²", "W/(rad/s)³", "300.0", "0.3500"]
    {
        assert!(v.contains(needle), "{needle} missing from the verdict:\n{v}");
    }
    assert!(v.contains("<h3>Caveats (1)</h3>"), "{v}");
    assert!(v.contains("k_w = ") && v.contains("its 95 % interval contains 0"), "{v}");
    // The efficiency-by-area table: the stand-in's map is its model, so where measured the
    // fitted and the measured map hold the same share at every level (to 1 pp: the map's
    // interpolation between its points).
    let areas = &html[html.find("Efficiency by area:").expect("the area table")..];
    let areas = &areas[..areas.find("</table>").unwrap()];
    let rows: Vec<Vec<f64>> = areas
        .split("<tr>")
        .skip(2)
        .filter(|row| row.contains("<td"))
        .map(|row| {
            row.split("<td")
                .skip(1)
                .filter_map(|c| c.split_once('>').and_then(|(_, x)| x.split('<').next()))
                .filter_map(|x| x.trim().trim_end_matches(" %").parse().ok())
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), 4, "{areas}");
    for row in &rows {
        assert!((row[2] - row[3]).abs() <= 1.0, "{row:?} in {areas}");
        assert!(row[1] > 0.0 || row[0] >= 93.0, "{row:?}");
    }
    assert!(rows.windows(2).all(|w| w[0][1] >= w[1][1]), "shares fall as the level rises: {rows:?}");
    // The line cuts: five of the stand-in's speed lines, each named in the legend.
    let cuts = std::fs::read_to_string(out.join("line_cuts.svg")).unwrap();
    let speeds: Vec<String> = elements(&cuts, "text")
        .into_iter()
        .map(|(_, t)| t.trim().to_owned())
        .filter(|t| t.ends_with(" rpm"))
        .collect();
    assert_eq!(speeds, ["500 rpm", "3000 rpm", "6000 rpm", "9000 rpm", "12000 rpm"], "{speeds:?}");
    assert!(html.contains("line_cuts.png"), "the figure is on the page");
    // Iso-power lines on the efficiency maps: the stand-in's 27.3 kW peak in steps of 10 kW.
    for figure in ["efficiency_map.svg", "measured_efficiency_map.svg"] {
        let svg = std::fs::read_to_string(out.join(figure)).unwrap();
        assert!(svg.contains("iso-power, every 10 kW"), "{figure}");
    }
    // The loss separation: the thesis model's four terms, their shares of the loss over the
    // envelope and of the loss energy on the cycle check each adding up. A panel's title is
    // `name — A % · cycle B % (C Wh)`, on one line or broken at the dash.
    let terms = std::fs::read_to_string(out.join("loss_terms.svg")).unwrap();
    let texts: Vec<String> = elements(&terms, "text").into_iter().map(|(_, t)| t.trim().to_owned()).collect();
    let mut titles = Vec::new();
    for (i, t) in texts.iter().enumerate() {
        if t.contains(" — ") && t.contains("· cycle") {
            titles.push(t.clone());
        } else if t.contains("· cycle") && !t.contains(" — ") && i > 0 {
            titles.push(format!("{} — {t}", texts[i - 1]));
        }
    }
    let shares: Vec<(String, f64, f64, f64)> = titles
        .iter()
        .filter_map(|t| {
            let (name, rest) = t.split_once(" — ")?;
            let (area, rest) = rest.split_once(" % · cycle ")?;
            let (cycle, rest) = rest.split_once(" % (")?;
            let wh = rest.strip_suffix(" Wh)")?;
            Some((name.to_owned(), area.parse().ok()?, cycle.parse().ok()?, wh.parse().ok()?))
        })
        .collect();
    let names: Vec<&str> = shares.iter().map(|s| s.0.as_str()).collect();
    assert_eq!(
        names,
        ["base (p_base_w)", "copper (k_t·T²)", "iron (k_i·ω)", "windage (k_w·ω³)"],
        "{titles:?}"
    );
    let area: f64 = shares.iter().map(|s| s.1).sum();
    let cycle: f64 = shares.iter().map(|s| s.2).sum();
    assert!((area - 100.0).abs() <= 2.0, "the rounded shares add to {area}: {shares:?}");
    assert!((cycle - 100.0).abs() <= 2.0, "the rounded cycle shares add to {cycle}: {shares:?}");
    // Each term's energy is its share of the total (to the rounding of both).
    let energy: f64 = shares.iter().map(|s| s.3).sum();
    for s in &shares {
        assert!((100.0 * s.3 / energy - s.2).abs() <= 1.5, "{s:?} of {energy} Wh");
    }
    // A model of free-signed terms (poly3) has no such separation: no figure.
    let o = evld(dir.path(), &["calibrate", "--model", "poly3", "--out", "p"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!dir.path().join("p/loss_terms.png").exists());
    assert!(!std::fs::read_to_string(dir.path().join("p/index.html")).unwrap().contains("loss_terms.png"));
    assert_readable_on_a_phone(&out);
}

#[test]
fn a_coefficient_held_at_its_bound_is_a_caveat_of_the_verdict() {
    let dir = tempfile::tempdir().unwrap();
    // Losses that fall with speed: the iron-loss coefficient is pulled below 0.
    let points = [500.0, 1500.0, 2500.0, 3500.0, 4500.0]
        .into_iter()
        .flat_map(|n| [10.0, 30.0, 50.0, 70.0, 90.0].into_iter().map(move |t| (n, t)));
    let text = map_csv(points, |t, w| 600.0 + 0.35 * t * t - 0.8 * w);
    let map = PathBuf::from(write(dir.path(), "falling.csv", &text));
    let out = calibrate(dir.path(), &map, None, &["--shape", "none"], "r");
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let v = verdict(&html);
    assert!(v.contains("k_i is held at its bound 0"), "{v}");
    assert!(v.contains("held at 0</td>"), "the table marks it: {v}");
    assert!(v.contains("What to do: "), "{v}");
}

#[test]
fn a_public_map_with_two_regions_reads_well_on_a_phone() {
    let dir = tempfile::tempdir().unwrap();
    let public = data("data/motors/public");
    let out = calibrate(
        dir.path(),
        &public.join("advisor_mc_ac59_grid.csv"),
        Some(&public.join("advisor_mc_ac59_envelope.csv")),
        &["--model", "auto", "--regions", "2"],
        "r",
    );
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let v = verdict(&html);
    assert!(v.contains("chosen by cross-validation") && v.contains("constant torque"), "{v}");
    assert!(v.contains("<ul class=\"caveats\">"), "{v}");
    // The headline's efficiency error is the whole map's: both regions' points pooled, as
    // loss_map.csv gives them (each region's is in the table).
    let csv = std::fs::read_to_string(out.join("loss_map.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (measured, fitted) = (col("efficiency_pct"), col("fitted_efficiency_pct"));
    let errors: Vec<f64> = lines
        .map(|l| {
            let c: Vec<f64> = l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect();
            c[fitted] - c[measured]
        })
        .collect();
    let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    let largest = errors.iter().fold(0.0_f64, |m, e| m.max(e.abs()));
    let said = format!("efficiency error {rmse:.2} pp RMSE, {largest:.2} pp at worst");
    assert!(v.contains(&said), "{said} in {v}");
    assert_readable_on_a_phone(&out);
}

#[test]
fn the_simulation_opens_with_consumption_range_efficiency_and_the_trace_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let o = evld(dir.path(), &["simulate", "--out", "s"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("s");
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let v = verdict(&html);
    for needle in
        ["Wh/km", "range on a full battery", "motoring", "generating", "distance against the cycle", "losses"]
    {
        assert!(v.contains(needle), "{needle} missing from the verdict:\n{v}");
    }
    assert_readable_on_a_phone(&out);
}

#[test]
fn a_maps_own_losses_are_shown_as_their_total_not_as_zero_copper_and_iron() {
    let dir = tempfile::tempdir().unwrap();
    let map = data("data/motors/s3m3_standin_map.csv");
    let o = evld(dir.path(), &["simulate", "--motor", &map.display().to_string(), "--out", "s"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let console = common::stdout(&o);
    assert!(console.contains("loss terms") && console.contains("total only: not split"), "{console}");
    assert!(!console.contains("max copper loss") && !console.contains("max iron loss"), "{console}");
    let out = dir.path().join("s");
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("total only: not split"), "the report's summary says so");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["max_copper_loss_w"].is_null() && summary["max_total_loss_w"].as_f64().unwrap() > 0.0);
    let losses = std::fs::read_to_string(out.join("losses_time.svg")).unwrap();
    assert!(losses.contains("total loss") && !losses.contains("copper"), "one total line");
}

#[test]
fn a_batch_summary_shows_each_maps_fit_and_caveats_in_a_figure() {
    let dir = tempfile::tempdir().unwrap();
    let isolated = isolated_columns_map(dir.path());
    let pm25 = data("data/motors/public/advisor_mc_pm25_long.csv");
    let o = evld(
        dir.path(),
        &["calibrate", &isolated.display().to_string(), &pm25.display().to_string(), "--out", "b"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("b");
    let html = std::fs::read_to_string(out.join("summary.html")).unwrap();
    assert!(html.contains("<div class=\"figbox\"><img src=\"summary.png\""), "{html}");
    assert!(html.contains("<th>caveats</th>") && html.contains("/index.html"), "{html}");
    let svg = std::fs::read_to_string(out.join("summary.svg")).unwrap();
    assert!(svg.contains("isolated.csv") && svg.contains("advisor_mc_pm25_long.csv"), "both maps drawn");
    assert!(svg.contains("caveat"), "the caveat counts are drawn");
    assert!(out.join("DejaVuSans.ttf").exists(), "the font beside the page and its SVG");
}

/// A motoring-only map fitted with both quadrants asked says it is a motoring fit, and the
/// caveats quote speeds in rpm, as the report's axes are (issue 37).
#[test]
fn a_motoring_fit_says_so_and_its_caveats_speak_rpm() {
    let dir = tempfile::tempdir().unwrap();
    let map = data("data/motors/public/advisor_mc_pm25_grid.csv");
    let envelope = data("data/motors/public/advisor_mc_pm25_envelope.csv");
    let out = dir.path().join("pm25");
    let args = [
        "calibrate",
        map.to_str().unwrap(),
        "--envelope",
        envelope.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let o = evld(dir.path(), &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("quadrants</td><td>motoring (the map has no generating points)"), "{page}");
    let fit: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("fit.json")).unwrap()).unwrap();
    for c in fit["caveats"].as_array().unwrap() {
        let text = c["text"].as_str().unwrap();
        assert!(!text.contains("rad/s"), "{text}");
    }
    assert!(fit["caveats"].as_array().unwrap().iter().any(|c| c["text"].as_str().unwrap().contains(" rpm")));
}

/// A simulation with a fitted model carries the fit's verdict into its own, and says what
/// its consumption counts (issue 37).
#[test]
fn a_simulation_quotes_its_fits_verdict_and_what_consumption_counts() {
    let dir = tempfile::tempdir().unwrap();
    let fit_dir = dir.path().join("fit");
    let o = evld(dir.path(), &["calibrate", "--no-report", "--out", fit_dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let fit = fit_dir.join("fit.json");
    let sim = dir.path().join("sim");
    let o =
        evld(dir.path(), &["simulate", "--losses", fit.to_str().unwrap(), "--out", sim.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = std::fs::read_to_string(sim.join("index.html")).unwrap();
    assert!(
        page.contains("the fit the losses come from</th><td>calibrate&#39;s verdict: good (1 caveat: coefficient_uncertain); thesis, 1 region"),
        "{page}"
    );
    assert!(
        page.contains("what consumption counts</th><td>the net energy at the battery&#39;s terminals"),
        "{page}"
    );
}

#[test]
fn the_efficiency_maps_take_a_fixed_colour_scale() {
    let dir = tempfile::tempdir().unwrap();
    let o = evld(dir.path(), &["calibrate", "--efficiency-range", "85:95", "--out", "r"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("r");
    for figure in ["efficiency_map.svg", "measured_efficiency_map.svg"] {
        let svg = std::fs::read_to_string(out.join(figure)).unwrap();
        // The colour bar's labels (right of the plots) run from 85 to 95 exactly.
        let bar = colour_bar_labels(&svg);
        let (lo, hi) = bar.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        assert_eq!((lo, hi), (85.0, 95.0), "{figure}: {bar:?}");
    }
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("The colour scale is fixed at 85–95 %"), "the caption says so");
    let o = evld(dir.path(), &["calibrate", "--efficiency-range", "95:85", "--no-report", "--out", "bad"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("`95:85` is no efficiency range: give LO:HI in percent"), "{}", stderr(&o));
}

/// Issue 37: on simulate's torque–speed map the legend covers no limit point and the fewest
/// time-spent dots of any corner, and no contour label sits on a dot.
#[test]
fn the_operating_points_map_keeps_its_legend_and_labels_off_the_dots() {
    let dir = tempfile::tempdir().unwrap();
    let pm25 = data("data/motors/public/advisor_mc_pm25_grid.csv").display().to_string();
    let pm25_envelope = data("data/motors/public/advisor_mc_pm25_envelope.csv").display().to_string();
    let runs: [&[&str]; 2] = [
        &["simulate", "--out", "a"],
        &["simulate", "--motor", &pm25, "--envelope", &pm25_envelope, "--gear-ratio", "auto", "--out", "b"],
    ];
    for args in runs {
        let o = evld(dir.path(), args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        let out = dir.path().join(args[args.len() - 1]);
        assert_no_text_overlaps(&out);
        let svg = std::fs::read_to_string(out.join("torque_speed.svg")).unwrap();
        let circles = |fill: &str| -> Vec<(f64, f64, f64)> {
            elements(&svg, "circle")
                .into_iter()
                .filter(|(e, _)| attr(e, "fill") == Some(fill))
                .map(|(e, _)| (number(e, "cx"), number(e, "cy"), number(e, "r")))
                .collect()
        };
        let (dots, flagged) = (circles("#505050"), circles("#C81E1E"));
        assert!(dots.len() > 50, "{args:?}: {} dots", dots.len());
        let rects: Vec<(f64, f64, f64, f64)> = elements(&svg, "rect")
            .into_iter()
            .map(|(e, _)| {
                let (x, y) = (number(e, "x"), number(e, "y"));
                (x, y, x + number(e, "width"), y + number(e, "height"))
            })
            .collect();
        let legend = elements(&svg, "rect")
            .into_iter()
            .position(|(e, _)| attr(e, "stroke") == Some("#282828") && attr(e, "fill") == Some("none"))
            .map(|k| rects[k])
            .expect("no legend box");
        let inside = |b: (f64, f64, f64, f64), p: &(f64, f64, f64)| {
            p.0 >= b.0 && p.0 <= b.2 && p.1 >= b.1 && p.1 <= b.3
        };
        // The legend's entries are drawn inside its box: a dot and a limit point of its own.
        let limit_points = flagged.iter().filter(|p| inside(legend, p)).count();
        assert!(limit_points <= 1, "{args:?}: the legend covers {limit_points} limit points");
        // The contour labels' pale backings (36 px high) clear of every dot.
        let labels: Vec<(f64, f64, f64, f64)> = elements(&svg, "rect")
            .into_iter()
            .zip(&rects)
            .filter(|((e, _), _)| attr(e, "height") == Some("36") && attr(e, "opacity") == Some("0.85"))
            .map(|(_, r)| *r)
            .collect();
        assert!(!labels.is_empty(), "{args:?}: no contour label");
        for b in &labels {
            for d in &dots {
                let (dx, dy) = ((b.0 - d.0).max(d.0 - b.2).max(0.0), (b.1 - d.1).max(d.1 - b.3).max(0.0));
                assert!(dx.hypot(dy) >= d.2, "{args:?}: the label at {b:?} sits on the dot at {d:?}");
            }
        }
    }
}
