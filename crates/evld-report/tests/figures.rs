//! Every figure renders: to SVG with its axis labels, and to a PNG that decodes at 1600×1000
//! and is not blank.

use evld_report::{
    CalibrateFigure, CalibrateReport, EnergyBudget, Field, FitPoint, Outline, SimSeries, SimulateFigure,
    SimulateReport, Table, calibrate_report, render, simulate_report,
};

fn calibrate_data() -> CalibrateReport {
    let envelope: Vec<(f64, f64)> =
        (0..=12).map(|i| f64::from(i) * 1000.0).map(|n| (n, 80.0_f64.min(260_000.0 / n.max(1.0)))).collect();
    let mut points = Vec::new();
    for i in 1..=12 {
        let n = f64::from(i) * 1000.0;
        let tmax = 80.0_f64.min(260_000.0 / n);
        for l in 1..=10 {
            for sign in [1.0, -1.0] {
                let t = sign * tmax * f64::from(l) / 10.0;
                let w = n * std::f64::consts::PI / 30.0;
                let loss = 300.0 + 0.35 * t * t + 1.5 * w;
                let p = (t * w).abs();
                let eta = if sign > 0.0 { p / (p + loss) } else { (p - loss) / p } * 100.0;
                points.push(FitPoint {
                    speed_rpm: n,
                    torque_nm: t,
                    sem_loss_w: loss + f64::from(l % 3) - 1.0,
                    fitted_loss_w: loss,
                    efficiency_pct: eta,
                    fitted_efficiency_pct: eta + 0.01 * f64::from(l % 2),
                    region: usize::from(n > 3250.0),
                });
            }
        }
    }
    let speeds_rpm: Vec<f64> = (0..=120).map(|i| f64::from(i) * 100.0).collect();
    let torques_nm: Vec<f64> = (-80..=80).map(f64::from).collect();
    let field = |f: &dyn Fn(f64, f64) -> f64| Field {
        values: torques_nm.iter().flat_map(|&t| speeds_rpm.iter().map(move |&n| f(n, t))).collect(),
        speeds_rpm: speeds_rpm.clone(),
        torques_nm: torques_nm.clone(),
        outlines: Vec::new(),
    };
    let loss_field = field(&|n, t| 300.0 + 0.35 * t * t + 1.5 * n * std::f64::consts::PI / 30.0);
    let efficiency_field = field(&|n, t| {
        let w = n * std::f64::consts::PI / 30.0;
        let p = (t * w).abs();
        if p > 0.0 { (100.0 * p / (p + 300.0 + 0.35 * t * t + 1.5 * w)).max(0.0) } else { 0.0 }
    });
    // Line cuts at three speeds, and the thesis model's four terms over the motoring plane.
    let line_cuts = [2000.0, 6000.0, 10000.0]
        .iter()
        .map(|&n| {
            let w = n * std::f64::consts::PI / 30.0;
            let eta = |t: f64| 100.0 * t * w / (t * w + 300.0 + 0.35 * t * t + 1.5 * w);
            let limit = 80.0_f64.min(260_000.0 / n);
            evld_report::LineCut {
                speed_rpm: n,
                measured: (1..=10).map(|l| limit * f64::from(l) / 10.0).map(|t| (t, eta(t) + 0.2)).collect(),
                fitted: (1..=40).map(|l| limit * f64::from(l) / 40.0).map(|t| (t, eta(t))).collect(),
            }
        })
        .collect();
    let motoring: Vec<f64> = (0..=80).map(f64::from).collect();
    let term = |label: &str, share: f64, part: &dyn Fn(f64, f64) -> f64| evld_report::LossTermMap {
        label: label.into(),
        share_of_loss_pct: share,
        cycle_share: Some((share, 10.0 * share)),
        share_pct: Field {
            values: motoring
                .iter()
                .flat_map(|&t| speeds_rpm.iter().map(move |&n| (n, t)))
                .map(|(n, t)| {
                    let w = n * std::f64::consts::PI / 30.0;
                    100.0 * part(t, w) / (300.0 + 0.35 * t * t + 1.5 * w)
                })
                .collect(),
            speeds_rpm: speeds_rpm.clone(),
            torques_nm: motoring.clone(),
            outlines: Vec::new(),
        },
    };
    let loss_terms = vec![
        term("base (p_base_w)", 30.0, &|_, _| 300.0),
        term("copper (k_t·T²)", 30.0, &|t, _| 0.35 * t * t),
        term("iron (k_i·ω)", 40.0, &|_, w| 1.5 * w),
        term("windage (k_w·ω³)", 0.0, &|_, _| 0.0),
    ];
    // What the speed lines cover (evld_fit's rule): each line from its lowest to its highest
    // torque, between two lines within both.
    let (mut upper, mut lower) = (Vec::new(), Vec::new());
    for i in 1..=12 {
        let (n, top) = (f64::from(i) * 1000.0, 80.0_f64.min(260_000.0 / (f64::from(i) * 1000.0)));
        if i > 1 {
            let before = f64::from(i - 1) * 1000.0;
            let top_before = 80.0_f64.min(260_000.0 / before);
            let (step_up, step_down) = (top.min(top_before), top.max(top_before) / 10.0);
            upper.extend([(before, step_up), (n, step_up)]);
            lower.extend([(before, step_down), (n, step_down)]);
        }
        upper.push((n, top));
        lower.push((n, top / 10.0));
    }
    let mirrored = |c: &[(f64, f64)]| c.iter().map(|&(n, t)| (n, -t)).collect();
    let coverage = vec![
        Outline { upper: upper.clone(), lower: lower.clone() },
        Outline { upper: mirrored(&lower), lower: mirrored(&upper) },
    ];
    CalibrateReport {
        coverage,
        line_cuts,
        loss_terms,
        subject: "test map, thesis, 1 region".into(),
        title: "test_map.xlsx".into(),
        header: Table::new("Input", &["item", "value"]),
        coefficients: Table::new("Coefficients", &["region", "coefficient"]),
        points,
        efficiency_field,
        loss_field,
        envelope,
        generating: true,
        base_speed_rpm: Some(3250.0),
        region_notes: vec!["constant torque: p_base_w = 300".into(), "constant power: p_base_w = 301".into()],
        region_labels: vec!["constant torque: RMSE 0.8 W".into(), "constant power: RMSE 0.8 W".into()],
        ..CalibrateReport::default()
    }
}

