//! The fitted model as FASTSim's electric machine takes it: efficiency against output-power
//! fraction. For FASTSim 2 (fastsim-core's `RustVehicle`, as in FASTSim 2.1): `mc_max_kw`
//! (peak output power), `mc_pwr_out_perc` (output power over peak, as fractions despite the
//! name) and `mc_eff_map` (efficiency at each), written as a YAML fragment of a vehicle file.

use super::ExportHeader;
use evld_fit::FitModel;
use evld_fit::FittedLosses;
use std::fmt::Write as _;

/// FASTSim's own breakpoints of `mc_pwr_out_perc`.
pub const FASTSIM_POWER_FRACTIONS: [f64; 11] = [0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0];

/// Speeds the envelope-weighted efficiency averages over.
const SPEEDS: u32 = 200;

/// How each power fraction's efficiency is averaged.
#[derive(Debug, Clone, PartialEq)]
pub enum FastsimAveraging {
    /// Over the envelope's speeds, each alike ([`fastsim`]).
    Envelope,
    /// Over the operating points a simulation visits ([`fastsim_by_use`]).
    Use {
        /// What was simulated, for the file's header (e.g. `thesis city car on wltc_class3b`).
        run: String,
    },
}

/// FASTSim's motor fields.
#[derive(Debug, Clone, PartialEq)]
pub struct FastsimMotor {
    /// Peak output power [kW]: the envelope's largest T·ω.
    pub mc_max_kw: f64,
    /// Output power fractions.
    pub mc_pwr_out_perc: Vec<f64>,
    /// Efficiency at each fraction.
    pub mc_eff_map: Vec<f64>,
    /// How it was averaged.
    pub weighting: FastsimAveraging,
    /// Fractions whose bin no operating point reached (their envelope-weighted value).
    pub unvisited: Vec<f64>,
    /// With use weighting, one curve per direction for FASTSim 3, which looks the efficiency
    /// up at the signed power fraction: (driving, regenerating), each at every fraction.
    pub by_direction: Option<(Vec<f64>, Vec<f64>)>,
}

/// The envelope-weighted efficiency of `losses` at each of FASTSim's power fractions f:
/// with P = f·P_max, η(f) = P/(P + mean_k L(P/ω_k, ω_k)) over the speeds ω_k = k·ω_max/200
/// (k = 1…200) and the envelope's own speeds at which the envelope can give P
/// (P/ω_k ≤ T_env(ω_k)), each alike (full power at the envelope points that reach it); at f = 0,
/// where the efficiency of no output is 0 and FASTSim would divide by it, the value at
/// f = 0.01.
///
/// # Errors
/// When the model's envelope is not a valid envelope.
pub fn fastsim(model: &FitModel, losses: &FittedLosses) -> Result<FastsimMotor, String> {
    let envelope = model.motor_envelope().map_err(|e| e.to_string())?;
    let top = envelope.max_speed_radps();
    let peak_w = envelope
        .shaft_speed_radps()
        .iter()
        .zip(envelope.max_torque_nm())
        .map(|(w, t)| w * t)
        .fold(0.0, f64::max);
    // The sampled speeds and the envelope's own points, so that full power, reached at an
    // envelope point, is among them.
    let mut speeds: Vec<f64> = (1..=SPEEDS).map(|k| top * f64::from(k) / f64::from(SPEEDS)).collect();
    speeds.extend(envelope.shaft_speed_radps().iter().copied().filter(|&w| w > 0.0));
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let efficiency_at = |fraction: f64| {
        let power_w = fraction * peak_w;
        let (mut sum, mut n) = (0.0, 0_u32);
        for &w in &speeds {
            let torque = power_w / w;
            if envelope.contains(torque, w) {
                sum += losses.loss_w(torque, w);
                n += 1;
            }
        }
        if n == 0 { f64::NAN } else { power_w / (power_w + sum / f64::from(n)) }
    };
    let mc_eff_map: Vec<f64> =
        FASTSIM_POWER_FRACTIONS.iter().map(|&f| efficiency_at(if f > 0.0 { f } else { 0.01 })).collect();
    if let Some(bad) = mc_eff_map.iter().find(|e| !(e.is_finite() && **e > 0.0 && **e <= 1.0)) {
        return Err(format!("an efficiency of the FASTSim curve is {bad}, not in (0, 1]"));
    }
    Ok(FastsimMotor {
        mc_max_kw: peak_w / 1000.0,
        mc_pwr_out_perc: FASTSIM_POWER_FRACTIONS.to_vec(),
        mc_eff_map,
        weighting: FastsimAveraging::Envelope,
        unvisited: Vec::new(),
        by_direction: None,
    })
}

