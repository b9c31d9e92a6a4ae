//! Reader round trips on the bundled files and on generated ones.

use approx::assert_relative_eq;
use evld_io::{MapLayout, read_envelope, read_motor_map};
use std::fmt::Write as _;
use std::path::PathBuf;

fn data(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..").join(relative)
}

#[test]
fn standin_workbook_and_csv_hold_the_same_points() {
    let xlsx = read_motor_map(&data("data/motors/s3m3_standin.xlsx")).unwrap();
    let csv = read_motor_map(&data("data/motors/s3m3_standin_map.csv")).unwrap();
    assert_eq!(xlsx.layout, MapLayout::ThesisWorkbook);
    assert_eq!(csv.layout, MapLayout::CsvLong);
    assert_eq!(xlsx.map.points().iter().filter(|p| p.torque_nm > 0.0).count(), 123);
    assert_eq!(xlsx.map.len(), csv.map.len());
    for (a, b) in xlsx.map.points().iter().zip(csv.map.points()) {
        assert_relative_eq!(a.shaft_speed_radps, b.shaft_speed_radps, max_relative = 1e-15);
        assert_relative_eq!(a.torque_nm, b.torque_nm, max_relative = 1e-12);
        assert_relative_eq!(a.efficiency_frac, b.efficiency_frac, max_relative = 1e-12);
    }
    // 1000 rpm = 104.719... rad/s exactly; the workbook's first row is 500 rpm at 25 % load.
    assert_relative_eq!(
        xlsx.map.points()[0].shaft_speed_radps,
        500.0 * std::f64::consts::PI / 30.0,
        max_relative = 1e-15
    );
    let first = xlsx.sources.get(0).unwrap();
    assert_eq!(first.row, 2);
    assert_eq!(first.sheet.as_deref(), Some("map"));
    assert_eq!(first.column, "C (efficiency [%])");
    let envelope = xlsx.envelope.unwrap();
    let from_csv = read_envelope(&data("data/motors/s3m3_standin_envelope.csv")).unwrap();
    assert_eq!(envelope.max_torque_nm(), from_csv.max_torque_nm());
    assert_relative_eq!(
        envelope.max_speed_radps(),
        12_000.0 * std::f64::consts::PI / 30.0,
        max_relative = 1e-15
    );
    assert!(xlsx.warnings.is_empty(), "{:?}", xlsx.warnings);
}

#[test]
fn grid_layout_reads_cells_and_skips_blanks() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("grid.csv");
    std::fs::write(&p, "efficiency_pct,10,20,40\n1000,85.5,88.1,\n3000,90.2,92.4,93.0\n").unwrap();
    let m = read_motor_map(&p).unwrap();
    assert_eq!(m.layout, MapLayout::CsvGrid);
    assert_eq!(m.map.len(), 5);
    assert_relative_eq!(m.map.points()[4].efficiency_frac, 0.93, max_relative = 1e-15);
    assert_relative_eq!(m.map.points()[4].torque_nm, 40.0);
    let fifth = m.sources.get(4).unwrap();
    assert_eq!((fifth.row, fifth.column.as_str()), (3, "4 (torque 40 N·m)"));
    std::fs::write(&p, "efficiency_pct,10,20\n1000,85.5,x\n").unwrap();
    let e = read_motor_map(&p).unwrap_err().to_string();
    assert!(e.contains("row 2, column 3") && e.contains("\"x\" is not a number"), "{e}");
}

