//! The catalogue of bad inputs (README, "Bad input"): one test per class, each checking the
//! message names where the problem is and what rule it breaks.

use evld_io::{read_cycle, read_envelope, read_motor_map, read_vehicle};
use rust_xlsxwriter::{Format, Formula, Workbook};
use std::path::{Path, PathBuf};

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn map_workbook(dir: &Path, name: &str, edit: impl FnOnce(&mut rust_xlsxwriter::Worksheet)) -> PathBuf {
    let p = dir.join(name);
    let mut wb = Workbook::new();
    let s = wb.add_worksheet();
    s.set_name("map").unwrap();
    for (c, h) in ["speed [rpm]", "torque [Nm]", "efficiency [%]"].iter().enumerate() {
        s.write_string(0, c as u16, *h).unwrap();
    }
    for r in 1..=20_u32 {
        s.write_number(r, 0, f64::from(1 + (r - 1) / 5) * 1000.0).unwrap();
        s.write_number(r, 1, f64::from((r - 1) % 5 + 1) * 10.0).unwrap();
        s.write_number(r, 2, 80.0 + f64::from(r) / 2.0).unwrap();
    }
    edit(s);
    wb.save(&p).unwrap();
    p
}

fn message(result: Result<impl std::fmt::Debug, evld_io::IoError>) -> String {
    result.unwrap_err().to_string()
}

fn assert_has(msg: &str, needles: &[&str]) {
    for n in needles {
        assert!(msg.contains(n), "message lacks {n:?}: {msg}");
    }
}

#[test]
fn file_missing() {
    assert_has(
        &message(read_motor_map(Path::new("/no/such/map.csv"))),
        &["/no/such/map.csv: cannot read the file"],
    );
    assert_has(
        &message(read_motor_map(Path::new("/no/such/map.xlsx"))),
        &["/no/such/map.xlsx: cannot read the file"],
    );
}

#[test]
fn not_a_spreadsheet_png_renamed_and_truncated() {
    let d = tempfile::tempdir().unwrap();
    let png = write(d.path(), "image.xlsx", b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR");
    assert_has(&message(read_motor_map(&png)), &["image.xlsx", "not a readable spreadsheet"]);
    let good = map_workbook(d.path(), "good.xlsx", |_| {});
    let bytes = std::fs::read(&good).unwrap();
    let cut = write(d.path(), "cut.xlsx", &bytes[..bytes.len() / 2]);
    assert_has(&message(read_motor_map(&cut)), &["cut.xlsx", "not a readable spreadsheet"]);
    let binary = write(d.path(), "binary.csv", &[0xff, 0xfe, 0x00, 0x41, 0x00, 0x0a, 0xc3]);
    let msg = message(read_motor_map(&binary));
    assert!(msg.contains("binary.csv"), "{msg}");
}

#[test]
fn sheet_missing_and_empty_sheet() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("nosheet.xlsx");
    let mut wb = Workbook::new();
    wb.add_worksheet().set_name("Sheet1").unwrap();
    wb.add_worksheet().set_name("Sheet2").unwrap();
    wb.save(&p).unwrap();
    assert_has(
        &message(read_motor_map(&p)),
        &["2 sheets and none is named 'map'", "--sheet", "Sheet1, Sheet2"],
    );
    let p = d.path().join("empty.xlsx");
    let mut wb = Workbook::new();
    wb.add_worksheet().set_name("map").unwrap();
    wb.save(&p).unwrap();
    assert_has(&message(read_motor_map(&p)), &["sheet 'map' is empty"]);
    let empty_csv = write(d.path(), "empty.csv", b"");
    assert_has(&message(read_cycle(&empty_csv)), &["empty.csv", "empty"]);
}

#[test]
fn header_missing_or_unknown_unit() {
    let d = tempfile::tempdir().unwrap();
    let p = write(d.path(), "nohdr.csv", b"1000,10,90\n2000,10,91\n");
    assert_has(
        &message(read_motor_map(&p)),
        &["nohdr.csv", "no speed column", "the header has: 1000, 10, 90"],
    );
    let p = write(d.path(), "unit.csv", b"speed_rps,torque_nm,efficiency_pct\n10,10,90\n");
    assert_has(
        &message(read_motor_map(&p)),
        &["speed column 'speed_rps' is in 'rps', not a unit evld reads", "1/min"],
    );
    let p = write(d.path(), "cycle.csv", b"time_s,speed_furlongs\n0,0\n");
    assert_has(&message(read_cycle(&p)), &["no speed column: expected speed_kmh, speed_mps or speed_mph"]);
}