fn simulate_data() -> SimulateReport {
    simulate_data_of(600)
}

/// A run of `n` one-second steps.
fn simulate_data_of(n: u32) -> SimulateReport {
    let t: Vec<f64> = (0..n).map(f64::from).collect();
    let v: Vec<f64> = t.iter().map(|x| 60.0 * (x / 100.0).sin().abs()).collect();
    let s = SimSeries {
        reference_kmh: v.clone(),
        speed_kmh: v.iter().map(|x| x * 0.98).collect(),
        limit_flag: t.iter().map(|x| i8::from(*x > 500.0)).collect(),
        applied_force_n: v.iter().map(|x| 20.0 * x - 300.0).collect(),
        traction_limit_n: vec![2400.0; n as usize],
        braking_limit_n: vec![2500.0; n as usize],
        shaft_rpm: v.iter().map(|x| x * 80.0).collect(),
        torque_nm: v.iter().map(|x| x - 30.0).collect(),
        motor_power_kw: v.iter().map(|x| x / 3.0 - 10.0).collect(),
        battery_power_kw: v.iter().map(|x| x / 2.8 - 9.0).collect(),
        efficiency_pct: v.iter().map(|x| (*x > 1.0).then_some(80.0 + x / 10.0)).collect(),
        copper_loss_w: v.iter().map(|x| 0.35 * (x - 30.0) * (x - 30.0)).collect(),
        iron_loss_w: v.iter().map(|x| 1.5 * x * 8.0).collect(),
        total_loss_w: v.iter().map(|x| 300.0 + 0.35 * (x - 30.0) * (x - 30.0) + 12.0 * x).collect(),
        speed_error_kmh: v.iter().map(|x| (x * 0.1).sin() * 3.0).collect(),
        soc_pct: (0..n).map(|i| 90.0 - f64::from(i) * 0.01).collect(),
        battery_energy_wh: (0..n).map(|i| f64::from(i) * 1.5).collect(),
        time_s: t,
    };
    SimulateReport {
        title: "EV Model 1 on test".into(),
        verdict: evld_report::Verdict::default(),
        losses_split: true,
        mirrored_quadrant: Some("generating".into()),
        header: Table::new("Inputs", &["item", "value"]),
        summary: Table::new("Summary", &["quantity", "evld"]),
        trace: Table::new("Trace", &["check", "value", "tolerance"]),
        series: s,
        torque_limit: (0..=100)
            .map(|i| f64::from(i) * 50.0)
            .map(|n| (n, 80.0_f64.min(260_000.0 / n.max(1.0))))
            .collect(),
        power_limit: (0..=100).map(|i| f64::from(i) * 50.0).map(|n| (n, 27.0_f64.min(n * 0.00847))).collect(),
        envelope: vec![(0.0, 80.0), (3000.0, 80.0), (5000.0, 40.0)],
        efficiency_field: Field {
            speeds_rpm: (0..=50).map(|i| f64::from(i) * 100.0).collect(),
            torques_nm: (-40..=40).map(|j| f64::from(j) * 2.0).collect(),
            values: (-40..=40)
                .flat_map(|j| (0..=50).map(move |i| (f64::from(i), f64::from(j))))
                .map(|(i, j)| {
                    if i > 0.0 && j.abs() > 0.0 { 95.0 - 30.0 / i - 10.0 / j.abs() } else { 0.0 }.max(0.0)
                })
                .collect(),
            outlines: Vec::new(),
        },
        energy: EnergyBudget {
            wheel_traction_wh: 900.0,
            wheel_braking_wh: 200.0,
            shaft_work_wh: 720.0,
            motoring_shaft_wh: 880.0,
            generating_shaft_wh: 160.0,
            transmission_loss_wh: 60.0,
            motoring_loss_wh: 90.0,
            generating_loss_wh: 20.0,
            idle_loss_wh: 5.0,
            base_loss_wh: 30.0,
            copper_loss_wh: 25.0,
            iron_loss_wh: 60.0,
            battery_drawn_wh: 1000.0,
            battery_regenerated_wh: 165.0,
            ..EnergyBudget::default()
        },
    }
}