#[test]
fn workbook_cells_are_located_by_sheet_row_and_letter() {
    use rust_xlsxwriter::Workbook;
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.xlsx");
    let mut wb = Workbook::new();
    let s = wb.add_worksheet();
    s.set_name("map").unwrap();
    s.write_string(0, 0, "speed [rpm]").unwrap();
    s.write_string(0, 1, "torque [Nm]").unwrap();
    s.write_string(0, 2, "efficiency [%]").unwrap();
    for r in 1..14 {
        s.write_number(r, 0, 1000.0 * f64::from(r)).unwrap();
        s.write_number(r, 1, 10.0).unwrap();
        s.write_number(r, 2, 90.0).unwrap();
    }
    s.write_number(13, 2, 104.2).unwrap();
    wb.save(&p).unwrap();
    let e = read_motor_map(&p).unwrap_err().to_string();
    assert!(
        e.contains("bad.xlsx, sheet 'map', row 14, column C (efficiency [%]): efficiency 104.2 %"),
        "{e}"
    );

    let mut wb = Workbook::new();
    wb.add_worksheet().set_name("other").unwrap();
    wb.add_worksheet().set_name("more").unwrap();
    wb.save(&p).unwrap();
    let e = read_motor_map(&p).unwrap_err().to_string();
    assert!(e.contains("none is named 'map'") && e.contains("other, more"), "{e}");

    std::fs::write(&p, b"\x89PNG\r\n\x1a\nnot a workbook").unwrap();
    let e = read_motor_map(&p).unwrap_err().to_string();
    assert!(e.contains("not a readable spreadsheet"), "{e}");
}

/// A long-format CSV of `rows` distinct points, about 30 bytes a row, with CRLF line ends.
fn large_csv(rows: usize) -> String {
    let mut text = String::from("speed_rpm,torque_nm,efficiency_pct\r\n");
    for k in 0..rows {
        let speed = 100 + k / 500;
        let torque = 1 + k % 500;
        writeln!(text, "{speed},{torque}.25,{}.5\r", 50 + k % 40).unwrap();
    }
    text
}

#[test]
fn a_large_csv_is_read_in_parallel_parts_like_a_serial_read() {
    // 250 000 rows ≈ 6.5 MB: above the 4 MB from which the data are split at line ends.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("large.csv");
    let rows = 250_000;
    std::fs::write(&path, large_csv(rows)).unwrap();
    let map = read_motor_map(&path).unwrap();
    assert_eq!(map.map.len(), rows);
    // Every point kept its file row (header on line 1), in file order.
    for k in [0, 1, 124_999, 125_000, 249_999] {
        assert_eq!(map.sources.get(k).unwrap().row, k + 2, "point {k}");
    }
    let last =
        map.map.points().iter().find(|p| (p.torque_nm - 500.25).abs() < 1e-9 && p.shaft_speed_radps > 60.0);
    assert!(last.is_some());

    // A bad cell late in the file is reported at its own line, as a serial read would.
    let mut text = large_csv(rows);
    let line = 231_234; // file line of data row 231 233
    let start = text.match_indices("\r\n").nth(line - 2).unwrap().0 + 2;
    let end = start + text[start..].find(',').unwrap();
    text.replace_range(start..end, "fast");
    std::fs::write(&path, text).unwrap();
    let message = read_motor_map(&path).unwrap_err().to_string();
    assert!(message.contains(&format!("row {line}, column 1 (speed_rpm)")), "{message}");
    assert!(message.contains("\"fast\" is not a number"), "{message}");
}

#[test]
fn csv_rows_are_numbered_by_file_line_for_lf_crlf_and_cr_line_ends_and_blank_lines() {
    let dir = tempfile::tempdir().unwrap();
    for (name, end) in [("lf.csv", "\n"), ("crlf.csv", "\r\n"), ("cr.csv", "\r")] {
        let path = dir.path().join(name);
        let text = ["speed_rpm,torque_nm,efficiency_pct", "1000,10,90", "", "2000,x,90", ""].join(end);
        std::fs::write(&path, text).unwrap();
        let message = read_motor_map(&path).unwrap_err().to_string();
        // Line 4: header, one point, a blank line, then the bad torque.
        assert!(message.contains("row 4, column 2 (torque_nm)"), "{name}: {message}");
        // The grid layout likewise: torques across line 1, a speed row, a blank line, a bad cell.
        let grid = dir.path().join(format!("grid_{name}"));
        let text = ["efficiency_pct,10,20", "1000,90,91", "", "2000,92,ninety", ""].join(end);
        std::fs::write(&grid, text).unwrap();
        let message = read_motor_map(&grid).unwrap_err().to_string();
        assert!(message.contains("row 4, column 3"), "grid {name}: {message}");
    }
}