#[test]
fn text_blank_merged_and_formula_error_cells() {
    let d = tempfile::tempdir().unwrap();
    let p = map_workbook(d.path(), "text.xlsx", |s| {
        s.write_string(7, 1, "ten").unwrap();
    });
    assert_has(
        &message(read_motor_map(&p)),
        &["text.xlsx, sheet 'map', row 8, column B (torque [Nm])", "\"ten\" is not a number"],
    );
    let p = map_workbook(d.path(), "blank.xlsx", |s| {
        s.clear_cell(5, 2);
    });
    assert_has(&message(read_motor_map(&p)), &["sheet 'map', row 6, column C", "empty cell"]);
    let p = map_workbook(d.path(), "merged.xlsx", |s| {
        s.merge_range(9, 1, 10, 1, "20", &Format::new()).unwrap();
    });
    assert_has(&message(read_motor_map(&p)), &["sheet 'map', row 1", "merged"]);
    let p = map_workbook(d.path(), "formula.xlsx", |s| {
        s.write_formula(3, 2, Formula::new("=1/0").set_result("#DIV/0!")).unwrap();
    });
    assert_has(&message(read_motor_map(&p)), &["sheet 'map', row 4, column C", "#DIV/0!"]);
}

#[test]
fn nan_inf_negative_speed_out_of_range_efficiency() {
    let d = tempfile::tempdir().unwrap();
    let cases: [(&str, &[u8], &[&str]); 6] = [
        (
            "nan.csv",
            b"speed_rpm,torque_nm,efficiency_pct\n1000,NaN,90\n",
            &["row 2, column 2 (torque_nm)", "not a finite number"],
        ),
        (
            "inf.csv",
            b"speed_rpm,torque_nm,efficiency_pct\n1000,10,inf\n",
            &["row 2, column 3", "not a finite number"],
        ),
        (
            "neg.csv",
            b"speed_rpm,torque_nm,efficiency_pct\n-1000,10,90\n",
            &["row 2, column 1 (speed_rpm)", "negative"],
        ),
        (
            "zero.csv",
            b"speed_rpm,torque_nm,efficiency_pct\n1000,10,0\n",
            &["row 2, column 3", "strictly between 0 % and 100 %"],
        ),
        ("hundred.csv", b"speed_rpm,torque_nm,efficiency_pct\n1000,10,100\n", &["row 2, column 3", "100 %"]),
        (
            "frac.csv",
            b"speed_rpm,torque_nm,efficiency [-]\n1000,10,93\n",
            &["row 2, column 3", "above 1 but the header declares a fraction"],
        ),
    ];
    for (name, text, needles) in cases {
        let p = write(d.path(), name, text);
        assert_has(&message(read_motor_map(&p)), needles);
    }
}

#[test]
fn duplicated_points_conflict() {
    let d = tempfile::tempdir().unwrap();
    let p = write(
        d.path(),
        "dup.csv",
        b"speed_rpm,torque_nm,efficiency_pct\n1000,10,90\n2000,10,91\n1000,10,92\n",
    );
    assert_has(
        &message(read_motor_map(&p)),
        &["dup.csv, row 4", "duplicated point", "as row 2", "92.0000 % against 90.0000 %"],
    );
    // An exact repeat is a repeated measurement, not a conflict.
    let p = write(d.path(), "rep.csv", b"speed_rpm,torque_nm,efficiency_pct\n1000,10,90\n1000,10,90\n");
    assert!(read_motor_map(&p).is_ok());
}