/// Decode a PNG, check its size, and count the distinct colours inside the plot area.
fn check_png(name: &str, bytes: &[u8]) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap_or_else(|e| panic!("{name}: not a PNG: {e}"));
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (1600, 1000), "{name}");
    let channels = info.line_size / info.width as usize;
    let mut colours = std::collections::BTreeSet::new();
    // The plot area: away from the margins, where titles and tick labels sit.
    for y in (150..850).step_by(7) {
        for x in (200..1350).step_by(7) {
            let i = y * info.line_size + x * channels;
            colours.insert((buf[i], buf[i + 1], buf[i + 2]));
        }
    }
    assert!(colours.len() > 3, "{name}: the plot area is blank ({} colours)", colours.len());
}

#[test]
fn every_calibrate_figure_renders() {
    let data = calibrate_data();
    for figure in CalibrateFigure::ALL {
        let png = render::png(figure.file_name(), |root| figure.draw(root, &data)).unwrap();
        check_png(figure.file_name(), &png);
        let svg = render::svg(figure.file_name(), |root| figure.draw(root, &data)).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("</svg>"), "{}", figure.file_name());
        let labels: &[&str] = match figure {
            CalibrateFigure::Parity => &["SEM loss from the map [W]", "fitted loss [W]"],
            CalibrateFigure::ResidualHistogram => {
                &["fitted − SEM loss [W]", "points", "test map, thesis, 1 region"]
            }
            CalibrateFigure::ResidualMap => {
                &["speed [rpm]", "fitted − SEM loss [W]", "Loss error (fitted − SEM) — test map"]
            }
            CalibrateFigure::EfficiencyMap => {
                &["speed [rpm]", "torque [N·m]", "efficiency [%]", "base speed 3250 rpm"]
            }
            CalibrateFigure::LineCuts => &["torque [N·m]", "efficiency [%]", "2000 rpm", "10000 rpm"],
            CalibrateFigure::LossTerms => &[
                "speed [rpm]",
                "copper (k_t·T²)",
                "30 % · cycle 30 % (300 Wh)",
                "share of the loss [%]",
                "Loss separation — test map",
            ],
            _ => &["speed [rpm]", "torque [N·m]"],
        };
        for label in labels {
            assert!(svg.contains(label), "{}: SVG lacks the label {label:?}", figure.file_name());
        }
    }
}

#[test]
fn every_simulate_figure_renders() {
    let data = simulate_data();
    for figure in SimulateFigure::ALL {
        let png = render::png(figure.file_name(), |root| figure.draw(root, &data)).unwrap();
        check_png(figure.file_name(), &png);
        let svg = render::svg(figure.file_name(), |root| figure.draw(root, &data)).unwrap();
        assert!(svg.contains("</svg>"));
        let texts: &[&str] = match figure {
            SimulateFigure::Energy => &[
                "copper loss 25.0 Wh",
                "iron loss 60.0 Wh",
                "shaft work, net 720.0 Wh",
                "drawn 1000.0 = net 835.0 + regenerated 165.0 Wh",
                "wheels: driving 900.0, braking 200.0 Wh",
                "wheel work, net 700.0 Wh",
            ],
            SimulateFigure::TorqueSpeed => {
                &["motor efficiency [%]", "time spent (area ∝ s", "motor at its limit"]
            }
            _ => &[],
        };
        for text in texts {
            assert!(svg.contains(text), "{}: SVG lacks {text:?}", figure.file_name());
        }
    }
}

