//! Shape constraints: where the fitted loss must be physical, and the check that it is.
//!
//! A loss model is used wherever the motor runs, not only at the map's points. With
//! [`Shape::Monotone`] (the default) the calibration requires, on a grid over the domain (the
//! envelope, in the quadrants the model will be used in),
//!
//! - P_loss(T, ω) ≥ 0 at every node, and
//! - P_loss non-decreasing in |T| (from each node to the next torque at the same speed, the
//!   envelope's torque included) and in ω (from each node to the next speed at the same
//!   torque),
//!
//! all linear inequalities in the coefficients. After each solve the model is evaluated on a
//! grid [`CHECK_REFINEMENT`] times finer in speed and torque; the rows it violates there join the
//! constraints and the QP is solved again (a cutting-plane loop), until none is violated or
//! [`MAX_ROUNDS`] rounds have run. The result says what was certified ([`ShapeCertificate`]).
//!
//! Physically signed families (every coefficient ≥ 0, terms |T|^a·ω^b with a, b ≥ 0) meet the
//! constraints by construction: their fit is unchanged. Free-signed ones (poly3, custom terms
//! with `~`) are held to them; their loss must moreover stay at least [`FREE_SIGN_MARGIN`]
//! of the map's largest loss above 0 at the nodes, so that it stays above 0 between them.

use crate::basis::LossBasis;
use crate::regions::{Regions, region_of};
use crate::sem::LossMap;
use evld_sim::{Interpolation, MotorEnvelope};
use serde::{Deserialize, Serialize};

/// Speeds of the constraint grid, 0 to the top speed.
pub const GRID_SPEEDS: usize = 41;
/// Torques of the constraint grid per quadrant, 0 to the peak torque (plus the envelope's
/// torque at each speed).
pub const GRID_TORQUES: usize = 21;
/// The check grid is this many times finer than the constraint grid in speed and torque.
pub const CHECK_REFINEMENT: usize = 4;
/// Cutting-plane rounds at most.
pub const MAX_ROUNDS: usize = 6;
/// A free-signed model's loss stays this fraction of the map's largest loss above 0 on the
/// grids (0.3 W for a map whose largest loss is 3 kW): between the check grid's nodes a cubic
/// can dip below its nodes' values by about that much, never below 0.
pub const FREE_SIGN_MARGIN: f64 = 1e-4;

/// What the fitted loss is required to be on its domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// Nothing beyond the coefficients' sign bounds (the fit trusts the points).
    None,
    /// P_loss ≥ 0 on the domain.
    Nonnegative,
    /// P_loss ≥ 0 and non-decreasing in |T| and in ω on the domain. The default.
    #[default]
    Monotone,
}

impl Shape {
    /// The name as on the command line and in fit.json.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Nonnegative => "nonnegative",
            Self::Monotone => "monotone",
        }
    }
}

/// Where the shape is required: under an envelope, in one or both quadrants.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShapeDomain {
    envelope: MotorEnvelope,
    generating: bool,
}

impl ShapeDomain {
    /// Under `envelope` (|T| ≤ its torque at each speed, 0 to its top speed), motoring and,
    /// when `generating`, generating.
    pub fn new(envelope: MotorEnvelope, generating: bool) -> Self {
        Self { envelope, generating }
    }

    /// The box of the loss map's points: 0 to their top speed, |T| up to their largest
    /// torque, both quadrants (where no envelope is known).
    pub fn of_points(loss_map: &LossMap) -> Option<Self> {
        let top = loss_map.points.iter().map(|p| p.shaft_speed_radps).fold(0.0, f64::max);
        let peak = loss_map.points.iter().map(|p| p.torque_nm.abs()).fold(0.0, f64::max);
        let envelope = MotorEnvelope::new(vec![0.0, top], vec![peak, peak]).ok()?;
        Some(Self { envelope, generating: true })
    }

    /// The envelope.
    pub fn envelope(&self) -> &MotorEnvelope {
        &self.envelope
    }

    /// Whether the generating quadrant is included.
    pub fn generating(&self) -> bool {
        self.generating
    }

    /// The quadrants' name in fit.json: `both` or `motoring`.
    pub fn quadrants(&self) -> &'static str {
        if self.generating { "both" } else { "motoring" }
    }
}

/// One node of a shape grid: torque [N·m] (negative: generating) and speed [rad/s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Node {
    pub(crate) torque_nm: f64,
    pub(crate) shaft_speed_radps: f64,
}