#[test]
fn suspicious_but_legal_input_warns() {
    let d = tempfile::tempdir().unwrap();
    let p =
        write(d.path(), "fractions.csv", b"speed_rpm,torque_nm,efficiency_pct\n1000,10,0.9\n8000,10,0.91\n");
    assert_has(
        &message(read_motor_map(&p)),
        &["fractions.csv", "look like fractions under a percent header", "largest 0.91"],
    );
    let p = write(d.path(), "radps.csv", b"speed_rpm,torque_nm,efficiency_pct\n100,10,90\n1200,10,91\n");
    let m = read_motor_map(&p).unwrap();
    assert!(m.warnings.iter().any(|w| w.contains("are these rad/s?")), "{:?}", m.warnings);
}

#[test]
fn cycle_time_not_increasing() {
    let d = tempfile::tempdir().unwrap();
    let p = write(d.path(), "c.csv", b"time_s,speed_kmh\n0,0\n1,2\n1,3\n");
    assert_has(
        &message(read_cycle(&p)),
        &["c.csv, row 4, column 1 (time_s)", "strictly greater than the previous"],
    );
}

#[test]
fn envelope_with_a_repeated_speed_or_without_a_corner() {
    let d = tempfile::tempdir().unwrap();
    let p = write(d.path(), "again.csv", b"speed_rpm,max_torque_nm\n0,80\n1000,80\n1000,85\n");
    assert_has(
        &message(read_envelope(&p)),
        &["again.csv, row 4, column 1 (speed_rpm): speed 1000 rpm", "strictly greater"],
    );
    let p = write(d.path(), "zero.csv", b"speed_rpm,max_torque_nm\n0,0\n1000,0\n");
    assert_has(&message(read_envelope(&p)), &["base speed is undefined"]);
    // Real shapes are valid: rising at low speed, wobbling, starting above 0 rpm.
    let p = write(
        d.path(),
        "real.csv",
        b"speed_rpm,max_torque_nm\n500,340\n750,403\n1000,322.5\n1500,322.97\n3000,150\n",
    );
    let envelope = read_envelope(&p).unwrap();
    assert!((envelope.peak_torque_nm() - 403.0).abs() < 1e-12);
    assert!(
        envelope.held_below_radps().is_some_and(|w| (w - 500.0 * std::f64::consts::PI / 30.0).abs() < 1e-12)
    );
    assert!((envelope.torque_at(10.0, evld_sim::Interpolation::Linear) - 340.0).abs() < 1e-12);
}

#[test]
fn vehicle_unknown_keys_ranges_and_types() {
    let d = tempfile::tempdir().unwrap();
    let bundled = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/vehicles/thesis_city_car.toml"),
    )
    .unwrap();
    let cases: [(&str, String, &[&str]); 4] = [
        (
            "typo.toml",
            bundled.replace("frontal_area_m2", "frontal_aera_m2"),
            &["typo.toml", "frontal_aera_m2"],
        ),
        (
            "eta.toml",
            bundled.replace("efficiency_pct = 98.0", "efficiency_pct = 0.0"),
            &["transmission_efficiency", "(0, 1]"],
        ),
        ("type.toml", bundled.replace("count = 4", "count = \"four\""), &["type.toml", "invalid type"]),
        ("missing.toml", bundled.replace("[wheels]", "[wheelz]"), &["missing.toml"]),
    ];
    for (name, text, needles) in cases {
        let p = write(d.path(), name, text.as_bytes());
        assert_has(&message(read_vehicle(&p)), needles);
    }
}

/// A workbook-shaped zip whose sheet is 64 MiB of zeros compressed to a few kilobytes, and
/// an OLE (encrypted-workbook) container: refused with a message, quickly, without panicking.
#[test]
fn zip_bomb_and_encrypted_container_are_refused() {
    use std::io::Write;
    let d = tempfile::tempdir().unwrap();
    let good = map_workbook(d.path(), "good.xlsx", |_| {});
    // Re-pack the good workbook with its sheet replaced by a bomb.
    let mut archive = zip_entries(&good);
    let zeros = vec![0_u8; 64 << 20];
    for (name, bytes) in &mut archive {
        if name.starts_with("xl/worksheets/") {
            bytes.clone_from(&zeros);
        }
    }
    let bomb = d.path().join("bomb.xlsx");
    write_zip(&bomb, &archive);
    assert!(std::fs::metadata(&bomb).unwrap().len() < 1 << 20, "the bomb should be small on disk");
    let start = std::time::Instant::now();
    let msg = message(read_motor_map(&bomb));
    assert!(msg.contains("bomb.xlsx"), "{msg}");
    assert!(start.elapsed().as_secs() < 30);
    // An OLE compound file, as an encrypted .xlsx is, with nothing readable inside.
    let mut ole = vec![0xD0, 0xCF, 0x11, 0xE0, 0xA1, 0xB1, 0x1A, 0xE1];
    ole.extend(std::iter::repeat_n(0_u8, 4096));
    let p = d.path().join("locked.xlsx");
    std::fs::File::create(&p).unwrap().write_all(&ole).unwrap();
    assert_has(&message(read_motor_map(&p)), &["locked.xlsx", "not a readable spreadsheet"]);
}