/// A bare `efficiency` header (ADVISOR- and Motor-CAD-derived CSVs) is read by its values:
/// fractions or per cent with a note, the no-unit error when they could be either; the
/// no-load points' zeros do not decide it.
#[test]
fn a_bare_efficiency_header_is_read_by_its_values() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bare.csv");
    let rows = "0,10,0\n1000,10,0.59\n1000,20,0.80\n2000,10,0.72\n2000,20,0.96\n3000,20,0.90\n";
    std::fs::write(&p, format!("speed [rpm],torque [Nm],efficiency\n{rows}")).unwrap();
    let fraction = read_motor_map(&p).unwrap();
    assert_relative_eq!(fraction.map.points()[3].efficiency_frac, 0.96, max_relative = 1e-15);
    let note = fraction.notes.iter().find(|n| n.contains("has no unit")).expect("a note");
    assert!(note.contains("0.59–0.96 are read as fractions"), "{note}");
    let percent_rows = rows.replace(",0.", ",");
    std::fs::write(&p, format!("speed [rpm],torque [Nm],efficiency\n{percent_rows}")).unwrap();
    let percent = read_motor_map(&p).unwrap();
    assert_relative_eq!(percent.map.points()[3].efficiency_frac, 0.96, max_relative = 1e-15);
    assert!(percent.notes.iter().any(|n| n.contains("59–96 are read as per cent")), "{:?}", percent.notes);
    std::fs::write(&p, "speed [rpm],torque [Nm],efficiency\n1000,10,0.59\n2000,10,90\n").unwrap();
    let e = read_motor_map(&p).unwrap_err().to_string();
    assert!(
        e.contains("bare.csv")
            && e.contains("'efficiency' has no unit")
            && e.contains("--units efficiency=UNIT")
            && e.contains("neither all fractions"),
        "{e}"
    );
    // A unit given by --units or the header is taken as given.
    std::fs::write(&p, format!("speed [rpm],torque [Nm],efficiency [-]\n{rows}")).unwrap();
    assert!(read_motor_map(&p).unwrap().notes.iter().all(|n| !n.contains("has no unit")));
}

/// A map with mechanical power instead of torque is read with T = P/ω and a note, in both
/// quadrants (negative power: generating).
#[test]
fn a_power_column_stands_in_for_the_torque() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("power.csv");
    std::fs::write(
        &p,
        "speed [rpm],mechanical power [kW],efficiency [%]\n0,0,0\n1000,10,90\n3000,30,93\n3000,-30,92\n",
    )
    .unwrap();
    let m = read_motor_map(&p).unwrap();
    let w = |rpm: f64| rpm * std::f64::consts::PI / 30.0;
    let points = m.map.points();
    let motoring = points.iter().find(|q| (q.shaft_speed_radps - w(1000.0)).abs() < 1e-9).unwrap();
    assert_relative_eq!(motoring.torque_nm, 10_000.0 / w(1000.0), max_relative = 1e-15);
    let generating = points.iter().find(|q| q.torque_nm < 0.0).unwrap();
    assert_relative_eq!(generating.torque_nm, -30_000.0 / w(3000.0), max_relative = 1e-15);
    assert!(
        m.notes.iter().any(|n| n.contains("'mechanical power [kW]'") && n.contains("T = P/ω")),
        "{:?}",
        m.notes
    );
}

/// A cycle is read in the dialect a map is: Excel's `;` with decimal commas, a title line,
/// Windows-1252 text, tabs, CRLF, comments; its rows named by file line; a percentage is no
/// speed.
#[test]
fn a_cycle_is_read_in_any_dialect_as_a_map_is() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.csv");
    std::fs::write(&plain, "time_s,speed_kmh\n0,0\n1,3.6\n2,7.2\n").unwrap();
    let want = evld_io::read_cycle(&plain).unwrap();
    let italian = dir.path().join("italian.csv");
    std::fs::write(&italian, b"Ciclo di prova: velocit\xe0\ntime [s];speed [km/h]\n0;0\n1;3,6\n2;7,2\n")
        .unwrap();
    let got = evld_io::read_cycle(&italian).unwrap();
    assert_eq!(got.time_s(), want.time_s());
    assert_eq!(got.speed_mps(), want.speed_mps());
    let tabbed = dir.path().join("tabbed.csv");
    std::fs::write(&tabbed, "# logger export\ntime [s]\tspeed [km/h]\r\n0\t0\r\n1\t3,6\r\n2\tfast\r\n")
        .unwrap();
    let message = evld_io::read_cycle(&tabbed).unwrap_err().to_string();
    assert!(message.contains("row 5, column 2 (speed [km/h])"), "{message}");
    let percent = dir.path().join("percent.csv");
    std::fs::write(&percent, "time_s,speed_kmh\n0,0\n1,5%\n").unwrap();
    let message = evld_io::read_cycle(&percent).unwrap_err().to_string();
    assert!(message.contains("row 3") && message.contains("percentage"), "{message}");
}

