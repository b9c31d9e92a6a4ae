//! The motor and battery pass over a run: losses, efficiency, battery power and current at
//! every sample, the state of charge, and the run's summary. It reads the dynamics and
//! never feeds back into them, so it runs after them as a pass of independent samples.
// The lane code is inlined into pulp's target-feature dispatch, or it is not vectorised.
#![allow(clippy::inline_always)]

use crate::powertrain::Powertrain;
use crate::summary::{SampleFacts, Summary, SummaryBuilder};
use crate::trace::{LIMIT_BITS, Limit, TraceColumns};

/// Samples per lane block. The lane arrays, not the machine's vector width, fix the order
/// of every sum, so the summary has the same bits on every CPU.
const LANES: usize = 4;

/// Losses, efficiency, battery power and current, state of charge and the summary of the
/// samples in `columns` (speed and applied force filled in by the dynamics).
pub(crate) fn motor_and_battery(
    pt: &Powertrain,
    time: &[f64],
    reference: &[f64],
    columns: &mut TraceColumns,
) -> Summary {
    let unit_iron_exponent = pt.losses.iron_exponent.to_bits() == 1.0_f64.to_bits();
    let losses_grow_with_speed = pt.losses.k_i >= 0.0 && pt.losses.k_w >= 0.0;
    if unit_iron_exponent && losses_grow_with_speed && pt.battery.internal_resistance_ohm > 0.0 {
        pulp::Arch::new().dispatch(LanePass { pt, time, reference, columns })
    } else {
        // ω^i with i ≠ 1 is a libm call per sample, R = 0 a different battery formula, and
        // a negative K_I or K_W puts the largest iron or windage loss elsewhere than at the
        // top speed: one sample at a time through the powertrain's own functions.
        sample_by_sample(pt, time, reference, columns)
    }
}

/// [`motor_and_battery`] one sample at a time.
fn sample_by_sample(pt: &Powertrain, time: &[f64], reference: &[f64], columns: &mut TraceColumns) -> Summary {
    let n = time.len().min(reference.len()).min(columns.speed_mps.len());
    let c = pt.choices();
    let mut summary = SummaryBuilder::new(&pt.battery);
    let mut soc_frac = pt.battery.initial_soc_frac;
    for k in 0..n {
        let speed_mps = columns.speed_mps[k];
        let has_next = k + 1 < n;
        let dt_s = if has_next { time[k + 1] - time[k] } else { 0.0 };
        let shaft_speed_radps = pt.shaft_speed_radps(c, speed_mps);
        let applied_force_n = columns.applied_force_n[k];
        let torque_nm = pt.torque_nm(c, applied_force_n);
        let motor_state = pt.motor_state(c, speed_mps, shaft_speed_radps, torque_nm);
        columns.soc_frac[k] = soc_frac;
        summary.add(
            &SampleFacts {
                time_s: time[k],
                speed_mps,
                next_speed_mps: has_next.then(|| columns.speed_mps[k + 1]),
                dt_s,
                speed_error_mps: reference[k] - speed_mps,
                applied_force_n,
                torque_nm,
                limit: Limit::from_bits(columns.flags[k]),
                soc_frac,
            },
            &motor_state,
        );
        soc_frac -= motor_state.draw.current_a * dt_s * pt.inverse_charge_per_as;
    }
    summary.finish()
}

/// The lane pass, compiled for the CPU's vector extensions by pulp's runtime dispatch.
struct LanePass<'a> {
    pt: &'a Powertrain,
    time: &'a [f64],
    reference: &'a [f64],
    columns: &'a mut TraceColumns,
}

impl pulp::WithSimd for LanePass<'_> {
    type Output = Summary;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Summary {
        if self.pt.choices().thesis {
            lane_pass::<true>(self.pt, self.time, self.reference, self.columns)
        } else {
            lane_pass::<false>(self.pt, self.time, self.reference, self.columns)
        }
    }
}

/// The run's constants the lane pass reads.
#[derive(Clone, Copy)]
struct Constants {
    tau_per_m: f64,
    max_shaft_radps: f64,
    inverse_tau_eta: f64,
    eta_over_tau: f64,
    p_base_w: f64,
    k_t: f64,
    k_i: f64,
    k_w: f64,
    voltage_squared: f64,
    four_resistance: f64,
    voltage_v: f64,
    max_power_current_a: f64,
    inverse_charge_per_as: f64,
}

/// The maxima and sums of the summary, one of each per lane. The largest torque, iron loss
/// and windage loss are not among them: each is a non-decreasing function of a maximum the
/// lanes keep (the force's or the speed's), so it is that function of that maximum, to the
/// bit.
struct Lanes {
    max: [[f64; LANES]; MAXIMA],
    sum: [[f64; LANES]; SUMS],
}

