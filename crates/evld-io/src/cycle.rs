//! Driving-cycle readers: CSV `time_s,speed_kmh` (or `speed_mps`, `speed_mph`), with an
//! optional grade (`grade_pct`, or FASTSim's rise-over-run `grade`, `cycGrade`), and workbooks.

use crate::error::IoError;
use crate::table::{Columns, Header, SheetChoice, read_columns};
use crate::units::{kmh_to_mps, mph_to_mps};
use evld_sim::{DriveCycle, MAX_CYCLE_SAMPLES, SimError};
use std::path::Path;

#[derive(Clone, Copy)]
enum SpeedUnit {
    Kmh,
    Mps,
    Mph,
}

/// The time column's names (normalised, [`crate::normalize_header`]): evld's, FASTSim's
/// (`time_seconds`, `cycSecs`) and EPA's (`Test Time, secs`).
const TIME_NAMES: [&str; 7] =
    ["time_s", "t_s", "time_seconds", "time_sec", "time_secs", "cycsecs", "test_time_secs"];

/// The speed columns' names by unit: evld's, FASTSim's (`speed_meters_per_second`,
/// `cycMps`) and EPA's (`Target Speed, mph`).
const SPEED_NAMES: [(&str, SpeedUnit); 10] = [
    ("speed_kmh", SpeedUnit::Kmh),
    ("v_kmh", SpeedUnit::Kmh),
    ("speed_mps", SpeedUnit::Mps),
    ("v_mps", SpeedUnit::Mps),
    ("speed_meters_per_second", SpeedUnit::Mps),
    ("cycmps", SpeedUnit::Mps),
    ("speed_mph", SpeedUnit::Mph),
    ("v_mph", SpeedUnit::Mph),
    ("target_speed_mph", SpeedUnit::Mph),
    ("speed_miles_per_hour", SpeedUnit::Mph),
];

/// The grade columns' names and their unit: a percent, or rise over run (FASTSim's `grade`,
/// `cycGrade`).
const GRADE_NAMES: [(&str, GradeUnit); 7] = [
    ("grade_pct", GradeUnit::Percent),
    ("grade_percent", GradeUnit::Percent),
    ("road_grade_pct", GradeUnit::Percent),
    ("grade", GradeUnit::RiseOverRun),
    ("grade_frac", GradeUnit::RiseOverRun),
    ("road_grade", GradeUnit::RiseOverRun),
    ("cycgrade", GradeUnit::RiseOverRun),
];

#[derive(Clone, Copy, PartialEq, Eq)]
enum GradeUnit {
    Percent,
    RiseOverRun,
}

/// The columns a cycle is read from: the time, every speed column (several are compared once
/// read) with their units, and the grade when there is one (last).
struct CycleColumns {
    indices: Vec<usize>,
    speed_units: Vec<SpeedUnit>,
    grade: Option<GradeUnit>,
}

