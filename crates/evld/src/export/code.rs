//! The fitted model as source code: a MATLAB/GNU Octave function file and a Python module,
//! each `motor_loss(T_nm, w_radps)` returning the loss [W] and the efficiency, vectorised,
//! with every number printed to round-trip exactly (17 significant digits at most).

use super::{ExportHeader, number};
use evld_fit::FitModel;
use std::fmt::Write as _;

/// The model's tables as numbers, as every code and MAT-file export states them.
pub(crate) struct ModelTables {
    /// One row per term: torque exponent, speed exponent, torque scale [N·m], speed scale
    /// [rad/s], torque used (1: T, 0: |T|, −1: −|T|).
    pub terms: Vec<[f64; 5]>,
    pub names: Vec<String>,
    /// One row per region, in term order.
    pub coefficients: Vec<Vec<f64>>,
    /// The base speed [rad/s], `None` for one region.
    pub base_speed_radps: Option<f64>,
    pub region_names: Vec<String>,
}

impl ModelTables {
    pub(crate) fn of(model: &FitModel) -> Self {
        Self {
            terms: model
                .terms
                .iter()
                .map(|t| {
                    // 1: T; 0: |T|; −1: −|T|. A model fitted on one quadrant's points is its
                    // mirror image in the other (as `simulate` evaluates it).
                    let used = match (t.signed_torque, model.quadrants.as_str()) {
                        (false, _) | (true, "motoring") => 0.0,
                        (true, "generating") => -1.0,
                        (true, _) => 1.0,
                    };
                    [t.torque_exponent, t.speed_exponent, t.torque_scale_nm, t.speed_scale_radps, used]
                })
                .collect(),
            names: model.terms.iter().map(|t| t.name.clone()).collect(),
            coefficients: model
                .regions
                .iter()
                .map(|r| {
                    model
                        .terms
                        .iter()
                        .map(|t| r.coefficients.get(&t.name).copied().unwrap_or(f64::NAN))
                        .collect()
                })
                .collect(),
            base_speed_radps: model.base_speed_radps,
            region_names: model.regions.iter().map(|r| r.name.clone()).collect(),
        }
    }
}

/// The term table and coefficient rows as the generated code states them.
struct Tables {
    terms: Vec<[String; 5]>,
    names: Vec<String>,
    coefficients: Vec<Vec<String>>,
    base_speed: Option<String>,
}

fn tables(model: &FitModel) -> Tables {
    let t = ModelTables::of(model);
    Tables {
        terms: t
            .terms
            .iter()
            .map(|row| {
                [number(row[0]), number(row[1]), number(row[2]), number(row[3]), format!("{}", row[4] as i8)]
            })
            .collect(),
        names: t.names,
        coefficients: t.coefficients.iter().map(|row| row.iter().map(|&x| number(x)).collect()).collect(),
        base_speed: t.base_speed_radps.map(number),
    }
}

/// `motor_loss.m`: valid in MATLAB and GNU Octave.
pub fn matlab(model: &FitModel, header: &ExportHeader) -> String {
    let t = tables(model);
    let mut s = String::new();
    s.push_str("function [loss_w, efficiency] = motor_loss(T_nm, w_radps)\n");
    s.push_str("% MOTOR_LOSS  Motor loss [W] and efficiency of the loss model fitted by evld.\n");
    s.push_str("%   [loss_w, efficiency] = motor_loss(T_nm, w_radps): torque T [N·m] (negative\n");
    s.push_str("%   generating) and shaft speed w [rad/s], arrays of one size or scalars.\n");
    s.push_str("%   loss = sum_j c_j*(T'/Ts_j)^a_j*(w/ws_j)^b_j, T' = |T| (T or -|T| where the table says), with the\n");
    s.push_str("%   coefficients of the region that holds w (constant torque up to and including the\n");
    s.push_str("%   base speed). Efficiency: P/(P+loss) motoring, (|P|-loss)/|P| generating (>= 0),\n");
    s.push_str("%   NaN where P = T*w = 0.\n");
    for line in header.lines() {
        let _ = writeln!(s, "%   {line}");
    }
    s.push_str("% Columns: torque exponent, speed exponent, torque scale [N·m], speed scale [rad/s], torque used (1: T, 0: |T|, -1: -|T|).\n");
    let _ = writeln!(s, "% Terms: {}", t.names.join(", "));
    s.push_str("terms = [\n");
    for row in &t.terms {
        let _ = writeln!(s, "    {};", row.join(" "));
    }
    s.push_str("];\n");
    let _ = writeln!(s, "% One row per region ({}), columns in term order, SI units.", region_names(model));
    s.push_str("coefficients = [\n");
    for row in &t.coefficients {
        let _ = writeln!(s, "    {};", row.join(" "));
    }
    s.push_str("];\n");
    let _ = writeln!(s, "base_speed_radps = {};", t.base_speed.clone().unwrap_or_else(|| "Inf".into()));
    s.push_str(
        "[T_nm, w_radps] = deal(T_nm + zeros(size(w_radps)), w_radps + zeros(size(T_nm)));
region = 1 + (w_radps > base_speed_radps & size(coefficients, 1) > 1);
loss_w = zeros(size(T_nm));
for j = 1:size(terms, 1)
    if terms(j, 5) > 0
        torque = T_nm;
    elseif terms(j, 5) < 0
        torque = -abs(T_nm);
    else
        torque = abs(T_nm);
    end
    value = (torque ./ terms(j, 3)) .^ terms(j, 1) .* (w_radps ./ terms(j, 4)) .^ terms(j, 2);
    c = coefficients(:, j);
    loss_w = loss_w + reshape(c(region), size(T_nm)) .* value;
end
p_w = T_nm .* w_radps;
efficiency = NaN(size(p_w));
motoring = p_w > 0;
generating = p_w < 0;
efficiency(motoring) = p_w(motoring) ./ (p_w(motoring) + loss_w(motoring));
efficiency(generating) = max(0, (-p_w(generating) - loss_w(generating)) ./ -p_w(generating));
end
",
    );
    s
}

