//! Grid maps: one axis down the first column, the other across the header row, a value
//! (efficiency or loss) in every cell; the corner cell says what is where and in which units.
//!
//! Corner forms: `efficiency [%] | speed [rad/s] \ torque [lbf·ft]` (cells | down \ across,
//! as ADVISOR's exports and evld's own datasheets write it), `loss [W] | torque [Nm] \ speed
//! [rpm]` (transposed), and the short `efficiency [%]` or `efficiency_pct` (speeds [rpm] down,
//! torques [N·m] across). Blank cells are "no data": left out and counted, never an error.

use crate::cells::{Cell, CellTable};
use crate::error::IoError;
use crate::vocabulary::{HeaderMeaning, Quantity, Unit, read_header_cell};

/// What a grid's corner declares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Corner {
    /// Efficiency or loss, and its unit.
    pub cells: (Quantity, Unit),
    /// The quantity down the first column (speed or torque) and its unit.
    pub down: (Quantity, Unit),
    /// The quantity across the header row and its unit.
    pub across: (Quantity, Unit),
}

/// True when a header row is a grid's: a text corner, then two or more numbers.
pub(crate) fn looks_like_grid(header: &[Cell]) -> bool {
    let mut filled = header.iter().filter(|c| !c.is_empty());
    let corner_is_text = matches!(filled.next(), Some(Cell::Text(_)));
    let rest: Vec<&Cell> = filled.collect();
    corner_is_text && rest.len() >= 2 && rest.iter().all(|c| matches!(c, Cell::Number { .. }))
}

fn part_meaning(part: &str, units: &[(Quantity, Unit)], what: &str) -> Result<(Quantity, Unit), String> {
    match read_header_cell(part) {
        HeaderMeaning::Known(q, u) => Ok((q, u)),
        HeaderMeaning::NoUnit(q) => units.iter().find(|(k, _)| *k == q).map(|&(q, u)| (q, u)).ok_or_else(|| {
            format!("the grid's corner names {q} without a unit: write it as '{q} [unit]' ({}) or give --units {}=UNIT", q.unit_spellings(), q.name())
        }),
        HeaderMeaning::UnknownUnit(q, written) => {
            Err(format!("the grid's corner gives {q} in '{written}', not a unit evld reads: write one of {}", q.unit_spellings()))
        }
        HeaderMeaning::Other => Err(format!("the grid's corner part '{}' is not {what}", part.trim())),
    }
}

/// Read a corner cell; `units` (from `--units`) fill in what the corner leaves out.
pub(crate) fn parse_corner(text: &str, units: &[(Quantity, Unit)]) -> Result<Corner, String> {
    let accepted =
        "write the corner as 'efficiency [%] | speed [rpm] \\ torque [Nm]' (cells | down \\ across)";
    let mut parts = text.splitn(2, '|');
    let cells_part = parts.next().unwrap_or("");
    let cells =
        part_meaning(cells_part, units, "efficiency or loss").map_err(|e| format!("{e}; {accepted}"))?;
    if !matches!(cells.0, Quantity::Efficiency | Quantity::Loss) {
        return Err(format!(
            "the grid's corner says the cells hold {}: they must be efficiency or loss; {accepted}",
            cells.0
        ));
    }
    let unit_of =
        |q: Quantity, default: Unit| units.iter().find(|(k, _)| *k == q).map_or(default, |&(_, u)| u);
    let (down, across) = match parts.next() {
        None => (
            (Quantity::Speed, unit_of(Quantity::Speed, Unit::Rpm)),
            (Quantity::Torque, unit_of(Quantity::Torque, Unit::Nm)),
        ),
        Some(axes) => {
            let Some((down, across)) = axes.split_once('\\') else {
                return Err(format!(
                    "the grid's corner '{}' has no '\\' between the axes; {accepted}",
                    text.trim()
                ));
            };
            let down =
                part_meaning(down, units, "speed or torque").map_err(|e| format!("{e}; {accepted}"))?;
            let across =
                part_meaning(across, units, "speed or torque").map_err(|e| format!("{e}; {accepted}"))?;
            let axis = |q: Quantity| matches!(q, Quantity::Speed | Quantity::Torque);
            if !axis(down.0) || !axis(across.0) || down.0 == across.0 {
                return Err(format!(
                    "the grid's axes must be speed and torque, one down and one across (the corner says {} and {}); {accepted}",
                    down.0, across.0
                ));
            }
            (down, across)
        }
    };
    Ok(Corner { cells, down, across })
}

/// The points of a grid, in the units of its corner, with each value cell's row and column.
#[derive(Debug, Clone, Default)]
pub(crate) struct GridPoints {
    pub speed: Vec<f64>,
    pub torque: Vec<f64>,
    pub value: Vec<f64>,
    /// (1-based row, 0-based column) of each value cell.
    pub cells: Vec<(u32, u16)>,
    /// How many value cells were percentages.
    pub percent_cells: usize,
    /// Blank cells (no data).
    pub blank: usize,
    /// Header label of each column, as `torque 120 N·m`.
    pub column_labels: Vec<String>,
    /// 1-based row of the header, 0-based column of the first (axis) column.
    pub header_row: usize,
    pub axis_column: usize,
}