/// A workbook whose zip directory understates its sheet's size (so that the declared sizes
/// pass the bomb check) is stopped by the zip reader at the declared size, and said so.
#[test]
fn a_workbook_that_understates_its_sheets_size_is_refused_in_words() {
    let d = tempfile::tempdir().unwrap();
    let good = map_workbook(d.path(), "good.xlsx", |_| {});
    let forged = d.path().join("forged.xlsx");
    write_zip(&forged, &zip_entries(&good));
    let mut bytes = std::fs::read(&forged).unwrap();
    // The uncompressed size of every worksheet entry, in its local header (signature
    // PK\3\4, size at +22, name length at +26, name at +30) and its central directory
    // record (PK\1\2, size at +24, name length at +28, name at +46), set to 100 bytes.
    let mut patched = 0;
    for (signature, size_at, name_length_at, name_at) in
        [(b"PK\x03\x04", 22, 26, 30), (b"PK\x01\x02", 24, 28, 46)]
    {
        let starts: Vec<usize> =
            bytes.windows(4).enumerate().filter(|(_, w)| w == signature).map(|(i, _)| i).collect();
        for start in starts {
            let length = usize::from(u16::from_le_bytes([
                bytes[start + name_length_at],
                bytes[start + name_length_at + 1],
            ]));
            let name = &bytes[start + name_at..start + name_at + length];
            if name.starts_with(b"xl/worksheets/") {
                bytes[start + size_at..start + size_at + 4].copy_from_slice(&100_u32.to_le_bytes());
                patched += 1;
            }
        }
    }
    assert_eq!(patched, 2, "one worksheet, in its local header and in the central directory");
    std::fs::write(&forged, &bytes).unwrap();
    let msg = message(read_motor_map(&forged));
    assert_has(
        &msg,
        &["forged.xlsx", "inflates beyond the size", "zip directory declares", "forged or damaged"],
    );
}

/// A number that is finite as written but overflows in SI (1e308 rpm is 1e308·π/30 rad/s) is
/// refused at its cell, in scientific notation, for maps of every layout and envelopes.
#[test]
fn numbers_that_overflow_in_si_are_refused_at_their_cell() {
    let d = tempfile::tempdir().unwrap();
    let rows = "3000,10,90\n4000,10,91\n5000,20,92\n";
    let cases: [(&str, String, &[&str]); 4] = [
        (
            "speed.csv",
            format!("speed_rpm,torque_nm,efficiency_pct\n1e308,10,90\n{rows}"),
            &["speed.csv, row 2, column 1 (speed_rpm)", "speed 1e308 rpm is out of range", "overflows"],
        ),
        (
            "torque.csv",
            format!("speed_rpm,torque_lbfft,efficiency_pct\n2000,1.7e308,90\n{rows}"),
            &["torque.csv, row 2, column 2 (torque_lbfft)", "torque 1.7e308 lbf·ft is out of range"],
        ),
        (
            "power.csv",
            format!("speed_rpm,power_kw,efficiency_pct\n2000,1.7e306,90\n{rows}"),
            &[
                "power.csv, row 2, column 2 (power_kw)",
                "power 1.7e306 kW at speed 2000 rpm",
                "T = P/ω overflows",
            ],
        ),
        (
            "grid.csv",
            "efficiency [%] | torque [Nm] \\ speed [rpm],1000,1e308\n10,90,91\n20,91,92\n".to_owned(),
            &["grid.csv, row 1, column 3 (speed 1e308 rpm)", "speed 1e308 rpm is out of range"],
        ),
    ];
    for (name, text, needles) in cases {
        let p = write(d.path(), name, text.as_bytes());
        assert_has(&message(read_motor_map(&p)), needles);
    }
    let p = write(d.path(), "envelope.csv", b"speed [rpm],max torque [Nm]\n0,100\n3000,100\n1e308,50\n");
    assert_has(
        &message(read_envelope(&p)),
        &["envelope.csv, row 4, column 1 (speed [rpm])", "speed 1e308 rpm is out of range", "overflows"],
    );
}