/// A dyno table of speed, torque and electrical power (no efficiency) reads as the
/// efficiency map it implies, generating rows with P_elec signed or as a magnitude alike;
/// one whose electrical power is below the shaft's, motoring, is refused at its cell.
#[test]
fn electrical_power_reads_as_the_efficiency_it_implies() {
    let dir = tempfile::tempdir().unwrap();
    let loss = |t: f64, w: f64| 300.0 + 0.35 * t * t + 1.5 * w;
    let (mut by_power, mut by_efficiency, mut magnitudes) = (String::new(), String::new(), String::new());
    by_power.push_str("speed [krpm],torque [Nm],P_elec [kW]\n");
    magnitudes.push_str("speed [krpm],torque [Nm],P_elec [kW]\n");
    by_efficiency.push_str("speed [rpm],torque [Nm],efficiency [-]\n");
    for n in (1..=6).map(|i| 1000.0 * f64::from(i)) {
        for t in [-60.0, -30.0, 30.0, 60.0, 90.0] {
            let w = n * std::f64::consts::PI / 30.0;
            let p = t * w;
            // Signed: the motor takes P + loss motoring, gives back |P| − loss generating.
            let p_elec = p + loss(t, w);
            let eta = if t > 0.0 { p / p_elec } else { p_elec / p };
            let _ = writeln!(by_power, "{},{t},{}", n / 1000.0, p_elec / 1000.0);
            let _ = writeln!(magnitudes, "{},{t},{}", n / 1000.0, p_elec.abs() / 1000.0);
            let _ = writeln!(by_efficiency, "{n},{t},{eta}");
        }
    }
    let write = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let reference = read_motor_map(&write("eta.csv", &by_efficiency)).unwrap();
    for text in [&by_power, &magnitudes] {
        let read = read_motor_map(&write("p.csv", text)).unwrap();
        assert!(
            read.notes
                .iter()
                .any(|n| n.contains("the efficiency is the mechanical over the electrical power"))
        );
        assert_eq!(read.map.len(), reference.map.len());
        for (a, b) in read.map.points().iter().zip(reference.map.points()) {
            assert_relative_eq!(a.shaft_speed_radps, b.shaft_speed_radps, max_relative = 1e-12);
            assert_relative_eq!(a.efficiency_frac, b.efficiency_frac, max_relative = 1e-9);
        }
    }
    // A row at no load drawing 300 W while braking by a hair (−0.01 N·m), and a braking row
    // that draws 9 kW, more than the 7.9 kW it brakes (so the signed case): read, the first
    // left out at no load, the second as a loss above the power it brakes, never refused.
    let braking = format!("{by_power}2.5,-0.01,0.3\n2.5,-30,9\n");
    let read = read_motor_map(&write("braking.csv", &braking)).unwrap();
    assert_eq!(read.map.len(), reference.map.len(), "{:?}", read.left_out);
    assert_eq!((read.left_out.no_load, read.left_out.loss_above_power), (1, 1), "{:?}", read.left_out);
    // 1 W in for 3.1 kW out at 1000 rpm, 30 N·m.
    let swapped = format!("{by_power}1,30,0.001\n");
    let e = read_motor_map(&write("bad.csv", &swapped)).unwrap_err().to_string();
    assert!(e.contains("is below the mechanical power T·ω") && e.contains("column 3"), "{e}");
}