/// The time column, every speed column and the grade column of a header.
fn choose(header: &Header) -> Result<CycleColumns, String> {
    let time = header.find(&TIME_NAMES).ok_or_else(|| {
        if header.find(&["time", "t"]).is_some() {
            "the time column has no unit: name it time_s (seconds)".to_owned()
        } else {
            "no time column: expected time_s (or FASTSim's time_seconds, cycSecs)".to_owned()
        }
    })?;
    let names: Vec<&'static str> = SPEED_NAMES.iter().map(|(n, _)| *n).collect();
    let speeds: Vec<usize> =
        (0..header.normalized.len()).filter(|&i| names.contains(&header.normalized[i].as_str())).collect();
    if speeds.is_empty() {
        return Err(if header.find(&["speed", "v", "velocity"]).is_some() {
            "the speed column has no unit: name it speed_kmh, speed_mps or speed_mph".to_owned()
        } else {
            "no speed column: expected speed_kmh, speed_mps or speed_mph (or FASTSim's speed_meters_per_second, cycMps)".to_owned()
        });
    }
    let unit = |i: usize| {
        SPEED_NAMES.iter().find(|(n, _)| *n == header.normalized[i]).map_or(SpeedUnit::Kmh, |(_, u)| *u)
    };
    let speed_units = speeds.iter().map(|&i| unit(i)).collect();
    let grades: Vec<(usize, GradeUnit)> = (0..header.normalized.len())
        .filter_map(|i| GRADE_NAMES.iter().find(|(n, _)| *n == header.normalized[i]).map(|(_, u)| (i, *u)))
        .collect();
    if grades.len() > 1 {
        let named: Vec<String> = grades.iter().map(|(i, _)| format!("'{}'", header.written[*i])).collect();
        return Err(format!("{} grade columns ({}): keep one", grades.len(), named.join(", ")));
    }
    let mut indices: Vec<usize> = std::iter::once(time.0).chain(speeds).collect();
    let grade = grades.first().map(|&(i, u)| {
        indices.push(i);
        u
    });
    Ok(CycleColumns { indices, speed_units, grade })
}

/// Read a driving cycle. The speed unit comes from the header; values convert to m/s here,
/// and a grade column to rise over run.
///
/// Errors name the file, sheet, row and column of the first bad value.
pub fn read_cycle(path: &Path) -> Result<DriveCycle, IoError> {
    read_cycle_noted(path).map(|(cycle, _)| cycle)
}

/// [`read_cycle`], and a note naming the columns it does not use (an elevation, a road
/// type), when there are any.
///
/// # Errors
/// As [`read_cycle`].
pub fn read_cycle_noted(path: &Path) -> Result<(DriveCycle, Option<String>), IoError> {
    cycle_from(path, |chooser| {
        read_columns(path, SheetChoice::FirstMatching, chooser, MAX_CYCLE_SAMPLES, "cycle samples")
    })
}

/// A cycle from a CSV text already in memory (a bundled cycle compiled into the program);
/// `path` names it in messages and gives the cycle its name.
///
/// # Errors
/// As [`read_cycle`].
pub fn parse_cycle_csv(bytes: &[u8], path: &Path) -> Result<(DriveCycle, Option<String>), IoError> {
    cycle_from(path, |chooser| {
        crate::table::csv_columns(path, bytes, chooser, MAX_CYCLE_SAMPLES, "cycle samples")
    })
}