/// Each energy bar's label ends inside the bars' panel (the left 64 % of the figure), clear
/// of the legend beside it, at the longest numbers either unit writes: 9999.9 Wh just below
/// kWh, a 640 km run's 121.12 kWh, and four-digit kWh (ten times that run). A 640 km run's
/// `battery: drawn 121122.6 Wh = net 105390.3 Wh + regenerated 15732.3 Wh` ran into the
/// legend, and at 9999.9 Wh the losses' label ended at 1048 px.
#[test]
fn the_energy_labels_end_within_their_panel() {
    use plotters::style::IntoFont;
    for drawn_wh in [9_999.9, 121_122.6, 1_211_226.0] {
        let mut data = simulate_data();
        let e = &mut data.energy;
        let k = drawn_wh / e.battery_drawn_wh;
        for value in [
            &mut e.wheel_traction_wh,
            &mut e.wheel_braking_wh,
            &mut e.shaft_work_wh,
            &mut e.motoring_shaft_wh,
            &mut e.generating_shaft_wh,
            &mut e.transmission_loss_wh,
            &mut e.motoring_loss_wh,
            &mut e.generating_loss_wh,
            &mut e.idle_loss_wh,
            &mut e.base_loss_wh,
            &mut e.copper_loss_wh,
            &mut e.iron_loss_wh,
            &mut e.windage_loss_wh,
            &mut e.other_loss_wh,
            &mut e.battery_drawn_wh,
            &mut e.battery_regenerated_wh,
        ] {
            // Every digit a 9: the widest numbers the magnitude writes.
            *value = (*value * k).max(1.0);
            let digits = value.log10().floor() as i32 + 1;
            *value = 10f64.powi(digits) - 0.01;
        }
        let svg = render::svg("energy.svg", |root| SimulateFigure::Energy.draw(root, &data)).unwrap();
        let labels: Vec<(f64, String)> = svg
            .split("<text")
            .skip(1)
            .filter_map(|t| {
                let body = t[t.find('>')? + 1..t.find("</text>")?].trim().to_owned();
                let at = t.find(" x=\"")? + 4;
                let x = t[at..at + t[at..].find('"')?].parse::<f64>().ok()?;
                let prefixes = ["wheels:", "transmission:", "shaft:", "losses:", "motor:", "battery:"];
                prefixes.iter().any(|p| body.starts_with(p)).then_some((x, body))
            })
            .collect();
        assert_eq!(labels.len(), 6, "{drawn_wh} Wh: {labels:?}");
        let panel_px = 1600.0 * 0.64;
        for (x, label) in labels {
            let text = label.replace("&amp;", "&");
            let (width, _) = ("DejaVu Sans", 33.0).into_font().box_size(&text).unwrap();
            assert!(
                x + f64::from(width) <= panel_px,
                "{drawn_wh} Wh: {text:?} ends at {} px, beyond the panel's {panel_px} px",
                x + f64::from(width)
            );
        }
    }
}

#[test]
fn reports_are_reproducible_and_self_contained() {
    let a = calibrate_report(&calibrate_data()).unwrap();
    let b = calibrate_report(&calibrate_data()).unwrap();
    assert_eq!(a, b, "two renders of the same calibrate report differ");
    let (name, html) = a.last().unwrap();
    assert_eq!(name, "index.html");
    let html = String::from_utf8(html.clone()).unwrap();
    for figure in CalibrateFigure::ALL {
        assert!(
            html.contains(&format!("src=\"{}\"", figure.file_name())),
            "{} not linked",
            figure.file_name()
        );
    }
    assert!(!html.contains("<script") && !html.contains("http://") && !html.contains("https://"));
    let s = simulate_report(&simulate_data()).unwrap();
    assert_eq!(s, simulate_report(&simulate_data()).unwrap());
    // A PNG and an SVG per figure, the font and its licence, the page.
    assert_eq!(s.len(), 2 * SimulateFigure::ALL.len() + 3);
    for figure in SimulateFigure::ALL {
        let svg = figure.file_name().replace(".png", ".svg");
        assert!(s.iter().any(|(n, _)| *n == svg), "{svg} missing");
    }
}