/// One linear requirement on the loss model: L(node) ≥ 0, or L(to) − L(from) ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Requirement {
    /// The loss at a node is ≥ 0.
    NonNegative(Node),
    /// The loss does not fall from `from` to `to` (the next |T| or the next ω).
    NonDecreasing {
        /// The lower node.
        from: Node,
        /// The next node up in |T| or ω.
        to: Node,
        /// True for a step in speed, false for a step in |T|.
        in_speed: bool,
    },
}

/// The nodes of a grid of `speeds` × `torques` (per quadrant) over `domain`: for each speed
/// (0 to the top speed) and quadrant, the grid torques under the envelope by rising |T|, and
/// the envelope's own torque last.
fn grid_columns(domain: &ShapeDomain, speeds: usize, torques: usize) -> Vec<Vec<Vec<Node>>> {
    let top = domain.envelope.max_speed_radps();
    let peak = domain.envelope.peak_torque_nm();
    let signs: &[f64] = if domain.generating { &[1.0, -1.0] } else { &[1.0] };
    (0..speeds)
        .map(|i| {
            let w = top * i as f64 / (speeds - 1) as f64;
            let limit = domain.envelope.torque_at(w, Interpolation::Linear);
            signs
                .iter()
                .map(|&sign| {
                    let mut column: Vec<Node> = (0..torques)
                        .map(|j| peak * j as f64 / (torques - 1) as f64)
                        .filter(|&t| t <= limit * (1.0 - 1e-12))
                        .map(|t| Node { torque_nm: sign * t, shaft_speed_radps: w })
                        .collect();
                    column.push(Node { torque_nm: sign * limit, shaft_speed_radps: w });
                    column
                })
                .collect()
        })
        .collect()
}

/// Visit every requirement of [`Shape::Monotone`] on the grid `columns` with the loss values
/// `loss` of its nodes (same layout): `visit(requirement, value)` with value the loss at a
/// node or the rise from one node to the next (in |T| at one speed; in ω at one grid torque,
/// the envelope's own node excluded, within one region).
fn visit_requirements(
    columns: &[Vec<Vec<Node>>],
    loss: &[Vec<Vec<f64>>],
    regions: Regions,
    peak_torque_nm: f64,
    mut visit: impl FnMut(Requirement, f64),
) {
    let region = |w: f64| region_of(regions, w);
    for (i, quadrants) in columns.iter().enumerate() {
        for (q, column) in quadrants.iter().enumerate() {
            let values = &loss[i][q];
            for (node, v) in column.iter().zip(values) {
                visit(Requirement::NonNegative(*node), *v);
            }
            for j in 1..column.len() {
                let step = Requirement::NonDecreasing { from: column[j - 1], to: column[j], in_speed: false };
                visit(step, values[j] - values[j - 1]);
            }
            if i == 0 {
                continue;
            }
            let (before, before_values) = (&columns[i - 1][q], &loss[i - 1][q]);
            // Both columns list the same grid torques from 0 up, the envelope's node last.
            let shared = (column.len() - 1).min(before.len() - 1);
            for j in 0..shared {
                let (lower, node) = (before[j], column[j]);
                if (lower.torque_nm - node.torque_nm).abs() <= 1e-12 * peak_torque_nm
                    && region(lower.shaft_speed_radps) == region(node.shaft_speed_radps)
                {
                    let step = Requirement::NonDecreasing { from: lower, to: node, in_speed: true };
                    visit(step, values[j] - before_values[j]);
                }
            }
        }
    }
}

/// The loss of a model with `coefficients` per region at every node of `columns`.
fn losses_on(
    columns: &[Vec<Vec<Node>>],
    basis: &LossBasis,
    regions: Regions,
    coefficients: &[f64],
) -> Vec<Vec<Vec<f64>>> {
    let p = basis.len();
    columns
        .iter()
        .map(|quadrants| {
            quadrants
                .iter()
                .map(|column| {
                    column
                        .iter()
                        .map(|n| {
                            let r = region_of(regions, n.shaft_speed_radps);
                            basis.loss_w(&coefficients[r * p..(r + 1) * p], n.torque_nm, n.shaft_speed_radps)
                        })
                        .collect()
                })
                .collect()
        })
        .collect()
}

/// The requirements of `shape` on a grid of `speeds` × `torques` (per quadrant) over
/// `domain`, each step within one region of `regions`.
pub(crate) fn requirements(
    shape: Shape,
    domain: &ShapeDomain,
    regions: Regions,
    speeds: usize,
    torques: usize,
) -> Vec<Requirement> {
    if shape == Shape::None {
        return Vec::new();
    }
    let columns = grid_columns(domain, speeds, torques);
    let zeros: Vec<Vec<Vec<f64>>> =
        columns.iter().map(|qs| qs.iter().map(|c| vec![0.0; c.len()]).collect()).collect();
    let mut out = Vec::new();
    visit_requirements(&columns, &zeros, regions, domain.envelope.peak_torque_nm(), |req, _| {
        if shape == Shape::Monotone || matches!(req, Requirement::NonNegative(_)) {
            out.push(req);
        }
    });
    out
}

