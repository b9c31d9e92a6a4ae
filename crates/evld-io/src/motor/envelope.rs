//! Torque envelopes: a CSV or a worksheet's speed and maximum-torque columns.

use super::ENVELOPE_SHEET;
use super::parts::header_error;
use crate::cells::{Cell, CellTable, sheet_cells, sheet_names};
use crate::dialect::{decode, prelude};
use crate::error::{IoError, Location, number_text};
use crate::long_table::{ColumnSpec, LongColumns, Origin, PercentCells, read_cells, read_text};
use crate::map_columns::{MapReadOptions, choose_column};
use crate::table::is_workbook;
use crate::vocabulary::Quantity;
use evld_sim::{MAX_MAP_POINTS, MotorEnvelope, SimError};
use std::path::Path;

/// An envelope from a table's header and columns.
pub(crate) fn envelope_from(
    path: &Path,
    sheet: Option<&str>,
    header: &[String],
    read: &dyn Fn(&[ColumnSpec]) -> Result<LongColumns, IoError>,
    options: &MapReadOptions,
) -> Result<MotorEnvelope, IoError> {
    let choose = |q: Quantity, also: &[Quantity]| {
        choose_column(header, q, also, options).map_err(|r| header_error(path, sheet, header, r))
    };
    // A map passed as the envelope: its efficiency (or loss) column says so before its
    // speeds, which repeat, are refused as "not increasing".
    for value in [Quantity::Efficiency, Quantity::Loss] {
        if let Ok(Some(c)) = choose_column(header, value, &[], options) {
            return Err(header_error(
                path,
                sheet,
                header,
                format!(
                    "this looks like a motor map, not an envelope: it has the {value} column '{}'; pass it as the MAP argument (an envelope has a speed and a max torque column)",
                    header[c.index]
                ),
            ));
        }
    }
    // A grid map passed as the envelope: its corner cell declares the grid's three quantities.
    if let Some(corner) = header.iter().find(|h| !h.trim().is_empty())
        && crate::grid::parse_corner(corner, &options.units).is_ok()
        && header.iter().filter(|h| !h.trim().is_empty()).count() > 2
    {
        return Err(header_error(
            path,
            sheet,
            header,
            format!(
                "this looks like a motor map in grid layout, not an envelope: its first cell '{corner}' is a grid's corner; pass it as the MAP argument (an envelope has a speed and a max torque column)"
            ),
        ));
    }
    let speed = choose(Quantity::Speed, &[])?.ok_or_else(|| {
        header_error(
            path,
            sheet,
            header,
            "no speed column: expected a header such as 'speed [rpm]' or 'speed_radps'".to_owned(),
        )
    })?;
    let torque = choose(Quantity::MaxTorque, &[Quantity::Torque])?.ok_or_else(|| {
        header_error(
            path,
            sheet,
            header,
            "no max torque column: expected a header such as 'max torque [Nm]' or 'max_torque_nm'".to_owned(),
        )
    })?;
    let specs = [
        ColumnSpec { index: speed.index, name: header[speed.index].clone(), percent: PercentCells::Refused },
        ColumnSpec {
            index: torque.index,
            name: header[torque.index].clone(),
            percent: PercentCells::Refused,
        },
    ];
    let columns = read(&specs)?;
    let speeds: Vec<f64> = columns.values[0].iter().map(|&n| speed.unit.value_to_si(n)).collect();
    let torques: Vec<f64> = columns.values[1].iter().map(|&t| torque.unit.value_to_si(t)).collect();
    MotorEnvelope::new(speeds, torques).map_err(|e| match e {
        SimError::BadSample { index, quantity, rule, .. } => {
            let (column, name, unit) =
                if quantity == "speed" { (0, "speed", speed.unit) } else { (1, "max torque", torque.unit) };
            let written_value = columns.values[column].get(index).copied().unwrap_or(f64::NAN);
            let written = format!("{name} {} {unit}", number_text(written_value));
            let overflows = written_value.is_finite() && !unit.value_to_si(written_value).is_finite();
            let reason = if overflows {
                format!("{written} is out of range: it overflows when converted to SI units")
            } else {
                format!("{written}: {rule}")
            };
            let spec = &specs[column];
            let letter = if sheet.is_some() {
                crate::error::column_letters(spec.index)
            } else {
                (spec.index + 1).to_string()
            };
            IoError::BadCell {
                location: Location {
                    path: path.to_owned(),
                    sheet: sheet.map(str::to_owned),
                    row: columns.rows.get(index).map_or(0, |&r| r as usize),
                    column: format!("{letter} ({})", spec.name),
                },
                reason,
            }
        }
        other => IoError::Model { path: path.to_owned(), source: other },
    })
}