/// The one efficiency η of a bin whose samples drive `driving_j` and regenerate `regen_j`
/// [J of shaft work] with a loss of `loss_j` [J], such that FASTSim's books — driving loss
/// E_d·(1/η − 1), regenerating loss E_r·(1 − η) — give the same loss: the root in (0, 1] of
/// E_r·η² + (E_d − E_r + L)·η − E_d = 0. A bin only regenerated in, whose loss exceeds its
/// braking work, has no such root: it takes E_r/(E_r + L).
fn bin_efficiency(driving_j: f64, regen_j: f64, loss_j: f64) -> f64 {
    if regen_j <= 0.0 {
        return driving_j / (driving_j + loss_j);
    }
    if driving_j <= 0.0 {
        let eta = 1.0 - loss_j / regen_j;
        return if eta > 0.0 { eta } else { regen_j / (regen_j + loss_j) };
    }
    let b = driving_j - regen_j + loss_j;
    (-b + (b * b + 4.0 * regen_j * driving_j).sqrt()) / (2.0 * regen_j)
}

/// The curve with |f|/η strictly increasing in |f|, as FASTSim 3 needs to invert it (the input
/// power at an output): from full power down, an efficiency below η_{i+1}·f_i/f_{i+1} — a
/// low-power bin where the loss is most of the power — is raised to just above it. Bins of
/// little energy; the first (f = 0) is left as it is.
fn invertible(mut curve: Vec<f64>) -> Vec<f64> {
    let f = FASTSIM_POWER_FRACTIONS;
    for i in (1..curve.len() - 1).rev() {
        let floor = curve[i + 1] * f[i] / f[i + 1] * (1.0 + 1e-6);
        if curve[i] <= floor {
            curve[i] = floor.min(1.0);
        }
    }
    curve
}

/// The use-weighted curve: FASTSim runs one efficiency curve of output power at whatever
/// speed the car turns, so each power fraction's efficiency is taken where a simulated car
/// uses the motor. `operating` holds the run's samples (torque [N·m], speed [rad/s], time
/// weight [s]); each sample with power falls in the bin of its nearest fraction of
/// |P|/P_max, and a bin's efficiency is the one with which FASTSim books the bin's loss
/// energy, driving and regenerating ([`bin_efficiency`]). A bin no sample reaches takes the
/// envelope-weighted value ([`fastsim`]), and is listed.
///
/// # Errors
/// As [`fastsim`].
pub fn fastsim_by_use(
    model: &FitModel,
    losses: &FittedLosses,
    operating: &[(f64, f64, f64)],
    run: String,
) -> Result<FastsimMotor, String> {
    let envelope_curve = fastsim(model, losses)?;
    let peak_w = envelope_curve.mc_max_kw * 1000.0;
    let n = FASTSIM_POWER_FRACTIONS.len();
    // Per bin: driving P·dt, regenerating |P|·dt, loss·dt, driving loss·dt, regenerating loss·dt.
    let mut sums = vec![[0.0_f64; 5]; n];
    for &(torque_nm, speed_radps, dt) in operating {
        let power_w = torque_nm * speed_radps;
        if power_w.abs() <= 0.0 || dt <= 0.0 {
            continue;
        }
        let fraction = power_w.abs() / peak_w;
        let bin = (0..n)
            .min_by(|&a, &b| {
                (FASTSIM_POWER_FRACTIONS[a] - fraction)
                    .abs()
                    .total_cmp(&(FASTSIM_POWER_FRACTIONS[b] - fraction).abs())
            })
            .unwrap_or(0);
        let loss_w = losses.loss_w(torque_nm, speed_radps);
        let regenerating = usize::from(power_w < 0.0);
        sums[bin][regenerating] += power_w.abs() * dt;
        sums[bin][2] += loss_w * dt;
        sums[bin][3 + regenerating] += loss_w * dt;
    }
    let mut unvisited = Vec::new();
    let mc_eff_map: Vec<f64> = (0..n)
        .map(|i| {
            let [driving_j, regen_j, loss_j, _, _] = sums[i];
            if driving_j + regen_j <= 0.0 {
                unvisited.push(FASTSIM_POWER_FRACTIONS[i]);
                return envelope_curve.mc_eff_map[i];
            }
            bin_efficiency(driving_j, regen_j, loss_j)
        })
        .collect();
    // One direction at a time: a bin the run does not use in that direction takes the
    // combined value.
    let direction = |d: usize| -> Vec<f64> {
        (0..n)
            .map(|i| {
                let (work, loss) = (sums[i][d], sums[i][3 + d]);
                if work <= 0.0 {
                    mc_eff_map[i]
                } else if d == 0 {
                    bin_efficiency(work, 0.0, loss)
                } else {
                    bin_efficiency(0.0, work, loss)
                }
            })
            .collect()
    };
    let by_direction = (invertible(direction(0)), invertible(direction(1)));
    for curve in [&mc_eff_map, &by_direction.0, &by_direction.1] {
        if let Some(bad) = curve.iter().find(|e| !(e.is_finite() && **e > 0.0 && **e <= 1.0)) {
            return Err(format!("an efficiency of the use-weighted FASTSim curve is {bad}, not in (0, 1]"));
        }
    }
    Ok(FastsimMotor {
        mc_max_kw: envelope_curve.mc_max_kw,
        mc_pwr_out_perc: FASTSIM_POWER_FRACTIONS.to_vec(),
        mc_eff_map,
        weighting: FastsimAveraging::Use { run },
        unvisited,
        by_direction: Some(by_direction),
    })
}

