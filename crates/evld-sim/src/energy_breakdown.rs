//! Where a run's energy went over the cycle: the battery's, the motor shaft's and each loss
//! term's, as sums of the trace's records.

use crate::trace::{SimTrace, StepRecord};

/// A run's energies [J], each Σ x_k·(t_{k+1} − t_k) over the trace's records (the
/// summary's rectangle rule).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyBreakdown {
    /// Wheel work while driving, Σ max(F·v̄, 0)·Δt [J].
    pub wheel_traction_j: f64,
    /// Wheel work while braking, Σ −min(F·v̄, 0)·Δt (a magnitude) [J].
    pub wheel_braking_j: f64,
    /// Net mechanical work at the motor shaft, Σ T·ω·Δt [J].
    pub shaft_work_j: f64,
    /// Shaft work while motoring, Σ max(T·ω, 0)·Δt [J].
    pub motoring_shaft_j: f64,
    /// Shaft work while generating, Σ −min(T·ω, 0)·Δt (a magnitude) [J].
    pub generating_shaft_j: f64,
    /// The motor's loss while motoring (T·ω > 0) [J].
    pub motoring_loss_j: f64,
    /// The motor's loss while generating (T·ω < 0) [J].
    pub generating_loss_j: f64,
    /// The motor's loss while no mechanical power flows (T·ω = 0: standing, or coasting at
    /// zero torque; the base loss runs on) [J].
    pub idle_loss_j: f64,
    /// Base loss [J].
    pub base_loss_j: f64,
    /// Copper loss [J].
    pub copper_loss_j: f64,
    /// Iron loss [J].
    pub iron_loss_j: f64,
    /// Windage loss [J].
    pub windage_loss_j: f64,
    /// Loss not split into those terms [J].
    pub other_loss_j: f64,
    /// Energy drawn from the battery, Σ max(P_batt, 0)·Δt [J].
    pub battery_drawn_j: f64,
    /// Energy returned to the battery, Σ −min(P_batt, 0)·Δt (a magnitude) [J].
    pub battery_regenerated_j: f64,
    /// The accessory load's energy, P_acc·Σ Δt (inside the battery's terminal energy) [J].
    pub accessory_j: f64,
    /// The road load's work, Σ F_res·v̄·Δt, the grade's included [J]: the least energy any
    /// drive of this car over this trace needs (a lossless drive with full regeneration).
    pub road_load_j: f64,
    /// The grade's part of the road load's work, Σ m·g·sin θ·v̄·Δt = m·g·Δh with Δh the
    /// climb over the distance driven (negative for a net descent) [J].
    pub grade_j: f64,
    /// Braking work the friction brakes took, Σ F_friction·v̄·Δt [J].
    pub friction_brake_j: f64,
    /// The battery's internal (resistive) loss, Σ R·I²·Δt [J].
    pub battery_internal_loss_j: f64,
}

/// A shaft power that is neither motoring (> 0) nor generating (< 0): 0, or NaN.
fn neither_motoring_nor_generating(power_w: f64) -> bool {
    !matches!(power_w.partial_cmp(&0.0), Some(std::cmp::Ordering::Greater | std::cmp::Ordering::Less))
}

impl EnergyBreakdown {
    /// The breakdown of `trace`.
    pub fn of(trace: &SimTrace) -> Self {
        let accessory_w = trace.equipment().accessory_power_w;
        let resistance_ohm = trace.battery().internal_resistance_ohm;
        // Every term through the run's one integrator, in one pass (SimTrace::integrals).
        let when = |on: bool, w: f64| if on { w } else { 0.0 };
        let [
            accessory_j,
            road_load_j,
            grade_j,
            friction_brake_j,
            battery_internal_loss_j,
            wheel_traction_j,
            wheel_braking_j,
            shaft_work_j,
            motoring_shaft_j,
            motoring_loss_j,
            generating_shaft_j,
            generating_loss_j,
            idle_loss_j,
            base_loss_j,
            copper_loss_j,
            iron_loss_j,
            windage_loss_j,
            other_loss_j,
            battery_drawn_j,
            battery_regenerated_j,
        ] = trace.integrals(|r: &StepRecord| {
            let (v, p) = (r.step_mean_speed_mps, r.mechanical_power_w);
            let wheel_w = r.applied_force_n * v;
            let (motoring, generating) = (p > 0.0, p < 0.0);
            [
                accessory_w,
                r.road_load_n * v,
                r.grade_force_n * v,
                r.friction_brake_force_n * v,
                resistance_ohm * r.battery_current_a * r.battery_current_a,
                wheel_w.max(0.0),
                wheel_w.min(0.0),
                p,
                when(motoring, p),
                when(motoring, r.losses.total_w),
                when(generating, p),
                when(generating, r.losses.total_w),
                when(neither_motoring_nor_generating(p), r.losses.total_w),
                r.losses.base_w,
                r.losses.copper_w,
                r.losses.iron_w,
                r.losses.windage_w,
                r.losses.other_w,
                r.battery_power_w.max(0.0),
                r.battery_power_w.min(0.0),
            ]
        });
        // The braking, generating and regenerated terms are magnitudes (0 − x: never −0).
        Self {
            accessory_j,
            road_load_j,
            grade_j,
            friction_brake_j,
            battery_internal_loss_j,
            wheel_traction_j,
            wheel_braking_j: 0.0 - wheel_braking_j,
            shaft_work_j,
            motoring_shaft_j,
            motoring_loss_j,
            generating_shaft_j: 0.0 - generating_shaft_j,
            generating_loss_j,
            idle_loss_j,
            base_loss_j,
            copper_loss_j,
            iron_loss_j,
            windage_loss_j,
            other_loss_j,
            battery_drawn_j,
            battery_regenerated_j: 0.0 - battery_regenerated_j,
        }
    }

    /// The net battery energy at its terminals, drawn − regenerated [J].
    pub fn battery_net_j(&self) -> f64 {
        self.battery_drawn_j - self.battery_regenerated_j
    }

    /// The net energy drawn from the cells: the terminal energy plus the battery's internal
    /// loss, Σ V_oc·I·Δt [J].
    pub fn cells_net_j(&self) -> f64 {
        self.battery_net_j() + self.battery_internal_loss_j
    }

    /// The transmission's loss: shaft work beyond the wheels' while driving, wheel work
    /// beyond the shaft's while braking [J].
    pub fn transmission_loss_j(&self) -> f64 {
        (self.motoring_shaft_j - self.wheel_traction_j) + (self.wheel_braking_j - self.generating_shaft_j)
    }

    /// The motor's efficiency over the cycle while motoring: shaft work out over electrical
    /// energy in, Σ T·ω / Σ (T·ω + P_loss) over the motoring steps (`None` without any).
    pub fn motoring_efficiency_frac(&self) -> Option<f64> {
        let input = self.motoring_shaft_j + self.motoring_loss_j;
        (self.motoring_shaft_j > 0.0 && input > 0.0).then(|| self.motoring_shaft_j / input)
    }

    /// The motor's efficiency over the cycle while generating: electrical energy out over
    /// shaft work in, Σ (|T·ω| − P_loss) / Σ |T·ω| over the generating steps (`None`
    /// without any).
    pub fn generating_efficiency_frac(&self) -> Option<f64> {
        (self.generating_shaft_j > 0.0)
            .then(|| (self.generating_shaft_j - self.generating_loss_j) / self.generating_shaft_j)
    }

    /// The motor's losses, all terms [J].
    pub fn loss_j(&self) -> f64 {
        self.base_loss_j + self.copper_loss_j + self.iron_loss_j + self.windage_loss_j + self.other_loss_j
    }
}
