//! EPA's test car list (`YY-tstcar.csv`) as published: UTF-8 with a byte-order mark, one row
//! per test, columns in EPA's own names. The reader keeps the battery-electric
//! charge-depleting UDDS and Highway tests, in the list's units (lb, lbf, mph); the test
//! result stays the number and unit the file states (`RND_ADJ_FE` under `FE_UNIT`), never
//! reinterpreted here.

use crate::error::{IoError, Location};
use std::path::{Path, PathBuf};

/// The two charge-depleting certification cycles of a battery-electric test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EpaCycle {
    /// The city cycle ("Charge Depleting UDDS").
    Udds,
    /// The highway cycle ("Charge Depleting Highway").
    Highway,
}

impl EpaCycle {
    /// `udds` or `hwy`, as certify.csv writes it.
    pub fn code(self) -> &'static str {
        match self {
            Self::Udds => "udds",
            Self::Highway => "hwy",
        }
    }
}

/// One kept test: the car as the list describes it and the result it reports.
#[derive(Debug, Clone, PartialEq)]
pub struct TestCarRow {
    /// The row in the file, counting the header as 1.
    pub row: usize,
    /// `Represented Test Veh Make`.
    pub make: String,
    /// `Represented Test Veh Model`.
    pub model: String,
    /// `Vehicle Manufacturer Name`.
    pub manufacturer: String,
    /// `Test Vehicle ID`.
    pub vehicle_id: String,
    /// `Test Veh Configuration #`.
    pub configuration: String,
    /// `Equivalent Test Weight (lbs.)` [lb].
    pub test_weight_lb: f64,
    /// `Target Coef A (lbf)`.
    pub a_lbf: f64,
    /// `Target Coef B (lbf/mph)`.
    pub b_lbf_per_mph: f64,
    /// `Target Coef C (lbf/mph**2)`.
    pub c_lbf_per_mph2: f64,
    /// `N/V Ratio` [rpm/mph], when the cell holds a number.
    pub nv_rpm_per_mph: Option<f64>,
    /// `Rated Horsepower` [hp], when the cell holds a number.
    pub rated_hp: Option<f64>,
    /// `Drive System Description`.
    pub drive: String,
    /// The cycle tested.
    pub cycle: EpaCycle,
    /// `RND_ADJ_FE`: the result as stated.
    pub result: f64,
    /// `FE_UNIT`: the unit the file states for it.
    pub result_unit: String,
}

/// The kept tests of a list, and what was left out.
#[derive(Debug, Clone, PartialEq)]
pub struct TestCarList {
    /// The file.
    pub path: PathBuf,
    /// The battery-electric charge-depleting UDDS and Highway tests, in file order.
    pub rows: Vec<TestCarRow>,
    /// Rows of other fuels or procedures.
    pub other_rows: usize,
    /// Battery-electric UDDS/Highway rows that could not be read, with the cell and why.
    pub unreadable: Vec<String>,
}

/// The columns the reader needs, by EPA's names.
const COLUMNS: [&str; 16] = [
    "Represented Test Veh Make",
    "Represented Test Veh Model",
    "Vehicle Manufacturer Name",
    "Test Vehicle ID",
    "Test Veh Configuration #",
    "Equivalent Test Weight (lbs.)",
    "Target Coef A (lbf)",
    "Target Coef B (lbf/mph)",
    "Target Coef C (lbf/mph**2)",
    "N/V Ratio",
    "Rated Horsepower",
    "Drive System Description",
    "Test Procedure Description",
    "Test Fuel Type Description",
    "RND_ADJ_FE",
    "FE_UNIT",
];

/// Read EPA's test car list at `path`.
///
/// # Errors
/// [`IoError::Open`] when unreadable, [`IoError::Header`] naming the missing EPA column,
/// [`IoError::Format`] for a file that is not CSV text.
pub fn read_test_car_list(path: &Path) -> Result<TestCarList, IoError> {
    let text = crate::input::read_input_text(path)?;
    parse_test_car_list(&text, path)
}