#[test]
fn html_escapes_user_text() {
    let mut data = calibrate_data();
    data.title = "<script>alert(1)</script>.xlsx".into();
    let files = calibrate_report(&data).unwrap();
    let html = String::from_utf8(files.last().unwrap().1.clone()).unwrap();
    assert!(!html.contains("<script>") && html.contains("&lt;script&gt;"));
}

/// The opening tags `<name …>` of an SVG.
fn tags<'a>(svg: &'a str, name: &str) -> Vec<&'a str> {
    svg.match_indices(&format!("<{name} "))
        .map(|(i, _)| &svg[i..i + svg[i..].find('>').unwrap_or(svg.len() - i)])
        .collect()
}

/// An attribute of a tag.
fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    Some(&tag[start..start + tag[start..].find('"')?])
}

fn num(tag: &str, name: &str) -> f64 {
    attr(tag, name).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN)
}

/// Each chart's plot rectangle (x0, x1, y0, y1) [px]: the extent of its grid lines, which
/// span the plot area (plotters draws them at opacity 0.2 or in the light grey).
fn plot_frames(svg: &str) -> Vec<(f64, f64, f64, f64)> {
    let grid: Vec<(f64, f64, f64, f64)> = tags(svg, "line")
        .into_iter()
        .filter(|t| attr(t, "stroke") == Some("#EEEEEE") || attr(t, "opacity") == Some("0.2"))
        .map(|t| (num(t, "x1"), num(t, "x2"), num(t, "y1"), num(t, "y2")))
        .collect();
    let mut frames = Vec::new();
    // A chart with vertical grid lines only (a bar chart): the lines' own extent.
    let verticals: Vec<_> = grid.iter().filter(|l| (l.0 - l.1).abs() < 0.5).collect();
    if !verticals.is_empty() && grid.iter().all(|l| (l.0 - l.1).abs() < 0.5) {
        let x0 = verticals.iter().map(|l| l.0).fold(f64::INFINITY, f64::min);
        let x1 = verticals.iter().map(|l| l.0).fold(f64::NEG_INFINITY, f64::max);
        let y0 = verticals.iter().map(|l| l.2.min(l.3)).fold(f64::INFINITY, f64::min);
        let y1 = verticals.iter().map(|l| l.2.max(l.3)).fold(f64::NEG_INFINITY, f64::max);
        frames.push((x0, x1, y0, y1));
    }
    for v in grid.iter().filter(|l| (l.0 - l.1).abs() < 0.5) {
        let (y0, y1) = (v.2.min(v.3), v.2.max(v.3));
        for h in grid.iter().filter(|l| (l.2 - l.3).abs() < 0.5) {
            let (x0, x1) = (h.0.min(h.1), h.0.max(h.1));
            if v.0 >= x0 - 0.5 && v.0 <= x1 + 0.5 && h.2 >= y0 - 0.5 && h.2 <= y1 + 0.5 {
                let frame = (x0, x1, y0, y1);
                if !frames.contains(&frame) {
                    frames.push(frame);
                }
            }
        }
    }
    frames
}

/// Every point of every drawn series (polylines, polygons, circles; not plotters' own black
/// axis lines and ticks) lies inside one plot rectangle, within 2 px of rounding.
fn assert_inside_frames(name: &str, svg: &str) {
    let frames = plot_frames(svg);
    assert!(!frames.is_empty(), "{name}: no plot frame found");
    let inside = |x: f64, y: f64| {
        frames.iter().any(|f| x >= f.0 - 2.0 && x <= f.1 + 2.0 && y >= f.2 - 2.0 && y <= f.3 + 2.0)
    };
    let mut points = Vec::new();
    for kind in ["polyline", "polygon"] {
        for t in tags(svg, kind).into_iter().filter(|t| attr(t, "stroke") != Some("#000000")) {
            for pair in attr(t, "points").unwrap_or("").split_whitespace() {
                let (x, y) = pair.split_once(',').expect("x,y");
                points.push((kind, x.parse::<f64>().unwrap(), y.parse::<f64>().unwrap()));
            }
        }
    }
    points.extend(tags(svg, "circle").into_iter().map(|t| ("circle", num(t, "cx"), num(t, "cy"))));
    assert!(!points.is_empty() || svg.contains("<rect"), "{name}: nothing drawn");
    for (kind, x, y) in points {
        assert!(inside(x, y), "{name}: a {kind} point ({x}, {y}) lies outside every plot frame {frames:?}");
    }
}