const MAXIMA: usize = 8;
const SUMS: usize = 5;
// Indices into `Lanes::max` and `Lanes::sum`.
const SPEED: usize = 0;
const PID_ERROR: usize = 1;
const EFFICIENCY: usize = 2;
const FORCE: usize = 3;
const BATTERY_POWER: usize = 4;
const MOTOR_POWER: usize = 5;
const COPPER: usize = 6;
const TOTAL_LOSS: usize = 7;
const BATTERY_ENERGY: usize = 0;
const NEGATIVE_REGEN: usize = 1;
const LOSS_ENERGY: usize = 2;
const DISTANCE: usize = 3;
const SQUARED_ERROR: usize = 4;

impl Lanes {
    /// A block of samples into the lanes (the first `len` lanes of it), with the summary's
    /// own operations: a plain comparison for each maximum (a trace holds finite numbers),
    /// x·Δt for each energy.
    ///
    /// By value: the accumulators then stay values in the loop (a read-compare-write through
    /// a reference is compiled to masked stores, whose reloads stall on store forwarding).
    #[inline(always)]
    fn with(mut self, x: &Block, len: usize) -> Self {
        let values = [
            &x.speed_mps,
            &x.speed_error_mps,
            &x.efficiency_frac,
            &x.applied_force_n,
            &x.battery_power_w,
            &x.mechanical_power_w,
            &x.copper_w,
            &x.total_w,
        ];
        let terms = [
            lanes(|l| x.battery_power_w[l] * x.dt_s[l]),
            lanes(|l| x.battery_power_w[l].min(0.0) * x.dt_s[l]),
            lanes(|l| x.total_w[l] * x.dt_s[l]),
            x.distance_m,
            lanes(|l| if x.unlimited[l] { x.speed_error_mps[l] * x.speed_error_mps[l] } else { 0.0 }),
        ];
        if len >= LANES {
            for (m, value) in self.max.iter_mut().zip(values) {
                *m = lanes(|l| if value[l] > m[l] { value[l] } else { m[l] });
            }
            for (s, term) in self.sum.iter_mut().zip(terms) {
                *s = lanes(|l| s[l] + term[l]);
            }
        } else {
            for l in 0..len {
                for (m, value) in self.max.iter_mut().zip(values) {
                    if value[l] > m[l] {
                        m[l] = value[l];
                    }
                }
                for (s, term) in self.sum.iter_mut().zip(terms) {
                    s[l] += term[l];
                }
            }
        }
        self
    }

    fn max_of(&self, which: usize, start: f64) -> f64 {
        self.max[which].iter().fold(start, |m, &x| if x > m { x } else { m })
    }

    fn sum_of(&self, which: usize) -> f64 {
        let s = &self.sum[which];
        (s[0] + s[1]) + (s[2] + s[3])
    }
}

/// One value per lane.
type Lane = [f64; LANES];

#[inline(always)]
fn lanes(f: impl FnMut(usize) -> f64) -> Lane {
    std::array::from_fn(f)
}

/// A block of samples' motor and battery quantities, as the powertrain computes them.
struct Block {
    speed_mps: Lane,
    speed_error_mps: Lane,
    applied_force_n: Lane,
    dt_s: Lane,
    distance_m: Lane,
    mechanical_power_w: Lane,
    copper_w: Lane,
    total_w: Lane,
    /// 0 where no power flows (the summary's reading of "no efficiency").
    efficiency_frac: Lane,
    battery_power_w: Lane,
    soc_decrement_frac: Lane,
    /// No limit flagged: the sample counts in the RMS tracking error.
    unlimited: [bool; LANES],
}

