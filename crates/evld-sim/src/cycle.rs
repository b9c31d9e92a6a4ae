//! Driving cycles: a reference speed against time.

use crate::error::SimError;
use crate::exact::same_bits;
use std::sync::Arc;

/// Largest cycle accepted, in samples: 5·10⁵ is 139 hours at 1 Hz, 14 hours at 10 Hz, and a
/// run of it takes about 300 MB and writes a 150 MB trace.csv (10⁷ took 5.7 GB).
pub const MAX_CYCLE_SAMPLES: usize = 500_000;

/// A validated driving cycle: strictly increasing times, finite non-negative speeds.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveCycle {
    name: String,
    /// Shared with the traces simulated on the cycle (a trace keeps its cycle's samples
    /// without copying them).
    time_s: Arc<[f64]>,
    speed_mps: Arc<[f64]>,
    /// Highest reference speed, found while validating [m/s].
    max_speed_mps: f64,
    /// The time step, when every step of the cycle is the same number [s].
    uniform_step_s: Option<f64>,
    /// The road's grade at each sample, rise over run (0.05 is 5 %), held over the step
    /// that starts there; `None` on a level road.
    grade_frac: Option<Arc<[f64]>>,
}

/// Steepest grade a cycle may carry, rise over run: 100 % (45°) is beyond any public road
/// (the steepest are about 35 %) and keeps sin θ = g/√(1 + g²) well defined.
pub const MAX_GRADE_FRAC: f64 = 1.0;

impl DriveCycle {
    /// Validate and build a cycle. Needs at least 2 samples.
    pub fn new(name: impl Into<String>, time_s: Vec<f64>, speed_mps: Vec<f64>) -> Result<Self, SimError> {
        const SERIES: &str = "driving cycle";
        if time_s.len() != speed_mps.len() {
            return Err(SimError::BadLength {
                series: SERIES,
                count: time_s.len(),
                rule: format!("times but {} speeds", speed_mps.len()),
            });
        }
        if time_s.len() < 2 {
            return Err(SimError::BadLength {
                series: SERIES,
                count: time_s.len(),
                rule: "at least 2 are needed".to_owned(),
            });
        }
        if time_s.len() > MAX_CYCLE_SAMPLES {
            return Err(SimError::BadLength {
                series: SERIES,
                count: time_s.len(),
                rule: format!("at most {MAX_CYCLE_SAMPLES} are accepted"),
            });
        }
        let mut previous = f64::NEG_INFINITY;
        let mut max_speed_mps = 0.0;
        for (index, (&t, &v)) in time_s.iter().zip(&speed_mps).enumerate() {
            let bad = |quantity, value, unit, rule| SimError::BadSample {
                series: SERIES,
                index,
                quantity,
                value,
                unit,
                rule,
            };
            if !t.is_finite() {
                return Err(bad("time", t, "s", "must be a finite number"));
            }
            if t <= previous {
                return Err(bad("time", t, "s", "must be strictly greater than the previous sample's time"));
            }
            previous = t;
            if !v.is_finite() {
                return Err(bad("speed", v, "m/s", "must be a finite number"));
            }
            if v < 0.0 {
                return Err(bad("speed", v, "m/s", "must not be negative"));
            }
            if v > max_speed_mps {
                max_speed_mps = v;
            }
        }
        let first_step_s = time_s[1] - time_s[0];
        let uniform_step_s =
            time_s.windows(2).all(|t| same_bits(t[1] - t[0], first_step_s)).then_some(first_step_s);
        Ok(Self {
            name: name.into(),
            time_s: time_s.into(),
            speed_mps: speed_mps.into(),
            max_speed_mps,
            uniform_step_s,
            grade_frac: None,
        })
    }

