//! The motor data engineers really have: one test per CSV dialect, encoding, header form,
//! workbook layout, grid corner, quadrant rule, duplicate rule and error location.

use approx::assert_relative_eq;
use evld_io::{
    Duplicates, MapLayout, MapReadOptions, MotorMapInput, read_envelope, read_motor_map, read_motor_map_with,
};
use rust_xlsxwriter::{Format, Workbook};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// The three points every dialect test writes: (rpm, N·m, %).
const POINTS: [(f64, f64, f64); 3] = [(1000.0, 10.5, 90.25), (2000.0, 20.0, 92.5), (3000.0, -15.0, 91.0)];

fn assert_points(m: &MotorMapInput) {
    let p = m.map.points();
    assert_eq!(p.len(), 3, "{p:?}");
    for (point, &(n, t, e)) in p.iter().zip(&POINTS) {
        assert_relative_eq!(point.shaft_speed_radps, n * PI / 30.0, max_relative = 1e-15);
        assert_relative_eq!(point.torque_nm, t, max_relative = 1e-15);
        assert_relative_eq!(point.efficiency_frac, e / 100.0, max_relative = 1e-15);
    }
}

fn body(delimiter: &str, decimal: &str, line_end: &str) -> String {
    POINTS
        .iter()
        .map(|(n, t, e)| format!("{n}{delimiter}{t}{delimiter}{e}{line_end}").replace('.', decimal))
        .collect()
}

#[test]
fn every_delimiter_decimal_mark_and_line_end_reads_the_same_points() {
    let d = tempfile::tempdir().unwrap();
    for (name, delimiter, decimal, line_end) in [
        ("comma.csv", ",", ".", "\n"),
        ("semicolon.csv", ";", ".", "\r\n"),
        ("semicolon_comma.csv", ";", ",", "\r\n"),
        ("tab.tsv", "\t", ".", "\n"),
        ("tab_comma.txt", "\t", ",", "\r"),
    ] {
        let header = ["speed [rpm]", "torque [Nm]", "efficiency [%]"].join(delimiter);
        let p = write(
            d.path(),
            name,
            format!("{header}{line_end}{}", body(delimiter, decimal, line_end)).as_bytes(),
        );
        let m = read_motor_map(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.layout, MapLayout::CsvLong);
        assert_points(&m);
        if decimal == "," {
            assert!(m.notes.iter().any(|n| n.contains("decimal comma")), "{name}: {:?}", m.notes);
        }
    }
}

#[test]
fn encodings_utf8_bom_utf16_and_windows_1252_are_read_and_said() {
    let d = tempfile::tempdir().unwrap();
    let text = format!("n [min⁻¹];M [N·m];η [%]\n{}", body(";", ",", "\n"));
    let mut bom = b"\xef\xbb\xbf".to_vec();
    bom.extend_from_slice(text.as_bytes());
    assert_points(&read_motor_map(&write(d.path(), "bom.csv", &bom)).unwrap());
    let mut utf16 = vec![0xff, 0xfe];
    for u in text.encode_utf16() {
        utf16.extend_from_slice(&u.to_le_bytes());
    }
    let m = read_motor_map(&write(d.path(), "utf16.csv", &utf16)).unwrap();
    assert_points(&m);
    assert!(m.notes.iter().any(|n| n.contains("UTF-16LE")), "{:?}", m.notes);
    // Windows-1252: '·' is 0xB7, '°' is 0xB0.
    let mut latin = b"speed [1/min];torque [N\xb7m];temp [\xb0C];efficiency [%]\n".to_vec();
    for (n, t, e) in POINTS {
        latin.extend_from_slice(format!("{n};{t};40;{e}\n").replace('.', ",").as_bytes());
    }
    let m = read_motor_map(&write(d.path(), "latin1.csv", &latin)).unwrap();
    assert_points(&m);
    assert!(m.notes.iter().any(|n| n.contains("Windows-1252")), "{:?}", m.notes);
}

#[test]
fn comments_titles_units_rows_and_percent_cells_are_read() {
    let d = tempfile::tempdir().unwrap();
    let text = "# Motor-CAD export\n# machine: test\nEfficiency map, 400 V\n\nSpeed,Shaft Torque,Eff\nrpm,N m,%\n1000,10.5,90.25%\n2000,20,92.5%\n3000,-15,91%\n";
    let m = read_motor_map(&write(d.path(), "titled.csv", text.as_bytes())).unwrap();
    assert_points(&m);
    assert!(m.notes.iter().any(|n| n.contains("units read from the row under the header")), "{:?}", m.notes);
    // Percent cells under a fraction header are fractions.
    let text = "speed_rpm,torque_nm,efficiency [-]\n1000,10.5,90.25%\n2000,20,0.925\n3000,-15,0.91\n";
    assert_points(&read_motor_map(&write(d.path(), "mixed.csv", text.as_bytes())).unwrap());
}