/// [`read_test_car_list`] of text already read; `path` is for messages.
///
/// # Errors
/// As [`read_test_car_list`].
pub fn parse_test_car_list(text: &str, path: &Path) -> Result<TestCarList, IoError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut reader = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(text.as_bytes());
    let mut records = reader.records();
    let format = |reason: String| IoError::Format { path: path.to_owned(), reason };
    let header = match records.next() {
        Some(Ok(h)) => h,
        Some(Err(e)) => return Err(format(format!("row 1: not CSV: {e}"))),
        None => return Err(format("the file is empty: EPA's test car list has a header row".to_owned())),
    };
    let found: Vec<String> = header.iter().map(|h| h.trim().to_owned()).collect();
    let mut index = [0_usize; COLUMNS.len()];
    for (slot, name) in index.iter_mut().zip(COLUMNS) {
        *slot = found.iter().position(|h| h.eq_ignore_ascii_case(name)).ok_or_else(|| IoError::Header {
            path: path.to_owned(),
            sheet: None,
            reason: format!("no column '{name}': this does not read as EPA's test car list"),
            found: found.clone(),
        })?;
    }
    let mut list =
        TestCarList { path: path.to_owned(), rows: Vec::new(), other_rows: 0, unreadable: Vec::new() };
    for (k, record) in records.enumerate() {
        let row = k + 2;
        let record = record.map_err(|e| format(format!("row {row}: not CSV: {e}")))?;
        let cell = |c: usize| record.get(index[c]).unwrap_or("").trim();
        let cycle = match cell(12) {
            p if p.eq_ignore_ascii_case("Charge Depleting UDDS") => EpaCycle::Udds,
            p if p.eq_ignore_ascii_case("Charge Depleting Highway") => EpaCycle::Highway,
            _ => {
                list.other_rows += 1;
                continue;
            }
        };
        if !cell(13).to_ascii_lowercase().contains("electricity") {
            list.other_rows += 1;
            continue;
        }
        let location = |c: usize| Location {
            path: path.to_owned(),
            sheet: None,
            row,
            column: format!("{} ({})", index[c] + 1, COLUMNS[c]),
        };
        let number = |c: usize| -> Result<f64, String> {
            let v = cell(c);
            match v.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ if v.is_empty() => Err(format!("{}: empty", location(c))),
                _ => Err(format!("{}: '{v}' is not a number", location(c))),
            }
        };
        let optional = |c: usize| number(c).ok();
        let parsed = (|| -> Result<TestCarRow, String> {
            Ok(TestCarRow {
                row,
                make: cell(0).to_owned(),
                model: cell(1).to_owned(),
                manufacturer: cell(2).to_owned(),
                vehicle_id: cell(3).to_owned(),
                configuration: cell(4).to_owned(),
                test_weight_lb: number(5)?,
                a_lbf: number(6)?,
                b_lbf_per_mph: number(7)?,
                c_lbf_per_mph2: number(8)?,
                nv_rpm_per_mph: optional(9),
                rated_hp: optional(10),
                drive: cell(11).to_owned(),
                cycle,
                result: number(14)?,
                result_unit: cell(15).to_owned(),
            })
        })();
        match parsed {
            Ok(r) => list.rows.push(r),
            Err(reason) => list.unreadable.push(reason),
        }
    }
    Ok(list)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> String {
        let mut h = vec!["Model Year"];
        h.extend(COLUMNS);
        h.join(",")
    }

    #[test]
    fn keeps_the_electric_charge_depleting_tests_with_a_bom() {
        let text = format!(
            "\u{feff}{}\n\
             2022,Tesla,Model 3,Tesla,3R0,0,4250,37.17,0.047,0.0144,115.0,257,RWD,Charge Depleting UDDS,Electricity,185.3,MPG\n\
             2022,Tesla,Model 3,Tesla,3R0,0,4250,37.17,0.047,0.0144,115.0,257,RWD,HWFE,Electricity,,MPG\n\
             2022,Ford,F150,Ford,F1,0,5500,40,0.3,0.03,30,400,4WD,Charge Depleting UDDS,Tier 3 gasoline,20,MPG\n\
             2022,Kia,Niro,Kia,N1,0,4250,32.7,-0.19,0.023,999.9,n/a,FWD,Charge Depleting Highway,Electricity,23.3,MPG\n\
             2022,Kia,Niro,Kia,N1,0,,32.7,-0.19,0.023,105,38,FWD,Charge Depleting UDDS,Electricity,19.2,MPG\n",
            header()
        );
        let list = parse_test_car_list(&text, Path::new("list.csv")).unwrap();
        assert_eq!(list.rows.len(), 2);
        assert_eq!(list.other_rows, 2);
        assert_eq!(list.rows[0].cycle, EpaCycle::Udds);
        assert!((list.rows[1].b_lbf_per_mph + 0.19).abs() < 1e-12);
        assert_eq!(list.rows[1].rated_hp, None);
        assert_eq!(list.rows[1].row, 5);
        assert_eq!(list.unreadable.len(), 1);
        assert!(
            list.unreadable[0].contains("row 6") && list.unreadable[0].contains("Equivalent Test Weight"),
            "{:?}",
            list.unreadable
        );
    }

    #[test]
    fn another_file_is_named_by_the_column_it_lacks() {
        let e =
            parse_test_car_list("time_s,speed_kmh\n0,0\n", Path::new("cycle.csv")).unwrap_err().to_string();
        assert!(e.contains("cycle.csv") && e.contains("Represented Test Veh Make"), "{e}");
    }
}