pub(crate) fn envelope_from_cells(
    table: &CellTable,
    options: &MapReadOptions,
) -> Result<MotorEnvelope, IoError> {
    let header_index = table.header_index().ok_or_else(|| IoError::Format {
        path: table.path.clone(),
        reason: "no header row found: a row of column names followed by numbers is needed".to_owned(),
    })?;
    let header: Vec<String> = table.rows[header_index].1.iter().map(Cell::label).collect();
    let read = |specs: &[ColumnSpec]| {
        read_cells(table, header_index + 1, specs, (MAX_MAP_POINTS, "envelope points"))
    };
    envelope_from(&table.path, table.sheet.as_deref(), &header, &read, options)
}

/// A workbook's envelope: the sheet `options.sheet` names, else `mechanical behaviour`, else
/// the workbook's only sheet.
pub(crate) fn read_envelope_sheet(path: &Path, options: &MapReadOptions) -> Result<MotorEnvelope, IoError> {
    let names = sheet_names(path)?;
    let wanted = options.sheet.as_deref().unwrap_or(ENVELOPE_SHEET);
    let sheet = names
        .iter()
        .find(|n| n.trim().eq_ignore_ascii_case(wanted.trim()))
        .or(if let ([only], None) = (names.as_slice(), &options.sheet) { Some(only) } else { None })
        .ok_or_else(|| IoError::MissingSheet {
            path: path.to_owned(),
            sheet: wanted.to_owned(),
            available: names.clone(),
        })?;
    envelope_from_cells(&sheet_cells(path, sheet, MAX_MAP_POINTS)?, options)
}

/// Read a torque envelope: a workbook's `mechanical behaviour` sheet (or its only sheet), or a
/// CSV with a speed and a max-torque column in any dialect (`speed_rpm,max_torque_nm`,
/// `speed [rad/s];max torque [Nm]`, …).
pub fn read_envelope(path: &Path) -> Result<MotorEnvelope, IoError> {
    read_envelope_with(path, &MapReadOptions::default())
}

/// [`read_envelope`] with the options' units, and from a workbook the sheet `options.sheet`
/// names (`--envelope-sheet`; a CSV file has none, and naming one is an error).
pub fn read_envelope_with(path: &Path, options: &MapReadOptions) -> Result<MotorEnvelope, IoError> {
    let options = MapReadOptions { columns: Vec::new(), ..options.clone() };
    if is_workbook(path) {
        return read_envelope_sheet(path, &options);
    }
    if let Some(sheet) = &options.sheet {
        return Err(IoError::Format {
            path: path.to_owned(),
            reason: format!(
                "the envelope sheet '{sheet}' was named, but this is a text file, not a workbook: it has no sheets"
            ),
        });
    }
    let bytes = crate::input::read_input_bytes(path)?;
    let decoded = decode(path, &bytes)?;
    let text = decoded.text.as_ref();
    let pre = prelude(path, text)?;
    let origin = Origin { path, sheet: None };
    let read = |specs: &[ColumnSpec]| {
        read_text(
            &origin,
            text,
            (pre.data_start, pre.data_line),
            pre.dialect,
            specs,
            (MAX_MAP_POINTS, "envelope points"),
        )
    };
    envelope_from(path, None, &pre.header, &read, &options)
}