/// Digits grouped in thousands are refused with the fix, in every dialect; in a decimal-comma
/// file `1.000` is German Excel's one thousand, which a plain parse would take for 1.
#[test]
fn numbers_grouped_in_thousands_are_refused_with_the_fix() {
    let d = tempfile::tempdir().unwrap();
    let rows = |sep: &str, decimal: &str| -> String {
        let mut text = String::new();
        for (n, t) in [("3", "20"), ("4", "20"), ("5", "30")] {
            text += &[n, "000", sep, t, sep, "92", decimal, "5\n"].concat();
        }
        text
    };
    let cases = [
        (
            "german.csv",
            format!("speed [rpm];torque [Nm];efficiency [%]\n1.000;10,5;90,1\n{}", rows(";", ",")),
        ),
        (
            "english.csv",
            format!("speed [rpm],torque [Nm],efficiency [%]\n\"1,000\",10,90\n{}", rows(",", ".")),
        ),
        (
            "french.csv",
            format!("speed [rpm]\ttorque [Nm]\tefficiency [%]\n1 000\t10\t90\n{}", rows("\t", ",")),
        ),
    ];
    for (name, text) in cases {
        let p = write(d.path(), name, text.as_bytes());
        let msg = message(read_motor_map(&p));
        assert_has(
            &msg,
            &[
                name,
                "row 2, column 1 (speed [rpm])",
                "grouped in thousands",
                "write numbers without separators",
            ],
        );
    }
}

fn zip_entries(path: &Path) -> Vec<(String, Vec<u8>)> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(path).unwrap()).unwrap();
    (0..z.len())
        .map(|i| {
            let mut f = z.by_index(i).unwrap();
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut f, &mut bytes).unwrap();
            (f.name().unwrap().to_string(), bytes)
        })
        .collect()
}

fn write_zip(path: &Path, entries: &[(String, Vec<u8>)]) {
    use std::io::Write;
    let mut z = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    let options =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for (name, bytes) in entries {
        z.start_file(name.as_str(), options).unwrap();
        z.write_all(bytes).unwrap();
    }
    z.finish().unwrap();
}

/// A map given as the envelope, or an envelope as the map, is named for what it looks like.
#[test]
fn a_map_passed_as_the_envelope_and_the_reverse_say_what_they_look_like() {
    let dir = tempfile::tempdir().unwrap();
    let map = write(
        dir.path(),
        "map.csv",
        b"speed [rpm],torque [Nm],efficiency [%]\n500,10,80\n500,20,85\n1000,10,88\n",
    );
    let msg = message(read_envelope(&map));
    assert_has(&msg, &["map.csv", "looks like a motor map", "'efficiency [%]'", "MAP argument"]);
    let envelope = write(dir.path(), "env.csv", b"speed [rpm],max torque [Nm]\n0,100\n3000,100\n6000,50\n");
    let msg = message(read_motor_map(&envelope));
    assert_has(&msg, &["env.csv", "looks like a torque envelope", "'max torque [Nm]'", "--envelope"]);
    // A grid map, by its corner cell (the short corner form by its efficiency header).
    for (name, text, why) in [
        (
            "grid.csv",
            &b"efficiency [%] | speed [rpm] \\ torque [Nm],10,20,40\n1000,80,85,88\n2000,82,88,90\n"[..],
            "in grid layout, not an envelope: its first cell",
        ),
        ("short.csv", &b"efficiency [%],10,20,40\n1000,80,85,88\n2000,82,88,90\n"[..], "efficiency column"),
    ] {
        let grid = write(dir.path(), name, text);
        let msg = message(read_envelope(&grid));
        assert_has(&msg, &[name, "looks like a motor map", why, "MAP argument"]);
    }
}