/// `motor_loss.py`: floats, or numpy arrays when numpy is installed; no other dependency.
pub fn python(model: &FitModel, header: &ExportHeader) -> String {
    let t = tables(model);
    let mut s = String::new();
    s.push_str("\"\"\"Motor loss [W] and efficiency of the loss model fitted by evld.\n\n");
    s.push_str("motor_loss(T_nm, w_radps) -> (loss_w, efficiency): torque T [N·m] (negative generating)\n");
    s.push_str(
        "and shaft speed w [rad/s], floats or numpy arrays. loss = sum_j c_j*(T'/Ts_j)**a_j*(w/ws_j)**b_j,\n",
    );
    s.push_str(
        "T' = |T| (T or -|T| where the table says), with the coefficients of the region that holds w (constant torque up\n",
    );
    s.push_str(
        "to and including the base speed). Efficiency: P/(P+loss) motoring, (|P|-loss)/|P| generating\n",
    );
    s.push_str("(>= 0), nan where P = T*w = 0.\n\n");
    for line in header.lines() {
        let _ = writeln!(s, "{line}");
    }
    s.push_str("\"\"\"\n\nimport math\n\ntry:\n    import numpy as _np\nexcept ImportError:  # numpy is optional\n    _np = None\n\n");
    s.push_str(
        "# (name, torque exponent, speed exponent, torque scale [N·m], speed scale [rad/s], torque used: 1 T, 0 |T|, -1 -|T|)\n",
    );
    s.push_str("TERMS = [\n");
    for (name, row) in t.names.iter().zip(&t.terms) {
        let _ = writeln!(
            s,
            "    ({name:?}, {}, {}, {}, {}, {}),",
            row[0],
            row[1],
            row[2],
            row[3],
            if row[4] == "1" { "True" } else { "False" }
        );
    }
    s.push_str("]\n");
    let _ = writeln!(s, "# One row per region ({}), in term order, SI units.", region_names(model));
    s.push_str("COEFFICIENTS = [\n");
    for row in &t.coefficients {
        let _ = writeln!(s, "    [{}],", row.join(", "));
    }
    s.push_str("]\n");
    let _ = write!(s, "BASE_SPEED_RADPS = {}\n\n", t.base_speed.clone().unwrap_or_else(|| "None".into()));
    s.push_str(
        "
def _loss_one(T, w):
    row = COEFFICIENTS[1 if BASE_SPEED_RADPS is not None and len(COEFFICIENTS) > 1 and w > BASE_SPEED_RADPS else 0]
    total = 0.0
    for (_, a, b, ts, ws, signed), c in zip(TERMS, row):
        torque = T if signed > 0 else (-abs(T) if signed < 0 else abs(T))
        total += c * (torque / ts) ** a * (w / ws) ** b
    return total


def _efficiency_one(T, w, loss):
    p = T * w
    if p > 0:
        return p / (p + loss)
    if p < 0:
        return max(0.0, (-p - loss) / -p)
    return math.nan


def motor_loss(T_nm, w_radps):
    \"\"\"(loss [W], efficiency) at torque T_nm [N·m] and shaft speed w_radps [rad/s].\"\"\"
    if _np is not None and (isinstance(T_nm, _np.ndarray) or isinstance(w_radps, _np.ndarray)):
        T, w = _np.broadcast_arrays(_np.asarray(T_nm, dtype=float), _np.asarray(w_radps, dtype=float))
        loss = _np.vectorize(_loss_one, otypes=[float])(T, w)
        efficiency = _np.vectorize(_efficiency_one, otypes=[float])(T, w, loss)
        return loss, efficiency
    loss = _loss_one(float(T_nm), float(w_radps))
    return loss, _efficiency_one(float(T_nm), float(w_radps), loss)
",
    );
    s
}

fn region_names(model: &FitModel) -> String {
    model.regions.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(", ")
}
