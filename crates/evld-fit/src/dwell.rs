//! Cycle weighting: how long a simulated cycle dwells near each map point.

use crate::sem::LossMap;
use evld_sim::SimTrace;
use evld_sim::exact::is_zero;

/// Weight per loss-map point: (time the trace spends nearest to the point [s] + one step) /
/// total, with nearness measured in speed and torque normalised by the map's ranges. Points
/// in the same quadrant as the step's torque compete; steps without torque are not counted.
/// The "+ one step" (1 s) keeps unvisited points in the fit with a small weight, so the
/// problem stays identifiable.
pub fn cycle_dwell_weights(loss_map: &LossMap, trace: &SimTrace) -> Vec<f64> {
    let n = loss_map.points.len();
    let mut dwell = vec![1.0; n];
    if n == 0 {
        return dwell;
    }
    let w_range = loss_map.points.iter().map(|p| p.shaft_speed_radps).fold(0.0, f64::max).max(1e-9);
    let t_range = loss_map.points.iter().map(|p| p.torque_nm.abs()).fold(0.0, f64::max).max(1e-9);
    for (step, dt) in trace.steps().zip(trace.step_durations_s()) {
        if is_zero(step.torque_nm) || dt <= 0.0 {
            continue;
        }
        let (w, t) = (step.shaft_speed_radps / w_range, step.torque_nm / t_range);
        let nearest = loss_map
            .points
            .iter()
            .enumerate()
            .filter(|(_, p)| (p.torque_nm > 0.0) == (step.torque_nm > 0.0))
            .map(|(i, p)| {
                let dw = p.shaft_speed_radps / w_range - w;
                let dtq = p.torque_nm / t_range - t;
                (i, dw * dw + dtq * dtq)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, _)) = nearest {
            dwell[i] += dt;
        }
    }
    let total: f64 = dwell.iter().sum();
    dwell.iter().map(|d| d / total).collect()
}
