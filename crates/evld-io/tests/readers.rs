//! Reader round trips on the bundled files and on generated ones.

use approx::assert_relative_eq;
use evld_io::{MapLayout, read_envelope, read_motor_map};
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
    assert_eq!(first.column, "A (speed [rpm])");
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
    assert_eq!((fifth.row, fifth.column.as_str()), (3, "4"));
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
    wb.save(&p).unwrap();
    let e = read_motor_map(&p).unwrap_err().to_string();
    assert!(e.contains("no sheet named 'map'") && e.contains("other"), "{e}");

    std::fs::write(&p, b"\x89PNG\r\n\x1a\nnot a workbook").unwrap();
    let e = read_motor_map(&p).unwrap_err().to_string();
    assert!(e.contains("not a readable spreadsheet"), "{e}");
}