/// The powertrain's [`Powertrain::shaft_speed_radps`], [`Powertrain::torque_nm`] and
/// [`Powertrain::motor_state`] for i = 1, K_I, K_W ≥ 0 and R > 0 on a block of samples, one
/// array operation per step so that the lanes vectorise: the same operations in the same
/// order as the powertrain's, so the same bits.
#[inline(always)]
fn block<const THESIS: bool>(
    c: &Constants,
    speed_mps: &Lane,
    next_speed_mps: &Lane,
    applied_force_n: &Lane,
    dt_s: &Lane,
    reference_mps: &Lane,
    flags: &[u8; LANES],
) -> Block {
    let w = lanes(|l| speed_mps[l] * c.tau_per_m);
    let w = if THESIS { lanes(|l| w[l].clamp(0.0, c.max_shaft_radps)) } else { w };
    let torque_nm = lanes(|l| {
        let f = applied_force_n[l];
        if THESIS || f >= 0.0 { f * c.inverse_tau_eta } else { f * c.eta_over_tau }
    });
    let turning: [bool; LANES] =
        std::array::from_fn(
            |l| {
                if THESIS { speed_mps[l] > 0.0 } else { w[l] > 0.0 || torque_nm[l].abs() > 0.0 }
            },
        );
    let aw = lanes(|l| w[l].abs());
    let copper = lanes(|l| c.k_t * torque_nm[l] * torque_nm[l]);
    let iron = lanes(|l| c.k_i * aw[l]);
    let windage = lanes(|l| c.k_w * aw[l] * aw[l] * aw[l]);
    let total = lanes(|l| c.p_base_w + copper[l] + iron[l] + windage[l]);
    let copper_w = lanes(|l| if turning[l] { copper[l] } else { 0.0 });
    let total_w = lanes(|l| if turning[l] { total[l] } else { 0.0 });
    let mechanical_power_w = lanes(|l| torque_nm[l] * w[l]);
    let p = lanes(|l| mechanical_power_w[l].abs());
    let generating: [bool; LANES] = std::array::from_fn(|l| !THESIS && mechanical_power_w[l] < 0.0);
    let q = lanes(|l| {
        let numerator = if generating[l] { p[l] - total_w[l] } else { p[l] };
        let denominator = if generating[l] { p[l] } else { p[l] + total_w[l] };
        numerator / denominator
    });
    let efficiency_frac = lanes(|l| {
        let q = if generating[l] { q[l].max(0.0) } else { q[l] };
        if p[l] > 0.0 { q } else { 0.0 }
    });
    let battery_power_w = lanes(|l| mechanical_power_w[l] + total_w[l]);
    let discriminant = lanes(|l| c.voltage_squared - c.four_resistance * battery_power_w[l]);
    let root = lanes(|l| discriminant[l].max(0.0).sqrt());
    let current_a = lanes(|l| {
        let i = 2.0 * battery_power_w[l] / (c.voltage_v + root[l]);
        if discriminant[l] < 0.0 { c.max_power_current_a } else { i }
    });
    Block {
        speed_mps: *speed_mps,
        speed_error_mps: lanes(|l| reference_mps[l] - speed_mps[l]),
        applied_force_n: *applied_force_n,
        dt_s: *dt_s,
        distance_m: lanes(|l| 0.5 * (speed_mps[l] + next_speed_mps[l]) * dt_s[l]),
        mechanical_power_w,
        copper_w,
        total_w,
        efficiency_frac,
        battery_power_w,
        soc_decrement_frac: lanes(|l| current_a[l] * dt_s[l] * c.inverse_charge_per_as),
        unlimited: std::array::from_fn(|l| flags[l] & LIMIT_BITS == 0),
    }
}