/// Read a grid from a cell table whose header is row `header_index` of `table.rows`.
pub(crate) fn read_grid(
    table: &CellTable,
    header_index: usize,
    corner: Corner,
    max: usize,
) -> Result<GridPoints, IoError> {
    let (header_row, header) = &table.rows[header_index];
    let axis_column = header.iter().position(|c| !c.is_empty()).unwrap_or(0);
    let corner_name = header.get(axis_column).map(Cell::label).unwrap_or_default();
    let mut across = Vec::new();
    let mut labels = vec![String::new(); header.len()];
    labels[axis_column].clone_from(&corner_name);
    for (c, cell) in header.iter().enumerate().skip(axis_column + 1) {
        let (quantity, unit) = corner.across;
        match cell {
            Cell::Empty => across.push(None),
            Cell::Number { value, percent: false } if value.is_finite() => {
                labels[c] = format!("{quantity} {} {unit}", crate::error::number_text(*value));
                across.push(Some(*value));
            }
            other => {
                return Err(table.bad(
                    *header_row,
                    c,
                    "",
                    format!(
                        "{quantity} [{unit}] in the grid's header row: '{}' is not a number",
                        other.label()
                    ),
                ));
            }
        }
    }
    let mut out =
        GridPoints { column_labels: labels, header_row: *header_row, axis_column, ..GridPoints::default() };
    for (row, cells) in &table.rows[header_index + 1..] {
        if cells.iter().all(Cell::is_empty) {
            continue;
        }
        let (down_quantity, down_unit) = corner.down;
        let down = match cells.get(axis_column).unwrap_or(&Cell::Empty) {
            Cell::Number { value, percent: false } if value.is_finite() => *value,
            Cell::Empty => {
                return Err(table.bad(*row, axis_column, &corner_name, format!("empty {down_quantity} cell: every grid row needs its {down_quantity} [{down_unit}] in the first column")));
            }
            other => {
                return Err(table.bad(
                    *row,
                    axis_column,
                    &corner_name,
                    format!("{down_quantity} [{down_unit}] '{}' is not a number", other.label()),
                ));
            }
        };
        for (c, cell) in cells.iter().enumerate().skip(axis_column + 1) {
            let name = out.column_labels.get(c).cloned().unwrap_or_default();
            let value = match cell {
                Cell::Empty => {
                    if across.get(c - axis_column - 1).is_some_and(Option::is_some) {
                        out.blank += 1;
                    }
                    continue;
                }
                Cell::Number { value, percent } if value.is_finite() => {
                    out.percent_cells += usize::from(*percent);
                    match (*percent, corner.cells.1) {
                        (true, Unit::Percent) => value * 100.0,
                        (true, Unit::Fraction) | (false, _) => *value,
                        (true, _) => {
                            return Err(table.bad(
                                *row,
                                c,
                                &name,
                                format!("a percentage in a grid of {}", corner.cells.0),
                            ));
                        }
                    }
                }
                Cell::Number { value, .. } => {
                    return Err(table.bad(
                        *row,
                        c,
                        &name,
                        crate::dialect::not_finite(&corner.cells.0.to_string(), *value, ""),
                    ));
                }
                Cell::Text(t) => {
                    return Err(table.bad(
                        *row,
                        c,
                        &name,
                        format!("{} \"{t}\" is not a number", corner.cells.0),
                    ));
                }
                Cell::Other(what) => {
                    return Err(table.bad(
                        *row,
                        c,
                        &name,
                        format!("{}: the cell holds {what}, not a number", corner.cells.0),
                    ));
                }
            };
            let Some(Some(across_value)) = across.get(c - axis_column - 1) else {
                return Err(table.bad(
                    *row,
                    c,
                    "",
                    format!("a value in a column with no {} in the header row", corner.across.0),
                ));
            };
            if out.value.len() >= max {
                return Err(crate::error::too_many(&table.path, max, "map points"));
            }
            let (speed, torque) =
                if corner.down.0 == Quantity::Speed { (down, *across_value) } else { (*across_value, down) };
            out.speed.push(speed);
            out.torque.push(torque);
            out.value.push(value);
            out.cells.push((*row as u32, c as u16));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_declare_cells_and_both_axes() {
        let c = parse_corner("efficiency [-] | speed [rad/s] \\ torque [N·m]", &[]).unwrap();
        assert_eq!(
            c,
            Corner {
                cells: (Quantity::Efficiency, Unit::Fraction),
                down: (Quantity::Speed, Unit::Radps),
                across: (Quantity::Torque, Unit::Nm)
            }
        );
        let c = parse_corner("efficiency [%] | speed [rad/s] \\ torque [lbf·ft]", &[]).unwrap();
        assert_eq!(c.across, (Quantity::Torque, Unit::LbfFt));
        let c = parse_corner("loss [kW] | torque [Nm] \\ speed [rpm]", &[]).unwrap();
        assert_eq!((c.cells, c.down.0), ((Quantity::Loss, Unit::KW), Quantity::Torque));
        let c = parse_corner("efficiency_pct", &[]).unwrap();
        assert_eq!((c.down, c.across), ((Quantity::Speed, Unit::Rpm), (Quantity::Torque, Unit::Nm)));
        let c = parse_corner("eff [%]", &[(Quantity::Speed, Unit::Radps)]).unwrap();
        assert_eq!(c.down, (Quantity::Speed, Unit::Radps));
        assert!(parse_corner("efficiency", &[]).unwrap_err().contains("without a unit"));
        assert!(parse_corner("speed [rpm] | torque [Nm] \\ efficiency [%]", &[]).is_err());
        assert!(parse_corner("efficiency [%] | speed [rpm] \\ speed [rpm]", &[]).is_err());
    }
}