    /// The cycle on a road of the given grade at each sample (rise over run, held over the
    /// step that starts at the sample). A grade of 0 everywhere is a level road.
    ///
    /// # Errors
    /// [`SimError::BadLength`] when there is not one grade per sample;
    /// [`SimError::BadSample`] for a grade that is not finite or steeper than
    /// [`MAX_GRADE_FRAC`].
    pub fn with_grade_frac(mut self, grade_frac: Vec<f64>) -> Result<Self, SimError> {
        const SERIES: &str = "driving cycle";
        if grade_frac.len() != self.len() {
            return Err(SimError::BadLength {
                series: "road grade",
                count: grade_frac.len(),
                rule: format!("one per cycle sample is needed (the cycle has {})", self.len()),
            });
        }
        for (index, &g) in grade_frac.iter().enumerate() {
            if !g.is_finite() || g.abs() > MAX_GRADE_FRAC {
                return Err(SimError::BadSample {
                    series: SERIES,
                    index,
                    quantity: "grade",
                    value: g * 100.0,
                    unit: "%",
                    rule: "must be a finite number from -100 to 100 % (rise over run)",
                });
            }
        }
        self.grade_frac = grade_frac.iter().any(|&g| g != 0.0).then(|| grade_frac.into());
        Ok(self)
    }

    /// The road's grade at each sample, rise over run; `None` on a level road.
    pub fn grade_frac(&self) -> Option<&[f64]> {
        self.grade_frac.as_deref()
    }

    /// Name of the cycle (for reports), usually the file stem.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Sample times [s].
    pub fn time_s(&self) -> &[f64] {
        &self.time_s
    }

    /// Reference speeds [m/s].
    pub fn speed_mps(&self) -> &[f64] {
        &self.speed_mps
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Always false: a cycle has at least two samples.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Highest reference speed [m/s].
    pub fn max_speed_mps(&self) -> f64 {
        self.max_speed_mps
    }

    /// The time step t_{k+1} − t_k [s] when it is the same number at every sample (as the
    /// difference of the stored times, to the bit, as in a cycle sampled at 1 Hz); `None`
    /// when the steps vary.
    pub fn uniform_step_s(&self) -> Option<f64> {
        self.uniform_step_s
    }

    /// Duration from first to last sample [s].
    pub fn duration_s(&self) -> f64 {
        self.time_s[self.time_s.len() - 1] - self.time_s[0]
    }

    /// Distance of the reference, trapezoid rule [m].
    pub fn distance_m(&self) -> f64 {
        self.time_s
            .windows(2)
            .zip(self.speed_mps.windows(2))
            .map(|(t, v)| 0.5 * (v[0] + v[1]) * (t[1] - t[0]))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_time_not_increasing_and_negative_speed() {
        let e = DriveCycle::new("c", vec![0.0, 1.0, 1.0], vec![0.0, 1.0, 2.0]).unwrap_err();
        assert!(e.to_string().contains("sample 2 (time = 1 s): must be strictly greater"), "{e}");
        let e = DriveCycle::new("c", vec![0.0, 1.0], vec![0.0, -1.0]).unwrap_err();
        assert!(e.to_string().contains("must not be negative"), "{e}");
        let e = DriveCycle::new("c", vec![0.0], vec![0.0]).unwrap_err();
        assert!(e.to_string().contains("at least 2"), "{e}");
        let e = DriveCycle::new("c", vec![0.0, f64::NAN], vec![0.0, 0.0]).unwrap_err();
        assert!(e.to_string().contains("finite"), "{e}");
    }

    #[test]
    fn distance_is_trapezoidal() {
        let c = DriveCycle::new("c", vec![0.0, 10.0, 20.0], vec![0.0, 10.0, 10.0]).unwrap();
        assert!((c.distance_m() - 150.0).abs() < 1e-12);
        assert!((c.duration_s() - 20.0).abs() < 1e-12);
    }

    #[test]
    fn a_step_is_uniform_only_when_every_step_is_the_same_number() {
        let seconds = |n: usize| (0..n).map(|k| k as f64).collect::<Vec<_>>();
        let c = DriveCycle::new("c", seconds(1801), vec![0.0; 1801]).unwrap();
        assert_eq!(c.uniform_step_s(), Some(1.0));
        let mut t = seconds(5);
        t[3] = f64::from_bits(3.0_f64.to_bits() + 1);
        assert_eq!(DriveCycle::new("c", t, vec![0.0; 5]).unwrap().uniform_step_s(), None);
        let c = DriveCycle::new("c", vec![0.0, 10.0, 20.0], vec![0.0; 3]).unwrap();
        assert_eq!(c.uniform_step_s(), Some(10.0));
    }
}