/// `--envelope-sheet` picks the envelope's sheet of a workbook; a missing one lists the sheets,
/// and a text file has none to pick.
#[test]
fn the_envelope_sheet_is_chosen_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("motor.xlsx");
    let mut wb = Workbook::new();
    let map = wb.add_worksheet();
    map.set_name("Eff map 400V").unwrap();
    map.write_string(0, 0, "speed [rpm]").unwrap();
    let tmax = wb.add_worksheet();
    tmax.set_name("Tmax").unwrap();
    for (c, h) in ["speed [rpm]", "max torque [Nm]"].iter().enumerate() {
        tmax.write_string(0, c as u16, *h).unwrap();
    }
    for (r, (n, t)) in [(0.0, 200.0), (3000.0, 200.0), (6000.0, 100.0)].iter().enumerate() {
        tmax.write_number(r as u32 + 1, 0, *n).unwrap();
        tmax.write_number(r as u32 + 1, 1, *t).unwrap();
    }
    wb.save(&p).unwrap();
    let sheet = |name: &str| evld_io::MapReadOptions { sheet: Some(name.to_owned()), ..Default::default() };
    let envelope = evld_io::read_envelope_with(&p, &sheet("tmax")).unwrap();
    assert_eq!(envelope.max_torque_nm(), &[200.0, 200.0, 100.0]);
    let msg = message(evld_io::read_envelope_with(&p, &sheet("T_max")));
    assert_has(&msg, &["motor.xlsx", "T_max", "Eff map 400V", "Tmax"]);
    let msg = message(read_envelope(&p));
    assert_has(&msg, &["mechanical behaviour", "Tmax"]);
    let csv = write(dir.path(), "env.csv", b"speed [rpm],max torque [Nm]\n0,100\n3000,100\n");
    let msg = message(evld_io::read_envelope_with(&csv, &sheet("Tmax")));
    assert_has(&msg, &["env.csv", "'Tmax'", "not a workbook"]);
}

/// A workbook whose sheet inflates a hundredfold to over 50 MB (one row repeated) is refused
/// from its declared sizes before anything is decompressed, naming the part and the factor.
#[test]
fn a_zip_bomb_workbook_is_refused_before_it_is_read() {
    use std::io::Write as _;
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bomb.xlsx");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&p).unwrap());
    let options =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("[Content_Types].xml", options).unwrap();
    zip.write_all(b"<Types/>").unwrap();
    zip.start_file("xl/worksheets/sheet1.xml", options).unwrap();
    let row = "<row><c><v>1000</v></c><c><v>10</v></c><c><v>90</v></c></row>".repeat(1000);
    for _ in 0..1000 {
        zip.write_all(row.as_bytes()).unwrap();
    }
    zip.finish().unwrap();
    let msg = message(read_motor_map(&p));
    assert_has(&msg, &["bomb.xlsx", "xl/worksheets/sheet1.xml", "-fold", "zip bomb"]);
    // A sheet of one enormous cell (60 MB of one letter) the same way.
    let p = dir.path().join("cell.xlsx");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&p).unwrap());
    zip.start_file("[Content_Types].xml", options).unwrap();
    zip.write_all(b"<Types/>").unwrap();
    zip.start_file("xl/worksheets/sheet1.xml", options).unwrap();
    zip.write_all(b"<sheetData><row><c t=\"inlineStr\"><is><t>").unwrap();
    let letters = vec![b'A'; 1_000_000];
    for _ in 0..60 {
        zip.write_all(&letters).unwrap();
    }
    zip.write_all(b"</t></is></c></row></sheetData>").unwrap();
    zip.finish().unwrap();
    let msg = message(read_motor_map(&p));
    assert_has(&msg, &["cell.xlsx", "xl/worksheets/sheet1.xml", "-fold", "zip bomb"]);
}