#[test]
fn a_wide_export_is_read_by_chosen_columns_and_refused_when_ambiguous() {
    let d = tempfile::tempdir().unwrap();
    let mut text = String::from(
        "t [s];SO_N_HM [1/min];n_soll [1/min];M_HMmess [Nm];M_soll [Nm];Eff_Motor_PA [%];U_DC [V]\n",
    );
    for (i, (n, t, e)) in POINTS.iter().enumerate() {
        text.push_str(&format!("{i};{n};{n};{t};{t};{e};400\n").replace('.', ","));
    }
    let p = write(d.path(), "dyno.csv", text.as_bytes());
    let options = MapReadOptions {
        columns: MapReadOptions::parse_columns(
            "speed=SO_N_HM [1/min],torque=M_HMmess [Nm],efficiency=Eff_Motor_PA [%]",
        )
        .unwrap(),
        ..MapReadOptions::default()
    };
    assert_points(&read_motor_map_with(&p, &options).unwrap());
    let text = "speed [rpm],motor speed [rpm],torque [Nm],efficiency [%]\n1000,1000,10,90\n";
    let e = read_motor_map(&write(d.path(), "two_speeds.csv", text.as_bytes())).unwrap_err().to_string();
    assert!(
        e.contains("2 columns could be the speed") && e.contains("--columns \"speed=speed [rpm]\""),
        "{e}"
    );
    let options = MapReadOptions {
        units: MapReadOptions::parse_units("speed=rpm").unwrap(),
        ..MapReadOptions::default()
    };
    let text = "speed,torque [Nm],efficiency [%]\n1000,10.5,90.25\n2000,20,92.5\n3000,-15,91\n";
    assert_points(&read_motor_map_with(&write(d.path(), "nounit.csv", text.as_bytes()), &options).unwrap());
}

#[test]
fn a_loss_map_without_efficiency_is_read_by_inverting_sem() {
    let d = tempfile::tempdir().unwrap();
    // Motoring: P = 1000 W, loss 100 W → η = 1000/1100; generating: |P| = 1000 W, loss 100 W → 0.9.
    let w = 100.0_f64;
    let text = format!("speed [rad/s],torque [Nm],loss [kW]\n{w},10,0.1\n{w},-10,0.1\n");
    let m = read_motor_map(&write(d.path(), "loss.csv", text.as_bytes())).unwrap();
    assert_relative_eq!(m.map.points()[0].efficiency_frac, 1000.0 / 1100.0, max_relative = 1e-15);
    assert_relative_eq!(m.map.points()[1].efficiency_frac, 0.9, max_relative = 1e-15);
}

#[test]
fn grids_declare_units_in_the_corner_and_leave_blanks_out() {
    let d = tempfile::tempdir().unwrap();
    // ADVISOR's form: rad/s down, lbf·ft across, fractions.
    let text = "efficiency [-] | speed [rad/s] \\ torque [lbf·ft],-10,0,10,20\n0,0.2,0.2,0.2,0.2\n100,0.85,0.2,0.86,\n200,0.88,0.2,0.9,0.91\n";
    let m = read_motor_map(&write(d.path(), "advisor.csv", text.as_bytes())).unwrap();
    assert_eq!(m.layout, MapLayout::CsvGrid);
    let lbf_ft = 0.453_592_37 * 9.806_65 * 0.3048;
    let last = m.map.points().last().unwrap();
    assert_relative_eq!(last.shaft_speed_radps, 200.0, max_relative = 1e-15);
    assert_relative_eq!(last.torque_nm, 20.0 * lbf_ft, max_relative = 1e-15);
    assert_eq!(m.left_out.blank_cells, 1);
    // A transposed grid: torques down, speeds [rpm] across, losses in W.
    let text = "loss [W] | torque [Nm] \\ speed [rpm],1000,2000\n10,150,200\n20,300,\n";
    let m = read_motor_map(&write(d.path(), "transposed.csv", text.as_bytes())).unwrap();
    let p = m.map.points()[1];
    assert_relative_eq!(p.shaft_speed_radps, 2000.0 * PI / 30.0, max_relative = 1e-15);
    assert_relative_eq!(p.torque_nm, 10.0);
    // A bad cell is located at its own row and column, named by its torque.
    let text = "efficiency [%],10,20,30,40,50,60\n1000,90,90,90,90,90,90\n2000,90,90,90,90,90,x\n";
    let e = read_motor_map(&write(d.path(), "bad_grid.csv", text.as_bytes())).unwrap_err().to_string();
    assert!(
        e.contains("bad_grid.csv, row 3, column 7 (torque 60 N·m): efficiency \"x\" is not a number"),
        "{e}"
    );
    let text = "efficiency [%],10,20\n1000,90,104.2\n";
    let e = read_motor_map(&write(d.path(), "high.csv", text.as_bytes())).unwrap_err().to_string();
    assert!(e.contains("row 2, column 3 (torque 20 N·m): efficiency 104.2 %"), "{e}");
}

