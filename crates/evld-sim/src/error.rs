//! The one error type of the simulation crate.

/// Everything that can be wrong with the inputs of a simulation.
///
/// Every variant names the quantity, its value with its unit and the rule it breaks, so
/// that a reader (which knows file, sheet and row) can add where it came from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A scalar parameter is out of its physical range.
    #[error("parameter `{name}` = {} {unit}: {rule}", number_text(*value))]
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
    #[error("{series} sample {index} ({quantity} = {} {unit}): {rule}", number_text(*value))]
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
    /// The driver's discrete PID loop is unstable at the cycle's step with this car.
    #[error(
        "EV Model {model}'s driver is unstable at Δt = {dt_s} s{place} with this car and motor: its loop gains are g·Kp = {kp_per_s:.3} 1/s, g·Ki = {ki_per_s2:.3} 1/s², g·Kd = {kd:.3} (g: acceleration per unit of command; the thesis's drivers have 0.471, 0.471, 0.047 (Model 1) and 0.892, 0.595, 0.030 (Model 2)). Lower the vehicle file's [driver] gains, leave them out for evld's default driver, or pass --gains tune"
    )]
    UnstableDriver {
        /// EV model number (1 or 2).
        model: u8,
        /// The step where the loop is unstable [s].
        dt_s: f64,
        /// Where the cycle first takes that step, in words (empty when not known).
        place: String,
        /// g·Kp [1/s].
        kp_per_s: f64,
        /// g·Ki [1/s²].
        ki_per_s2: f64,
        /// g·Kd [-].
        kd: f64,
    },
    /// The run's energy books do not close: a bug in evld, never a result.
    #[error(
        "internal error: the run's energy books do not close (wheel work {wheel_work_j:.6e} J against kinetic energy change {kinetic_energy_j:.6e} J plus road-load work {road_load_work_j:.6e} J); please report this with the inputs"
    )]
    EnergyBalance {
        /// Σ F·v̄·Δt [J].
        wheel_work_j: f64,
        /// ½·m_tot·(v_end² − v_start²) [J].
        kinetic_energy_j: f64,
        /// Σ F_res·v̄·Δt [J].
        road_load_work_j: f64,
    },
    /// The road load is negative somewhere over the cycle's speeds (negative C_1 or C_2): the
    /// road would push the car.
    #[error(
        "the road load C0 + C1·v + C2·v² = {c0_n} + ({c1_n_per_mps})·v + ({c2_n_per_mps2})·v² N is {force_n:.3} N at {speed_kmh:.1} km/h, inside the cycle's speeds (0 to {max_speed_kmh:.1} km/h): a road load must stay at or above 0 (check the signs of the linear and quadratic coefficients)"
    )]
    NegativeRoadLoad {
        /// C_0 [N].
        c0_n: f64,
        /// C_1 [N/(m/s)].
        c1_n_per_mps: f64,
        /// C_2 [N/(m/s)²].
        c2_n_per_mps2: f64,
        /// The lowest road load [N].
        force_n: f64,
        /// Where it is [km/h].
        speed_kmh: f64,
        /// The cycle's top speed [km/h].
        max_speed_kmh: f64,
    },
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

/// A number for a message: as written for ordinary magnitudes, in exponent form beyond them
/// (1e300, not 301 digits), never more than 17 significant digits.
pub fn number_text(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