/// Cycles, maps and envelopes are split into fields by one reader with one rule: `#` comment
/// lines (indented or not) and blank lines are skipped, quotes may hold the delimiter, and a
/// bad cell is named at its file line in every kind of file.
#[test]
fn every_text_input_follows_one_csv_rule() {
    let d = tempfile::tempdir().unwrap();
    let cycle = write(
        d.path(),
        "cycle.csv",
        b"# exported by a logger\ntime_s,speed_kmh\n  # a note\n0,0\n\n1,\"3.6\"\n2,x\n",
    );
    assert_has(
        &message(read_cycle(&cycle)),
        &["cycle.csv, row 7, column 2 (speed_kmh)", "\"x\" is not a number"],
    );
    let fixed = write(
        d.path(),
        "good.csv",
        b"# exported by a logger\ntime_s,speed_kmh\n  # a note\n0,0\n\n1,\"3.6\"\n",
    );
    let c = read_cycle(&fixed).unwrap();
    assert_eq!(c.time_s(), [0.0, 1.0]);
    assert!((c.speed_mps()[1] - 1.0).abs() < 1e-12);
    let map = write(
        d.path(),
        "map.csv",
        b"speed_rpm,torque_nm,efficiency_pct\n  # a note\n1000,10,90\n\n\"2000\",10,91\n3000,x,92\n",
    );
    assert_has(&message(read_motor_map(&map)), &["map.csv, row 6, column 2 (torque_nm)"]);
    let envelope =
        write(d.path(), "env.csv", b"speed_rpm,max_torque_nm\n# corner\n0,80\n  # a note\n1000,80\n2000,y\n");
    assert_has(&message(read_envelope(&envelope)), &["env.csv, row 6, column 2 (max_torque_nm)"]);
}

/// Hostile text: a quote left open near the header or deep in the data, a header of 200 000
/// columns, a first data row of ones (not a units row, although `1` names a fraction's unit).
#[test]
fn open_quotes_huge_headers_and_rows_of_ones_are_said_plainly() {
    use std::fmt::Write as _;
    let d = tempfile::tempdir().unwrap();
    let near = write(
        d.path(),
        "near.csv",
        b"speed_rpm,torque_nm,efficiency_pct\n1000,10,90\n2000,\"10,91\n3000,10,92\n",
    );
    assert_has(&message(read_motor_map(&near)), &["near.csv: line 3 opens a quote (\") it does not close"]);
    let mut deep = String::from("speed_rpm,torque_nm,efficiency_pct\n");
    for i in 0..100 {
        let _ = writeln!(deep, "{},10,90", 1000 + i);
    }
    deep.push_str("2000,\"10,91\n");
    for i in 0..1000 {
        let _ = writeln!(deep, "{},10,90", 3000 + i);
    }
    let deep = write(d.path(), "deep.csv", deep.as_bytes());
    let m = message(read_motor_map(&deep));
    assert_has(
        &m,
        &["deep.csv, row 102, column 2 (torque_nm)", "\"10,91…\" runs over line ends", "is not closed"],
    );
    assert!(m.len() < 400, "{} characters: {m}", m.len());
    let names: Vec<String> = (0..5_000).map(|i| format!("c{i}")).collect();
    let ones = vec!["1"; 5_000].join(",");
    let wide = write(d.path(), "wide.csv", format!("{}\n{ones}\n{ones}\n", names.join(",")).as_bytes());
    let m = message(read_motor_map(&wide));
    assert_has(&m, &["no speed column", "c0, c1, c2", "… (5000 columns in all)"]);
    assert!(!m.contains("c0 [1]") && m.len() < 600, "{m}");
    // Wider than a sheet: refused at the line, before any header is read.
    let names: Vec<String> = (0..200_000).map(|i| format!("c{i}")).collect();
    let ones = vec!["1"; 200_000].join(",");
    let wider = write(d.path(), "wider.csv", format!("{}\n{ones}\n{ones}\n", names.join(",")).as_bytes());
    let m = message(read_motor_map(&wider));
    assert_has(&m, &["wider.csv: line 1 has 200000 fields, more than the 16384 columns evld reads"]);
    assert!(m.len() < 600, "{m}");
}
