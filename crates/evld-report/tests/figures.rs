//! Every figure renders: to SVG with its axis labels, and to a PNG that decodes at 1600×1000
//! and is not blank.

use evld_report::{
    CalibrateFigure, CalibrateReport, FitPoint, ModelGrid, SimSeries, SimulateFigure, SimulateReport, Table,
    calibrate_report, render, simulate_report,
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
                });
            }
        }
    }
    let speeds_rpm: Vec<f64> = (1..=24).map(|i| f64::from(i) * 500.0).collect();
    let torques_nm: Vec<f64> = (-16..=16).filter(|&i| i != 0).map(|i| f64::from(i) * 5.0).collect();
    let cells = |f: &dyn Fn(f64, f64) -> f64| -> Vec<Vec<Option<f64>>> {
        speeds_rpm
            .iter()
            .map(|&n| {
                torques_nm
                    .iter()
                    .map(|&t| (t.abs() <= 80.0_f64.min(260_000.0 / n)).then(|| f(n, t)))
                    .collect()
            })
            .collect()
    };
    let loss_w = cells(&|n, t| 300.0 + 0.35 * t * t + 1.5 * n * std::f64::consts::PI / 30.0);
    let efficiency_pct = cells(&|n, t| {
        let w = n * std::f64::consts::PI / 30.0;
        let p = (t * w).abs();
        100.0 * p / (p + 300.0 + 0.35 * t * t + 1.5 * w)
    });
    CalibrateReport {
        subject: "test map, thesis, 1 region".into(),
        title: "test_map.xlsx".into(),
        header: Table::new("Input", &["item", "value"]),
        coefficients: Table::new("Coefficients", &["region", "coefficient"]),
        points,
        grid: ModelGrid { speeds_rpm, torques_nm, loss_w, efficiency_pct },
        envelope,
        generating: true,
        base_speed_rpm: Some(3250.0),
        region_notes: vec!["constant torque: p_base_w = 300".into(), "constant power: p_base_w = 301".into()],
        ..CalibrateReport::default()
    }
}

fn simulate_data() -> SimulateReport {
    let n = 600;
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