/// The cycle of the columns `read` gives for the cycle's column chooser.
fn cycle_from(
    path: &Path,
    read: impl FnOnce(crate::table::Chooser<'_>) -> Result<crate::table::Columns, IoError>,
) -> Result<(DriveCycle, Option<String>), IoError> {
    let chosen = std::cell::RefCell::new(None);
    let chooser = |h: &Header| {
        choose(h).map(|c| {
            let indices = c.indices.clone();
            *chosen.borrow_mut() = Some(c);
            indices
        })
    };
    let columns = read(&chooser)?;
    let convert = |unit: SpeedUnit| -> fn(f64) -> f64 {
        match unit {
            SpeedUnit::Kmh => kmh_to_mps,
            SpeedUnit::Mps => |v| v,
            SpeedUnit::Mph => mph_to_mps,
        }
    };
    let Some(chosen) = chosen.into_inner() else {
        return Err(IoError::Model {
            path: path.to_path_buf(),
            source: SimError::BadLength {
                series: "driving cycle",
                count: 0,
                rule: "no columns were read".to_owned(),
            },
        });
    };
    let units = chosen.speed_units;
    let speed_count = units.len();
    let speeds: Vec<Vec<f64>> = columns.values[1..=speed_count]
        .iter()
        .zip(&units)
        .map(|(v, &u)| v.iter().map(|&x| convert(u)(x)).collect())
        .collect();
    // Two speed columns (trace.csv writes m/s and km/h) are one when they agree to the
    // precision of a printed km/h (0.01 km/h); else which one is meant cannot be told.
    for (c, other) in speeds.iter().enumerate().skip(1) {
        if let Some(r) =
            (0..other.len()).find(|&r| (other[r] - speeds[0][r]).abs() > crate::units::kmh_to_mps(0.01))
        {
            return Err(columns.bad(
                r,
                c + 1,
                format!(
                    "the speed columns '{}' and '{}' disagree here ({} and {} m/s): keep one",
                    columns.header.written[columns.indices[1]],
                    columns.header.written[columns.indices[c + 1]],
                    speeds[0][r],
                    other[r]
                ),
            ));
        }
    }
    let time = columns.values[0].clone();
    let speed = speeds.into_iter().next().unwrap_or_default();
    let grade_frac = chosen.grade.map(|unit| {
        let per_unit = if unit == GradeUnit::Percent { 0.01 } else { 1.0 };
        columns.values[speed_count + 1].iter().map(|g| g * per_unit).collect::<Vec<f64>>()
    });
    let name = path.file_stem().map_or_else(|| "cycle".to_owned(), |s| s.to_string_lossy().into_owned());
    let unused: Vec<String> = (0..columns.header.written.len())
        .filter(|i| !columns.indices.contains(i) && !columns.header.written[*i].trim().is_empty())
        .map(|i| format!("'{}'", columns.header.written[i]))
        .collect();
    let note = (!unused.is_empty()).then(|| {
        let listed = if unused.len() > 8 {
            format!("{}, … ({} in all)", unused[..8].join(", "), unused.len())
        } else {
            unused.join(", ")
        };
        format!(
            "{}: column{} {listed} not used (evld reads a cycle's time, speed and grade; an elevation is not read: give the grade)",
            path.display(),
            if unused.len() == 1 { "" } else { "s" },
        )
    });
    let mut cycle = DriveCycle::new(name, time, speed).map_err(|e| locate(&columns, e))?;
    if let Some(grade_frac) = grade_frac {
        cycle = cycle.with_grade_frac(grade_frac).map_err(|e| match e {
            SimError::BadSample { index, value, .. } => {
                let column = speed_count + 1;
                let written = columns.values[column][index];
                let reading = if chosen.grade == Some(GradeUnit::Percent) {
                    format!("grade {written} %")
                } else {
                    format!("grade {written}, read as rise over run (FASTSim's convention): {value} %; name the column grade_pct if it is in percent,")
                };
                columns.bad(index, column, format!("{reading} must be a finite number from -100 to 100 %"))
            }
            other => IoError::Model { path: columns.path.clone(), source: other },
        })?;
    }
    Ok((cycle, note))
}

/// Turn a model error on sample k into a cell error at the sample's row.
pub(crate) fn locate(columns: &Columns, error: SimError) -> IoError {
    match &error {
        SimError::BadSample { index, quantity, rule, .. } => {
            let column = match *quantity {
                "speed" | "torque" | "max torque" => 1,
                "efficiency" => 2,
                _ => 0,
            };
            let value = columns.values.get(column).and_then(|c| c.get(*index)).copied().unwrap_or(f64::NAN);
            columns.bad(*index, column, format!("{quantity} {value}: {rule}"))
        }
        _ => IoError::Model { path: columns.path.clone(), source: error },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::io::Write;

    fn write(text: &str) -> tempfile::NamedTempFile {
        let mut f = tempfile::Builder::new().suffix(".csv").tempfile().unwrap();
        f.write_all(text.as_bytes()).unwrap();
        f
    }

    #[test]
    fn reads_each_speed_unit_exactly() {
        for (header, factor) in [("speed_kmh", 1.0 / 3.6), ("speed_mps", 1.0), ("speed_mph", 0.447_04)] {
            let f = write(&format!("time_s,{header}\n0,0\n1,36\n"));
            let c = read_cycle(f.path()).unwrap();
            assert_relative_eq!(c.speed_mps()[1], 36.0 * factor, max_relative = 1e-15);
        }
    }

    #[test]
    fn errors_name_row_and_column() {
        let f = write("time_s,speed_kmh\n0,0\n1,abc\n");
        let e = read_cycle(f.path()).unwrap_err().to_string();
        assert!(e.contains("row 3, column 2 (speed_kmh): speed_kmh \"abc\" is not a number"), "{e}");
        let f = write("time_s,speed_kmh\n0,0\n1,5\n1,6\n");
        let e = read_cycle(f.path()).unwrap_err().to_string();
        assert!(e.contains("row 4, column 1 (time_s)") && e.contains("strictly greater"), "{e}");
        let f = write("time_s,speed_kmh\n0,0\n1,-5\n");
        let e = read_cycle(f.path()).unwrap_err().to_string();
        assert!(e.contains("row 3, column 2 (speed_kmh)") && e.contains("negative"), "{e}");
        let f = write("time,speed\n0,0\n");
        let e = read_cycle(f.path()).unwrap_err().to_string();
        assert!(e.contains("no unit"), "{e}");
        let f = write("time_s,speed_kmh\n0,0\n1,NaN\n");
        let e = read_cycle(f.path()).unwrap_err().to_string();
        assert!(e.contains("not a finite number"), "{e}");
        let f = write("time_s,speed_kmh\n0,0\n1,\n");
        let e = read_cycle(f.path()).unwrap_err().to_string();
        assert!(e.contains("empty cell"), "{e}");
        let e = read_cycle(Path::new("/nonexistent/cycle.csv")).unwrap_err().to_string();
        assert!(e.contains("/nonexistent/cycle.csv: cannot read the file"), "{e}");
    }

    #[test]
    fn reads_a_grade_in_percent_or_rise_over_run_and_locates_a_bad_one() {
        let f = write("time_s,speed_kmh,grade [%]\n0,0,0\n1,36,5\n");
        let c = read_cycle(f.path()).unwrap();
        assert_eq!(c.grade_frac(), Some(&[0.0, 0.05][..]));
        let f = write("cycSecs,cycMps,cycGrade\n0,0,0\n1,10,-0.02\n");
        let c = read_cycle(f.path()).unwrap();
        assert_eq!(c.grade_frac(), Some(&[0.0, -0.02][..]));
        let f = write("time_seconds,speed_meters_per_second,grade\n0,0,0\n1,10,5\n");
        let e = read_cycle(f.path()).unwrap_err().to_string();
        assert!(
            e.contains("row 3, column 3 (grade)") && e.contains("rise over run") && e.contains("grade_pct"),
            "{e}"
        );
        let f = write("time_s,speed_kmh,grade_pct\n0,0,0\n1,10,150\n");
        let e = read_cycle(f.path()).unwrap_err().to_string();
        assert!(e.contains("row 3, column 3 (grade_pct): grade 150 %"), "{e}");
        let f = write("time_s,speed_kmh,grade_pct,grade\n0,0,0,0\n");
        let e = read_cycle(f.path()).unwrap_err().to_string();
        assert!(e.contains("2 grade columns ('grade_pct', 'grade'): keep one"), "{e}");
        // A level road's zeros are no grade, and an elevation is named as not read.
        let f = write("time_s,speed_kmh,grade_pct,elevation_m\n0,0,0,100\n1,36,0,101\n");
        let (c, note) = read_cycle_noted(f.path()).unwrap();
        assert!(c.grade_frac().is_none());
        assert!(note.is_some_and(|n| n.contains("'elevation_m' not used")));
        // A bad speed is located in the speed column with a grade beside it.
        let f = write("time_s,speed_kmh,grade_pct\n0,0,0\n1,-3,0\n");
        let e = read_cycle(f.path()).unwrap_err().to_string();
        assert!(e.contains("row 3, column 2 (speed_kmh)"), "{e}");
    }
}