/// Every text of the SVG is at least the house minimum (8 pt at a 16 cm column).
fn assert_text_sizes(name: &str, svg: &str) {
    let texts = tags(svg, "text");
    assert!(!texts.is_empty(), "{name}: no text");
    for t in texts {
        let size = num(t, "font-size");
        assert!(size >= evld_report::MIN_FONT_SIZE_PX, "{name}: text of font-size {size} px: {t}");
    }
}

#[test]
fn every_figure_keeps_its_lines_in_their_frame_and_its_text_readable() {
    let data = calibrate_data();
    for figure in CalibrateFigure::ALL {
        let svg = render::svg(figure.file_name(), |root| figure.draw(root, &data)).unwrap();
        assert_inside_frames(figure.file_name(), &svg);
        assert_text_sizes(figure.file_name(), &svg);
    }
    let mut data = simulate_data();
    // Lines that would leave a frame: a spike far above the rest, a dip below zero.
    data.series.speed_kmh[300] = 500.0;
    data.series.copper_loss_w[200] = -1e6;
    for figure in SimulateFigure::ALL {
        let svg = render::svg(figure.file_name(), |root| figure.draw(root, &data)).unwrap();
        assert_inside_frames(figure.file_name(), &svg);
        assert_text_sizes(figure.file_name(), &svg);
    }
}

/// The texts inside a frame, and those right of it (the colour bar's), parsed as numbers.
fn numbers(svg: &str, frame: (f64, f64, f64, f64)) -> (Vec<f64>, Vec<f64>) {
    let (mut inside, mut right) = (Vec::new(), Vec::new());
    for (i, _) in svg.match_indices("<text ") {
        let tag = &svg[i..i + svg[i..].find('>').unwrap()];
        let body_start = i + tag.len() + 1;
        let body = &svg[body_start..body_start + svg[body_start..].find("</text>").unwrap()];
        let Ok(v) = body.trim().parse::<f64>() else { continue };
        let (x, y) = (num(tag, "x"), num(tag, "y"));
        if x > frame.0 && x < frame.1 && y > frame.2 && y < frame.3 {
            inside.push(v);
        } else if x > frame.1 + 10.0 {
            right.push(v);
        }
    }
    (inside, right)
}

#[test]
fn iso_efficiency_maps_label_their_levels_and_their_bars_cover_the_data() {
    let data = calibrate_data();
    let in_envelope = |n: f64, t: f64| t.abs() <= 80.0_f64.min(260_000.0 / n.max(1.0)) + 1e-9;
    let f = &data.efficiency_field;
    let nx = f.speeds_rpm.len();
    let field_inside =
        f.values.iter().enumerate().filter(|(k, _)| in_envelope(f.speeds_rpm[k % nx], f.torques_nm[k / nx]));
    let all: Vec<f64> =
        field_inside.map(|(_, &v)| v).chain(data.points.iter().map(|p| p.efficiency_pct)).collect();
    let (lo, hi) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    for figure in [CalibrateFigure::MeasuredEfficiencyMap, CalibrateFigure::EfficiencyMap] {
        let svg = render::svg(figure.file_name(), |root| figure.draw(root, &data)).unwrap();
        let frame = plot_frames(&svg)[0];
        let (labels, bar) = numbers(&svg, frame);
        // Contour lines drawn, and at least five levels labelled on them, each a round level.
        assert!(
            svg.matches("stroke=\"#323232\"").count() >= 10,
            "{}: too few contour lines",
            figure.file_name()
        );
        assert!(labels.len() >= 5, "{}: contour labels {labels:?}", figure.file_name());
        assert!(labels.iter().all(|l| l.fract().abs() < 1e-9 && *l > 0.0 && *l < 100.0), "{labels:?}");
        // The bar's end labels are the data's extremes (as printed: 3 significant digits):
        // the measured map's its points', the model's its own with the points'.
        let (lo, hi) = if figure == CalibrateFigure::MeasuredEfficiencyMap {
            data.points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.efficiency_pct), b.max(p.efficiency_pct))
            })
        } else {
            (lo, hi)
        };
        let (bar_lo, bar_hi) =
            bar.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(
            bar_lo <= lo + 0.05 && bar_hi >= hi - 0.05,
            "{}: bar {bar_lo}..{bar_hi}, data {lo}..{hi}",
            figure.file_name()
        );
    }
    // The difference map: symmetric about zero, ends at ± the largest difference.
    let svg = render::svg("e", |root| CalibrateFigure::EfficiencyErrorMap.draw(root, &data)).unwrap();
    let (_, bar) = numbers(&svg, plot_frames(&svg)[0]);
    let (bar_lo, bar_hi) =
        bar.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    assert!((bar_lo + bar_hi).abs() < 1e-12 && bar_hi >= 0.01, "difference bar {bar_lo}..{bar_hi}");
    assert!(
        CalibrateFigure::EfficiencyErrorMap.caption(&data).contains("±0.0100 pp"),
        "{}",
        CalibrateFigure::EfficiencyErrorMap.caption(&data)
    );
}

