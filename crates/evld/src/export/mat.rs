//! `motor_loss.mat`: the MATLAB export's tables and the lookup table in a MAT-file (level 5,
//! little-endian, uncompressed), as `load` in MATLAB and GNU Octave and `scipy.io.loadmat`
//! read it. The writer is the format's small subset evld needs: real double matrices, char
//! rows and cell rows of them. Texts are written in ASCII (`·` as `*`, `ω` as `w`, `²` as
//! `^2`): scipy decodes a char array's 16-bit codes as its default 8-bit codec.

use super::code::ModelTables;
use super::{ExportHeader, LookupTable};
use evld_fit::FitModel;

/// Data types and array classes of the MAT-file format (MathWorks, "MAT-File Format", level 5).
const MI_INT8: u32 = 1;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
const MI_MATRIX: u32 = 14;
const MX_CELL: u32 = 1;
const MX_CHAR: u32 = 4;
const MX_DOUBLE: u32 = 6;

/// One variable's value.
enum Value {
    /// Rows × columns, `rows[i][j]`.
    Matrix(Vec<Vec<f64>>),
    Text(String),
    /// A 1 × n cell array of texts.
    Texts(Vec<String>),
}

/// `text` in ASCII, the few non-ASCII signs evld writes spelled out, any other as `?`.
fn ascii(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            c if c.is_ascii() => c.to_string(),
            '·' => "*".into(),
            'ω' => "w".into(),
            '²' => "^2".into(),
            '³' => "^3".into(),
            '×' => "x".into(),
            '−' | '–' => "-".into(),
            '≤' => "<=".into(),
            '≥' => ">=".into(),
            _ => "?".into(),
        })
        .collect()
}

/// A data element: its type, byte count and bytes, padded to 8 bytes.
fn element(out: &mut Vec<u8>, data_type: u32, bytes: &[u8]) {
    out.extend_from_slice(&data_type.to_le_bytes());
    out.extend_from_slice(&u32::try_from(bytes.len()).unwrap_or(u32::MAX).to_le_bytes());
    out.extend_from_slice(bytes);
    out.resize(out.len().next_multiple_of(8), 0);
}

/// An `miMATRIX` element: array flags, dimensions, name, then the class's data.
fn matrix(out: &mut Vec<u8>, name: &str, value: &Value) {
    let mut body = Vec::new();
    let (class, dims): (u32, [usize; 2]) = match value {
        Value::Matrix(rows) => (MX_DOUBLE, [rows.len(), rows.first().map_or(0, Vec::len)]),
        Value::Text(text) => (MX_CHAR, [1, text.len()]),
        Value::Texts(texts) => (MX_CELL, [1, texts.len()]),
    };
    element(&mut body, MI_UINT32, &[class.to_le_bytes(), 0u32.to_le_bytes()].concat());
    // The lookup table is capped at 10⁶ cells (`LookupTable::new`): every size fits.
    let dims: Vec<u8> =
        dims.iter().flat_map(|&d| i32::try_from(d).unwrap_or(i32::MAX).to_le_bytes()).collect();
    element(&mut body, MI_INT32, &dims);
    element(&mut body, MI_INT8, name.as_bytes());
    match value {
        Value::Matrix(rows) => {
            let columns = rows.first().map_or(0, Vec::len);
            let data: Vec<u8> = (0..columns)
                .flat_map(|j| rows.iter().map(move |row| row[j]))
                .flat_map(f64::to_le_bytes)
                .collect();
            element(&mut body, MI_DOUBLE, &data);
        }
        Value::Text(text) => {
            let data: Vec<u8> = text.bytes().flat_map(|b| u16::from(b).to_le_bytes()).collect();
            element(&mut body, MI_UINT16, &data);
        }
        Value::Texts(texts) => {
            for text in texts {
                matrix(&mut body, "", &Value::Text(text.clone()));
            }
        }
    }
    element(out, MI_MATRIX, &body);
}

/// A MAT-file of `variables`, in order, under a 116-byte description.
fn mat_file(description: &str, variables: &[(&str, Value)]) -> Vec<u8> {
    let mut out: Vec<u8> = ascii(description).bytes().take(116).collect();
    out.resize(116, b' ');
    out.extend_from_slice(&[0; 8]); // no subsystem data
    out.extend_from_slice(&0x0100u16.to_le_bytes());
    out.extend_from_slice(b"IM"); // read as a little-endian u16: "MI"
    for (name, value) in variables {
        matrix(&mut out, name, value);
    }
    out
}