impl FastsimMotor {
    /// The curve at the signed output-power fractions −1…1 as FASTSim 3 looks it up: with use
    /// weighting one curve per direction (regenerating below 0), else the one curve mirrored.
    pub fn signed_curve(&self) -> (Vec<f64>, Vec<f64>) {
        let fractions = &self.mc_pwr_out_perc;
        let grid: Vec<f64> =
            fractions.iter().skip(1).rev().map(|f| -f).chain(fractions.iter().copied()).collect();
        let (driving, regenerating) = match &self.by_direction {
            Some((d, r)) => (d, r),
            None => (&self.mc_eff_map, &self.mc_eff_map),
        };
        let values = regenerating.iter().skip(1).rev().chain(driving.iter()).copied().collect();
        (grid, values)
    }

    /// The YAML fragment, with the header and the formula as comments.
    pub fn yaml(&self, header: &ExportHeader) -> String {
        let mut s = String::from(
            "# FASTSim 2 (fastsim-core RustVehicle) electric machine fields, from the loss model fitted by evld\n\
             # (FASTSim 3 reads other fields: `evld export --to fastsim3` writes a whole FASTSim 3 vehicle file).\n",
        );
        match &self.weighting {
            FastsimAveraging::Envelope => s.push_str(
                "# mc_eff_map[i] is the envelope-weighted efficiency at output power mc_pwr_out_perc[i]·mc_max_kw:\n\
                 # P/(P + mean loss over the 200 speeds k·w_max/200 and the envelope's own at which the envelope\n\
                 # can give P); the first (zero output) takes the value at 1 % of peak power.\n",
            ),
            FastsimAveraging::Use { run } => {
                let _ = writeln!(
                    s,
                    "# mc_eff_map[i] is the use-weighted efficiency at output power mc_pwr_out_perc[i]·mc_max_kw: the\n\
                     # operating points evld's simulation of {run} visits, each in the bin of its nearest\n\
                     # fraction of |P|/P_max, driving and regenerating: the efficiency with which FASTSim books\n\
                     # (driving loss E_d·(1/eta - 1), regenerating loss E_r·(1 - eta)) give the bin's loss energy."
                );
                if !self.unvisited.is_empty() {
                    let list: Vec<String> = self.unvisited.iter().map(|f| super::number(*f)).collect();
                    let _ = writeln!(
                        s,
                        "# Fractions the run never reached take the envelope-weighted value: {}.",
                        list.join(", ")
                    );
                }
            }
        }
        s.push_str("# Paste into the vehicle file.\n");
        for line in header.lines() {
            let _ = writeln!(s, "# {line}");
        }
        let list = |v: &[f64]| v.iter().map(|x| super::number(*x)).collect::<Vec<_>>().join(", ");
        let _ = writeln!(s, "mc_max_kw: {}", super::number(self.mc_max_kw));
        let _ = writeln!(s, "mc_pwr_out_perc: [{}]", list(&self.mc_pwr_out_perc));
        let _ = writeln!(s, "mc_eff_map: [{}]", list(&self.mc_eff_map));
        if self.by_direction.is_some() {
            s.push_str(
                "# FASTSim 3 (ElectricMachine.eff_interp_achieved) looks the efficiency up at the signed output-power\n\
                 # fraction: the same run's curve per direction, regenerating at negative fractions, driving at positive;\n\
                 # a low-power efficiency is raised where |f|/eta would not rise with |f| (FASTSim inverts the curve).\n",
            );
            let (grid, values) = self.signed_curve();
            let _ = writeln!(s, "fastsim3_pwr_out_frac: [{}]", list(&grid));
            let _ = writeln!(s, "fastsim3_eff: [{}]", list(&values));
        }
        s
    }
}

#[cfg(test)]
mod use_weighting_tests {
    use super::bin_efficiency;

    #[test]
    fn a_bins_efficiency_books_its_loss_as_fastsim_does() {
        for (driving, regen, loss) in
            [(1000.0, 0.0, 80.0), (0.0, 1000.0, 60.0), (700.0, 300.0, 90.0), (5.0, 900.0, 400.0)]
        {
            let eta: f64 = bin_efficiency(driving, regen, loss);
            assert!(eta > 0.0 && eta <= 1.0, "{eta}");
            let booked = driving * (1.0 / eta - 1.0) + regen * (1.0 - eta);
            assert!((booked - loss).abs() < 1e-9 * loss, "{driving}, {regen}, {loss}: books {booked}");
        }
        // Only regenerated in, with more loss than braking work: no such η; P/(P + L).
        let eta = bin_efficiency(0.0, 100.0, 300.0);
        assert!((eta - 0.25).abs() < 1e-12);
    }
}