#[test]
fn the_svg_checks_catch_a_line_out_of_its_frame_and_small_text() {
    let frame = concat!(
        r##"<line opacity="0.2" stroke="#000000" x1="100" y1="900" x2="100" y2="50"/>"##,
        r##"<line opacity="0.2" stroke="#000000" x1="100" y1="900" x2="1400" y2="900"/>"##,
    );
    let inside = format!(r##"<svg>{frame}<polyline stroke="#0072B2" points="100,50 1400,900 "/></svg>"##);
    assert_inside_frames("inside", &inside);
    let outside = format!(r##"<svg>{frame}<polyline stroke="#0072B2" points="100,50 1400,990 "/></svg>"##);
    assert!(std::panic::catch_unwind(|| assert_inside_frames("outside", &outside)).is_err());
    let small = r#"<svg><text x="1" y="1" font-size="20.97">5</text></svg>"#;
    assert!(std::panic::catch_unwind(|| assert_text_sizes("small", small)).is_err());
}

#[test]
fn the_figures_say_what_the_data_are() {
    let sim = simulate_data();
    let svg = |figure: SimulateFigure, r: &SimulateReport| {
        render::svg(figure.file_name(), |root| figure.draw(root, r)).unwrap()
    };
    // The energy books: the transmission's loss and each quadrant's energies.
    let energy = svg(SimulateFigure::Energy, &sim);
    for needle in
        ["transmission loss 60.0 Wh", "shaft work, generating 160.0 Wh", "loss while motoring 90.0 Wh"]
    {
        assert!(energy.contains(needle), "{needle} missing from the energy figure");
    }
    // A mirrored quadrant is labelled, standstill is left out of the dwell dots.
    let map = svg(SimulateFigure::TorqueSpeed, &sim);
    assert!(map.contains("generating: mirrored from the other quadrant"), "no mirrored label");
    assert!(map.contains("left out)"), "no standstill note");
    // Losses that are not split show as their total only.
    let split = svg(SimulateFigure::LossesTime, &sim);
    assert!(split.contains("copper K_T·T²"));
    let total = svg(SimulateFigure::LossesTime, &SimulateReport { losses_split: false, ..sim.clone() });
    assert!(!total.contains("copper") && total.contains("total loss"), "unsplit losses as their total");
    // The envelope's power is the limit the run used.
    assert!(svg(SimulateFigure::PowerSpeed, &sim).contains("envelope power (the limit used)"));
    // Parity: a series per region with its label, and the ±5 % band.
    let data = calibrate_data();
    let parity = render::svg("p", |root| CalibrateFigure::Parity.draw(root, &data)).unwrap();
    for needle in ["constant torque: RMSE 0.8 W", "constant power: RMSE 0.8 W", "±5 %"] {
        assert!(parity.contains(needle), "{needle} missing from the parity plot");
    }
    // The fitted map draws the measured map's iso-lines dashed, and marks both peaks.
    let fitted = render::svg("e", |root| CalibrateFigure::EfficiencyMap.draw(root, &data)).unwrap();
    // The contour lines are 1 px wide; the dashed measured lines' dashes 2 px.
    let dashes = |svg: &str| svg.matches(r##"stroke="#323232" stroke-width="2""##).count();
    assert!(fitted.contains("fitted peak") && fitted.contains("measured peak"));
    let measured = render::svg("m", |root| CalibrateFigure::MeasuredEfficiencyMap.draw(root, &data)).unwrap();
    assert!(measured.contains("measured peak") && !measured.contains("fitted peak"));
    assert!(dashes(&fitted) >= 20 && dashes(&measured) == 0, "{} {}", dashes(&fitted), dashes(&measured));
}

/// The power–speed figure draws one limit once: where the limit line is the envelope's power
/// (physics mode) it has no second legend entry; where it is the thesis's idealisation, both.
#[test]
fn the_power_speed_figure_names_one_limit_once() {
    let svg = |figure: SimulateFigure, r: &SimulateReport| {
        render::svg(figure.file_name(), |root| figure.draw(root, r)).unwrap()
    };
    let mut sim = simulate_data();
    let envelope_kw = |n: f64| {
        let t = if n <= 3000.0 { 80.0 } else { 80.0 - 40.0 * ((n - 3000.0) / 2000.0).min(1.0) };
        t * n * std::f64::consts::PI / 30.0 / 1000.0
    };
    sim.power_limit = (0..=100).map(|i| f64::from(i) * 50.0).map(|n| (n, envelope_kw(n))).collect();
    let physics = svg(SimulateFigure::PowerSpeed, &sim);
    assert!(physics.contains("envelope power") && !physics.contains("limit line"), "physics");
    let thesis = svg(SimulateFigure::PowerSpeed, &simulate_data());
    assert!(thesis.contains("envelope power") && thesis.contains("limit line"), "thesis");
}

/// A map far denser than a figure's pixels (a logger's 30 000 samples in one corner of the
/// plane): each figure draws a marker a cell, not one a point, and its caption says so; the
/// report is still whole.
#[test]
fn a_dense_map_is_drawn_thinned_and_says_so() {
    let mut data = calibrate_data();
    let template = data.points[0];
    let mut state = 17_u64;
    let mut next = move || {
        state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    data.points = (0..30_000)
        .map(|_| FitPoint {
            speed_rpm: 1000.0 + 1000.0 * next(),
            torque_nm: 20.0 + 20.0 * next(),
            ..template
        })
        .collect();
    let files = calibrate_report(&data).unwrap();
    let svg = |name: &str| {
        let bytes = &files.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("{name} written")).1;
        String::from_utf8(bytes.clone()).unwrap()
    };
    // 1000 rpm × 20 N·m is about 120 × 190 px of the frame: some 600 cells of 6 px.
    for name in ["residual_map.svg", "loss_maps.svg", "measured_efficiency_map.svg"] {
        let circles = svg(name).matches("<circle").count();
        assert!(circles < 5_000, "{name}: {circles} circles for 30 000 points");
    }
    let page = svg("index.html");
    assert!(page.contains(
        "30000 points are drawn as one marker per marker-sized cell (the largest |error| of each)"
    ));
}

/// A fit exact to rounding (a map made from the model itself: errors of 1e-13 pp either
/// way): its error map is drawn on the scale's least end, ±0.002 pp, with no band labelled
/// in the 13th decimal, and its caption says why.
#[test]
fn an_exact_fit_has_a_readable_error_map() {
    let mut data = calibrate_data();
    for (k, p) in data.points.iter_mut().enumerate() {
        p.fitted_efficiency_pct = p.efficiency_pct + if k % 2 == 0 { 1e-13 } else { -1e-13 };
    }
    let figure = CalibrateFigure::EfficiencyErrorMap;
    let svg = render::svg(figure.file_name(), |root| figure.draw(root, &data)).unwrap();
    assert!(svg.contains("-0.00200") && svg.contains("0.00200"), "the bar ends at ±0.002 pp");
    assert!(!svg.contains("0.0000000"), "no label in the 7th decimal or beyond");
    let caption = figure.caption(&data);
    assert!(
        caption.contains("end at ±0.00200 pp, beyond every error at a point (the largest is 9.9e-14 pp: the fit is exact for any purpose)"),
        "{caption}"
    );
}

/// A run of more steps than a figure draws one for one (30 000, a logged drive): its point
/// figures draw a marker a cell and say so; a cycle's run (600 steps) draws every step.
#[test]
fn a_long_run_is_drawn_thinned_and_says_so() {
    let long = simulate_data_of(30_000);
    for figure in [SimulateFigure::EfficiencyPoints, SimulateFigure::LossPoints] {
        let svg = render::svg(figure.file_name(), |root| figure.draw(root, &long)).unwrap();
        let circles = svg.matches("<circle").count();
        assert!(circles < 30_000, "{}: {circles} circles for 30 000 steps", figure.file_name());
        assert!(
            figure
                .caption_for(&long)
                .contains("The run's 30000 steps are drawn as one marker per marker-sized cell")
        );
    }
    let short = simulate_data();
    assert_eq!(
        SimulateFigure::EfficiencyPoints.caption_for(&short),
        SimulateFigure::EfficiencyPoints.caption()
    );
}