/// The value of a requirement for a model with `coefficients` per region ([W]: ≥ 0 when met).
pub(crate) fn requirement_value(
    requirement: &Requirement,
    basis: &LossBasis,
    regions: Regions,
    coefficients: &[f64],
) -> f64 {
    let p = basis.len();
    let loss = |n: &Node| {
        let r = region_of(regions, n.shaft_speed_radps);
        basis.loss_w(&coefficients[r * p..(r + 1) * p], n.torque_nm, n.shaft_speed_radps)
    };
    match requirement {
        Requirement::NonNegative(n) => loss(n),
        Requirement::NonDecreasing { from, to, .. } => loss(to) - loss(from),
    }
}

/// The requirement as a row g of the coefficients (g·c ≥ 0), all regions side by side.
pub(crate) fn requirement_row(requirement: &Requirement, basis: &LossBasis, regions: Regions) -> Vec<f64> {
    let p = basis.len();
    let n_regions = match regions {
        Regions::One => 1,
        Regions::Two { .. } => 2,
    };
    let mut row = vec![0.0; p * n_regions];
    let mut add = |n: &Node, sign: f64| {
        let r = region_of(regions, n.shaft_speed_radps);
        for (j, term) in basis.terms.iter().enumerate() {
            row[r * p + j] += sign * term.value(n.torque_nm, n.shaft_speed_radps);
        }
    };
    match requirement {
        Requirement::NonNegative(n) => add(n, 1.0),
        Requirement::NonDecreasing { from, to, .. } => {
            add(to, 1.0);
            add(from, -1.0);
        }
    }
    row
}

/// What a fit's shape constraints certified, measured on the check grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShapeCertificate {
    /// The shape required.
    pub shape: Shape,
    /// `both` or `motoring`.
    pub quadrants: &'static str,
    /// Speeds certified: 0 to this [rad/s].
    pub max_speed_radps: f64,
    /// |T| certified up to the envelope's torque at each speed, at most this [N·m].
    pub peak_torque_nm: f64,
    /// The constraint grid: speeds × torques per quadrant.
    pub grid: [usize; 2],
    /// The check grid: speeds × torques per quadrant.
    pub check_grid: [usize; 2],
    /// The lowest predicted loss on the check grid [W].
    pub min_loss_w: f64,
    /// Where: (torque [N·m], speed [rad/s]).
    pub min_loss_at: (f64, f64),
    /// The largest fall of the loss from one check-grid node to the next in |T| [W]
    /// (0 when it never falls).
    pub max_fall_in_torque_w: f64,
    /// The largest fall from one check-grid node to the next in ω [W].
    pub max_fall_in_speed_w: f64,
    /// Shape constraints active at the solution (holding the fit where the points alone
    /// would break the shape).
    pub active_constraints: usize,
    /// Cutting-plane rounds run (1: the first solve met every requirement of the check grid).
    pub rounds: usize,
    /// Every requirement of the shape met on the check grid (to rounding).
    pub holds: bool,
}

impl ShapeCertificate {
    /// No domain to certify (a map without points): nothing measured, nothing holds.
    pub(crate) fn none(shape: Shape) -> Self {
        Self {
            shape,
            quadrants: "both",
            max_speed_radps: 0.0,
            peak_torque_nm: 0.0,
            grid: [0, 0],
            check_grid: [0, 0],
            min_loss_w: f64::NAN,
            min_loss_at: (0.0, 0.0),
            max_fall_in_torque_w: f64::NAN,
            max_fall_in_speed_w: f64::NAN,
            active_constraints: 0,
            rounds: 0,
            holds: shape == Shape::None,
        }
    }
}

