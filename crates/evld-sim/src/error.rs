//! The one error type of the simulation crate.

/// Everything that can be wrong with the inputs of a simulation.
///
/// Every variant names the quantity, its value with its unit and the rule it breaks, so
/// that a reader (which knows file, sheet and row) can add where it came from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A scalar parameter is out of its physical range.
    #[error("parameter `{name}` = {value} {unit}: {rule}")]
    BadParameter {
        /// Parameter name as it appears in the vehicle file.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// Unit of `value`.
        unit: &'static str,
        /// The rule broken, e.g. "must be positive".
        rule: &'static str,
    },
    /// One sample of a series (cycle, envelope or map) breaks a rule.
    #[error("{series} sample {index} ({quantity} = {value} {unit}): {rule}")]
    BadSample {
        /// Which series: "driving cycle", "motor envelope", "efficiency map".
        series: &'static str,
        /// Zero-based sample index in the series.
        index: usize,
        /// The quantity, e.g. "time".
        quantity: &'static str,
        /// The offending value.
        value: f64,
        /// Unit of `value`.
        unit: &'static str,
        /// The rule broken.
        rule: &'static str,
    },
    /// A series is too short or too long.
    #[error("{series}: {count} samples, {rule}")]
    BadLength {
        /// Which series.
        series: &'static str,
        /// Number of samples given.
        count: usize,
        /// The rule broken, e.g. "at least 2 are needed".
        rule: String,
    },
    /// Two map points at the same operating point carry different efficiencies.
    #[error(
        "efficiency map samples {first} and {second} are both at {speed_radps} rad/s, {torque_nm} N·m but give different efficiencies ({first_efficiency_pct} % and {second_efficiency_pct} %)"
    )]
    DuplicatePoint {
        /// Zero-based index of the first occurrence.
        first: usize,
        /// Zero-based index of the second occurrence.
        second: usize,
        /// Shaft speed of both points [rad/s].
        speed_radps: f64,
        /// Torque of both points [N·m].
        torque_nm: f64,
        /// Efficiency of the first point [%].
        first_efficiency_pct: f64,
        /// Efficiency of the second point [%].
        second_efficiency_pct: f64,
    },
    /// The PID tuner failed.
    #[error("PID tuning: {0}")]
    Tuning(String),
    /// The motor cannot turn as fast as the cycle needs.
    #[error(
        "the motor envelope ends at {envelope_max_radps:.1} rad/s but the cycle needs {cycle_max_radps:.1} rad/s at its top speed {cycle_max_speed_mps:.2} m/s (gear ratio / wheel radius = {tau_per_m:.3} 1/m)"
    )]
    EnvelopeTooShort {
        /// Highest speed of the envelope [rad/s].
        envelope_max_radps: f64,
        /// Shaft speed at the cycle's top speed [rad/s].
        cycle_max_radps: f64,
        /// Cycle top speed [m/s].
        cycle_max_speed_mps: f64,
        /// Speed ratio τ = i_gear / r_wheel [1/m].
        tau_per_m: f64,
    },
}