#[inline(always)]
fn lane_pass<const THESIS: bool>(
    pt: &Powertrain,
    time: &[f64],
    reference: &[f64],
    columns: &mut TraceColumns,
) -> Summary {
    let n = time.len().min(reference.len()).min(columns.speed_mps.len());
    let battery = &pt.battery;
    let r = battery.internal_resistance_ohm;
    let v = battery.open_circuit_voltage_v;
    let c = Constants {
        tau_per_m: pt.tau_per_m,
        max_shaft_radps: pt.max_shaft_radps,
        inverse_tau_eta: pt.inverse_tau_eta,
        eta_over_tau: pt.eta_over_tau,
        p_base_w: pt.losses.p_base_w,
        k_t: pt.losses.k_t,
        k_i: pt.losses.k_i,
        k_w: pt.losses.k_w,
        voltage_squared: v * v,
        four_resistance: 4.0 * r,
        voltage_v: v,
        max_power_current_a: v / (2.0 * r),
        inverse_charge_per_as: pt.inverse_charge_per_as,
    };
    let speed = &columns.speed_mps[..n];
    let force = &columns.applied_force_n[..n];
    let soc_col = &mut columns.soc_frac[..n];
    let time = &time[..n];
    let reference = &reference[..n];
    let mut acc = Lanes { max: [[0.0; LANES]; MAXIMA], sum: [[0.0; LANES]; SUMS] };
    acc.max[PID_ERROR] = [f64::NEG_INFINITY; LANES];
    // Whole blocks of samples that all have a next sample.
    let blocks = n.saturating_sub(1) / LANES;
    let flags = &columns.flags[..n];
    for b in 0..blocks {
        let k0 = b * LANES;
        let (Some(v0), Some(v1), Some(f), Some(t0), Some(t1), Some(rf), Some(fl), Some(soc)) = (
            speed.get(k0..k0 + LANES),
            speed.get(k0 + 1..k0 + 1 + LANES),
            force.get(k0..k0 + LANES),
            time.get(k0..k0 + LANES),
            time.get(k0 + 1..k0 + 1 + LANES),
            reference.get(k0..k0 + LANES),
            flags.get(k0..k0 + LANES),
            soc_col.get_mut(k0..k0 + LANES),
        ) else {
            break;
        };
        let lane = |x: &[f64]| lanes(|l| x[l]);
        let dt = lanes(|l| t1[l] - t0[l]);
        let fl: [u8; LANES] = std::array::from_fn(|l| fl[l]);
        let x = block::<THESIS>(&c, &lane(v0), &lane(v1), &lane(f), &dt, &lane(rf), &fl);
        acc = acc.with(&x, LANES);
        soc.copy_from_slice(&x.soc_decrement_frac);
    }
    // The rest (at most LANES samples, the last one without a next sample or a duration),
    // in lanes 0, 1, … in order.
    let start = blocks * LANES;
    let len = n - start;
    let pick = |k: usize, x: &[f64]| x.get(k).copied().unwrap_or(0.0);
    let has_next = |l: usize| start + l + 1 < n;
    let v0 = lanes(|l| pick(start + l, speed));
    let v1 = lanes(|l| if has_next(l) { pick(start + l + 1, speed) } else { v0[l] });
    let dt = lanes(|l| if has_next(l) { pick(start + l + 1, time) - pick(start + l, time) } else { 0.0 });
    let f = lanes(|l| pick(start + l, force));
    let rf = lanes(|l| pick(start + l, reference));
    let fl: [u8; LANES] = std::array::from_fn(|l| flags.get(start + l).copied().unwrap_or(0));
    let x = block::<THESIS>(&c, &v0, &v1, &f, &dt, &rf, &fl);
    acc = acc.with(&x, len);
    for (slot, d) in soc_col.iter_mut().skip(start).zip(x.soc_decrement_frac) {
        *slot = d;
    }
    // The state of charge at the start of each sample, from the decrements: per block of
    // LANES samples, the block's partial sums (independent of the blocks before) taken
    // from the running value, so that the running sum is one subtraction a block.
    let mut soc_frac = battery.initial_soc_frac;
    let mut blocks_of_soc = soc_col.chunks_exact_mut(LANES);
    for chunk in &mut blocks_of_soc {
        let d: Lane = lanes(|l| chunk[l]);
        let before = [0.0, d[0], d[0] + d[1], (d[0] + d[1]) + d[2]];
        for (slot, b) in chunk.iter_mut().zip(before) {
            *slot = soc_frac - b;
        }
        soc_frac -= before[3] + d[3];
    }
    for slot in blocks_of_soc.into_remainder() {
        let d = *slot;
        *slot = soc_frac;
        soc_frac -= d;
    }
    // The torque T(F) = F/(τ·η) for F ≥ 0 and the losses K_I·ω and K_W·ω³ (K ≥ 0) are
    // non-decreasing, as is their rounding, and ω(v) with them; a sample that does not turn
    // has none, and the top speed's sample turns unless every speed is 0.
    let c = pt.choices();
    let (max_speed_mps, max_force_n) = (acc.max_of(SPEED, 0.0), acc.max_of(FORCE, 0.0));
    let top = pt.losses.breakdown(0.0, pt.shaft_speed_radps(c, max_speed_mps));
    let mut summary = SummaryBuilder::new(battery);
    summary.set_limits(time, flags, acc.sum_of(SQUARED_ERROR));
    summary.set_from_lanes(
        [
            max_speed_mps,
            acc.max_of(PID_ERROR, f64::NEG_INFINITY),
            acc.max_of(EFFICIENCY, 0.0),
            max_force_n,
            pt.torque_nm(c, max_force_n),
            acc.max_of(BATTERY_POWER, 0.0),
            acc.max_of(MOTOR_POWER, 0.0),
            acc.max_of(COPPER, 0.0),
            top.iron_w,
            top.windage_w,
            acc.max_of(TOTAL_LOSS, 0.0),
        ],
        [
            acc.sum_of(BATTERY_ENERGY),
            -acc.sum_of(NEGATIVE_REGEN),
            acc.sum_of(LOSS_ENERGY),
            acc.sum_of(DISTANCE),
        ],
        soc_col.last().copied(),
    );
    summary.finish()
}