#[test]
fn both_quadrant_exports_leave_no_load_points_out_and_generating_sheets_may_hold_magnitudes() {
    let d = tempfile::tempdir().unwrap();
    // Motor-CAD style: T = 0 with efficiency 0, and a tiny torque of 0.1 % of the peak.
    let text = "speed [rpm],torque [Nm],efficiency [%]\n1000,0,0\n1000,0.2,50\n1000,200,90\n1000,-200,89\n2000,0,100\n";
    let m = read_motor_map(&write(d.path(), "motorcad.csv", text.as_bytes())).unwrap();
    assert_eq!(m.map.len(), 2);
    assert_eq!(m.left_out.no_load, 3);
    assert!(m.notes.iter().any(|n| n.contains("left out 3 no-load points")), "{:?}", m.notes);
    // Efficiency above 100 % away from no load stays an error.
    let text = "speed [rpm],torque [Nm],efficiency [%]\n1000,0,0\n1000,100,101\n";
    let e = read_motor_map(&write(d.path(), "above.csv", text.as_bytes())).unwrap_err().to_string();
    assert!(e.contains("row 3, column 3") && e.contains("efficiency 101 %"), "{e}");
    // Thesis layout with a `map generating` sheet of positive torque magnitudes.
    let p = d.path().join("thesis.xlsx");
    let mut wb = Workbook::new();
    for (sheet, sign) in [("map", 1.0), ("map generating", 1.0)] {
        let s = wb.add_worksheet();
        s.set_name(sheet).unwrap();
        for (c, h) in ["speed [rpm]", "torque [Nm]", "efficiency [%]"].iter().enumerate() {
            s.write_string(0, c as u16, *h).unwrap();
        }
        for r in 1..=3_u32 {
            s.write_number(r, 0, 1000.0 * f64::from(r)).unwrap();
            s.write_number(r, 1, sign * 10.0).unwrap();
            s.write_number(r, 2, 90.0).unwrap();
        }
    }
    wb.save(&p).unwrap();
    let m = read_motor_map(&p).unwrap();
    assert_eq!(m.map.points().iter().filter(|p| p.torque_nm < 0.0).count(), 3);
    assert!(m.notes.iter().any(|n| n.contains("read as magnitudes of generating torque")), "{:?}", m.notes);
}