fn column(values: impl Iterator<Item = f64>) -> Vec<Vec<f64>> {
    values.map(|x| vec![x]).collect()
}

/// `motor_loss.mat`: `terms`, `coefficients`, `base_speed_radps` (`Inf` for one region),
/// `term_names` and `region_names` as in `motor_loss.m`; the lookup table as `lut_speed_radps`
/// (1 × speeds), `lut_torque_nm` (torques × 1), `lut_loss_w` and `lut_efficiency` (torques ×
/// speeds); the envelope as `envelope_speed_radps` and `envelope_torque_nm` (columns); and
/// `about`, the export's header lines.
pub fn mat(model: &FitModel, table: &LookupTable, header: &ExportHeader) -> Vec<u8> {
    let t = ModelTables::of(model);
    let about = header.lines().join("\n");
    let variables = [
        ("terms", Value::Matrix(t.terms.iter().map(|row| row.to_vec()).collect())),
        ("coefficients", Value::Matrix(t.coefficients)),
        ("base_speed_radps", Value::Matrix(vec![vec![t.base_speed_radps.unwrap_or(f64::INFINITY)]])),
        ("term_names", Value::Texts(t.names.iter().map(|n| ascii(n)).collect())),
        ("region_names", Value::Texts(t.region_names.iter().map(|n| ascii(n)).collect())),
        ("lut_speed_radps", Value::Matrix(vec![table.speed_radps.clone()])),
        ("lut_torque_nm", Value::Matrix(column(table.torque_nm.iter().copied()))),
        ("lut_loss_w", Value::Matrix(table.loss_w.clone())),
        ("lut_efficiency", Value::Matrix(table.efficiency.clone())),
        ("envelope_speed_radps", Value::Matrix(column(table.envelope.iter().map(|e| e.0)))),
        ("envelope_torque_nm", Value::Matrix(column(table.envelope.iter().map(|e| e.1)))),
        ("about", Value::Text(ascii(&about))),
    ];
    mat_file(&format!("MATLAB 5.0 MAT-file, written by evld {}", header.evld_version), &variables)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scalar_is_the_bytes_the_format_states() {
        let file = mat_file("x", &[("x", Value::Matrix(vec![vec![1.5]]))]);
        assert_eq!(&file[..1], b"x");
        assert_eq!(&file[116..128], &[0, 0, 0, 0, 0, 0, 0, 0, 0, 1, b'I', b'M']);
        let u32_at = |i: usize| u32::from_le_bytes(file[i..i + 4].try_into().unwrap());
        // miMATRIX of 16 (flags) + 16 (dims) + 16 (name, padded) + 16 (one double) bytes.
        assert_eq!((u32_at(128), u32_at(132)), (MI_MATRIX, 64));
        assert_eq!((u32_at(136), u32_at(140), u32_at(144)), (MI_UINT32, 8, MX_DOUBLE));
        assert_eq!((u32_at(152), u32_at(156), u32_at(160), u32_at(164)), (MI_INT32, 8, 1, 1));
        assert_eq!((u32_at(168), u32_at(172), file[176]), (MI_INT8, 1, b'x'));
        assert_eq!((u32_at(184), u32_at(188)), (MI_DOUBLE, 8));
        assert_eq!(f64::from_le_bytes(file[192..200].try_into().unwrap()).to_bits(), 1.5f64.to_bits());
        assert_eq!(file.len(), 200);
    }

    #[test]
    fn matrices_are_column_major_and_texts_utf16() {
        let file = mat_file("", &[("m", Value::Matrix(vec![vec![1.0, 2.0], vec![3.0, 4.0]]))]);
        let doubles: [f64; 4] = std::array::from_fn(|i| {
            f64::from_le_bytes(file[file.len() - 32 + 8 * i..file.len() - 24 + 8 * i].try_into().unwrap())
        });
        assert_eq!(doubles.map(f64::to_bits), [1.0, 3.0, 2.0, 4.0].map(f64::to_bits));
        let file = mat_file("", &[("s", Value::Text(ascii("N·m ω²")))]);
        let chars: Vec<u8> = file[file.len() - 16..].iter().step_by(2).copied().collect();
        assert_eq!(&chars, b"N*m w^2\0");
        let cell = mat_file("", &[("c", Value::Texts(vec!["a".into(), "bc".into()]))]);
        let class = u32::from_le_bytes(cell[144..148].try_into().unwrap());
        assert_eq!(class, MX_CELL);
        assert_eq!(cell.len() % 8, 0);
    }
}