/// Evaluate `coefficients` on the check grid of `domain`: the certificate's measurements and
/// the requirements that fail there (by more than `tolerance_w`).
pub(crate) fn check(
    shape: Shape,
    domain: &ShapeDomain,
    basis: &LossBasis,
    regions: Regions,
    coefficients: &[f64],
    tolerance_w: f64,
    margin_w: f64,
) -> (Measured, Vec<Requirement>) {
    let speeds = (GRID_SPEEDS - 1) * CHECK_REFINEMENT + 1;
    let torques = (GRID_TORQUES - 1) * CHECK_REFINEMENT + 1;
    let columns = grid_columns(domain, speeds, torques);
    let loss = losses_on(&columns, basis, regions, coefficients);
    let mut measured = Measured {
        min_loss_w: f64::INFINITY,
        min_loss_at: (0.0, 0.0),
        max_fall_in_torque_w: 0.0,
        max_fall_in_speed_w: 0.0,
    };
    let mut failing = Vec::new();
    // Every requirement of the strictest shape is measured; only those `shape` asks for fail.
    visit_requirements(&columns, &loss, regions, domain.envelope.peak_torque_nm(), |req, v| match req {
        Requirement::NonNegative(n) => {
            if v < measured.min_loss_w {
                measured.min_loss_w = v;
                measured.min_loss_at = (n.torque_nm, n.shaft_speed_radps);
            }
            if shape != Shape::None && v < margin_w - tolerance_w {
                failing.push(req);
            }
        }
        Requirement::NonDecreasing { in_speed, .. } => {
            let fall = (-v).max(0.0);
            if in_speed {
                measured.max_fall_in_speed_w = measured.max_fall_in_speed_w.max(fall);
            } else {
                measured.max_fall_in_torque_w = measured.max_fall_in_torque_w.max(fall);
            }
            if shape == Shape::Monotone && v < -tolerance_w {
                failing.push(req);
            }
        }
    });
    (measured, failing)
}

/// The measurements of [`check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Measured {
    pub(crate) min_loss_w: f64,
    pub(crate) min_loss_at: (f64, f64),
    pub(crate) max_fall_in_torque_w: f64,
    pub(crate) max_fall_in_speed_w: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn domain(generating: bool) -> ShapeDomain {
        ShapeDomain::new(
            MotorEnvelope::new(vec![0.0, 100.0, 400.0], vec![80.0, 80.0, 20.0]).unwrap(),
            generating,
        )
    }

    #[test]
    fn every_node_lies_under_the_envelope_and_steps_go_up() {
        let d = domain(true);
        let reqs = requirements(Shape::Monotone, &d, Regions::One, 11, 6);
        let inside = |n: &Node| {
            n.shaft_speed_radps >= 0.0
                && n.shaft_speed_radps <= 400.0
                && n.torque_nm.abs()
                    <= d.envelope.torque_at(n.shaft_speed_radps, Interpolation::Linear) * (1.0 + 1e-12)
        };
        let (mut nodes, mut steps) = (0, 0);
        for r in &reqs {
            match r {
                Requirement::NonNegative(n) => {
                    assert!(inside(n), "{n:?}");
                    nodes += 1;
                }
                Requirement::NonDecreasing { from, to, in_speed } => {
                    assert!(inside(from) && inside(to));
                    if *in_speed {
                        assert!(to.shaft_speed_radps > from.shaft_speed_radps);
                        assert!((to.torque_nm - from.torque_nm).abs() < 1e-9);
                    } else {
                        assert!(to.torque_nm.abs() > from.torque_nm.abs());
                        assert!((to.shaft_speed_radps - from.shaft_speed_radps).abs() < 1e-12);
                    }
                    steps += 1;
                }
            }
        }
        assert!(nodes > 2 * 11 * 2 && steps > nodes, "{nodes} nodes, {steps} steps");
        let motoring = requirements(Shape::Nonnegative, &domain(false), Regions::One, 11, 6);
        assert!(motoring.iter().all(|r| matches!(r, Requirement::NonNegative(n) if n.torque_nm >= 0.0)));
    }

    #[test]
    fn a_falling_or_negative_model_fails_the_check_and_a_physical_one_passes() {
        let d = domain(true);
        let basis = LossBasis::thesis(1.0);
        let (m, failing) =
            check(Shape::Monotone, &d, &basis, Regions::One, &[300.0, 0.35, 1.5, 0.0], 1e-9, 0.0);
        assert!(failing.is_empty());
        assert!((m.min_loss_w - 300.0).abs() < 1e-9, "{m:?}");
        // A negative speed term: the loss falls with speed and goes below 0.
        let (m, failing) =
            check(Shape::Monotone, &d, &basis, Regions::One, &[10.0, 0.35, -1.5, 0.0], 1e-9, 0.0);
        assert!(m.min_loss_w < -500.0 && m.max_fall_in_speed_w > 0.0, "{m:?}");
        assert!(failing.iter().any(|r| matches!(r, Requirement::NonNegative(_))));
        assert!(failing.iter().any(|r| matches!(r, Requirement::NonDecreasing { in_speed: true, .. })));
        // Nonnegative only: the fall in speed is measured but does not fail.
        let (_, failing) =
            check(Shape::Nonnegative, &d, &basis, Regions::One, &[1e4, 0.35, -1.5, 0.0], 1e-9, 0.0);
        assert!(failing.is_empty());
    }
}