#[test]
fn workbooks_any_sheet_grid_layout_and_percent_formats() {
    let d = tempfile::tempdir().unwrap();
    // A long map on Sheet1 whose efficiencies are percent-formatted fractions.
    let p = d.path().join("sheet1.xlsx");
    let mut wb = Workbook::new();
    let percent = Format::new().set_num_format("0.00%");
    let s = wb.add_worksheet();
    for (c, h) in ["Speed [rpm]", "Torque [Nm]", "Efficiency [%]"].iter().enumerate() {
        s.write_string(0, c as u16, *h).unwrap();
    }
    for (r, (n, t, e)) in POINTS.iter().enumerate() {
        let r = r as u32 + 1;
        s.write_number(r, 0, *n).unwrap();
        s.write_number(r, 1, *t).unwrap();
        s.write_number_with_format(r, 2, e / 100.0, &percent).unwrap();
    }
    wb.save(&p).unwrap();
    let m = read_motor_map(&p).unwrap();
    assert_eq!(m.layout, MapLayout::WorkbookLong);
    assert_points(&m);
    // The same fractions without the format under a percent header: an error, not a fit.
    let mut wb = Workbook::new();
    let s = wb.add_worksheet();
    for (c, h) in ["Speed [rpm]", "Torque [Nm]", "Efficiency [%]"].iter().enumerate() {
        s.write_string(0, c as u16, *h).unwrap();
    }
    for (r, (n, t, e)) in POINTS.iter().enumerate() {
        let r = r as u32 + 1;
        s.write_number(r, 0, *n).unwrap();
        s.write_number(r, 1, *t).unwrap();
        s.write_number(r, 2, e / 100.0).unwrap();
    }
    wb.save(&p).unwrap();
    let e = read_motor_map(&p).unwrap_err().to_string();
    assert!(e.contains("look like fractions under a percent header"), "{e}");
    // A grid on a named sheet among others, chosen with --sheet.
    let p = d.path().join("grid.xlsx");
    let mut wb = Workbook::new();
    wb.add_worksheet().set_name("notes").unwrap().write_string(0, 0, "measured 2024").unwrap();
    let s = wb.add_worksheet();
    s.set_name("eta").unwrap();
    s.write_string(2, 1, "efficiency [%] | speed [rpm] \\ torque [Nm]").unwrap();
    for (c, t) in [10.0, 20.0].iter().enumerate() {
        s.write_number(2, c as u16 + 2, *t).unwrap();
    }
    for (r, n) in [1000.0, 2000.0].iter().enumerate() {
        s.write_number(r as u32 + 3, 1, *n).unwrap();
        s.write_number(r as u32 + 3, 2, 90.0).unwrap();
        s.write_string(r as u32 + 3, 3, if r == 0 { "91" } else { "oops" }).unwrap();
    }
    wb.save(&p).unwrap();
    let e = read_motor_map(&p).unwrap_err().to_string();
    assert!(
        e.contains("2 sheets and none is named 'map'") && e.contains("--sheet") && e.contains("notes, eta"),
        "{e}"
    );
    let options = MapReadOptions { sheet: Some("eta".into()), ..MapReadOptions::default() };
    let e = read_motor_map_with(&p, &options).unwrap_err().to_string();
    assert!(
        e.contains("sheet 'eta', row 5, column D (torque 20 N·m): efficiency \"oops\" is not a number"),
        "{e}"
    );
}

#[test]
fn duplicates_are_merged_refused_or_averaged() {
    let d = tempfile::tempdir().unwrap();
    let text = "speed_rpm,torque_nm,efficiency_pct\n2000,10,91\n1000,10,90\n2000,10,91\n1000,20,92\n";
    let m = read_motor_map(&write(d.path(), "repeat.csv", text.as_bytes())).unwrap();
    assert_eq!((m.map.len(), m.left_out.duplicates_merged), (3, 1));
    assert!(
        m.notes
            .iter()
            .any(|n| n
                .contains("merged 1 duplicate rows (exact repeats): 4 rows collapse to 3 distinct points")),
        "{:?}",
        m.notes
    );
    let text = "speed_rpm,torque_nm,efficiency_pct\n1000,10,90\n2000,10,91\n1000,10,92\n";
    let p = write(d.path(), "conflict.csv", text.as_bytes());
    let e = read_motor_map(&p).unwrap_err().to_string();
    assert!(
        e.contains("conflict.csv, row 4") && e.contains("as row 2") && e.contains("--duplicates mean"),
        "{e}"
    );
    let options = MapReadOptions { duplicates: Duplicates::Mean, ..MapReadOptions::default() };
    let m = read_motor_map_with(&p, &options).unwrap();
    assert_eq!((m.map.len(), m.left_out.duplicates_averaged), (2, 1));
    assert_relative_eq!(m.map.points()[0].efficiency_frac, 0.91, max_relative = 1e-15);
}

#[test]
fn envelope_errors_name_the_right_quantity_and_units_convert() {
    let d = tempfile::tempdir().unwrap();
    let p = write(d.path(), "neg.csv", b"speed [rpm];max torque [Nm]\n0;100\n1000;100\n2000;-1\n");
    let e = read_envelope(&p).unwrap_err().to_string();
    assert!(e.contains("row 4, column 2 (max torque [Nm]): max torque -1 N·m"), "{e}");
    let p = write(d.path(), "back.csv", b"speed_rpm,max_torque_nm\n0,100\n1000,90\n1000,80\n");
    let e = read_envelope(&p).unwrap_err().to_string();
    assert!(e.contains("row 4, column 1 (speed_rpm): speed 1000 rpm"), "{e}");
    let p = write(d.path(), "kn.csv", b"omega [rad/s],T max [kNm]\n0,0.1\n100,0.05\n");
    let envelope = read_envelope(&p).unwrap();
    assert_relative_eq!(envelope.peak_torque_nm(), 100.0);
}
