//! A vehicle file's machines, one per axle: `[[motors]]` (each with its gear ratio and its
//! losses: a fit.json, or an envelope with the thesis family's coefficients) and `[drive]`
//! (the torque split, and which axles a dyno test drives).
//!
//! ```toml
//! [[motors]]
//! axle = "front"
//! gear_ratio = 9.05
//! fit = "front/fit.json"        # its model and the envelope it records
//!
//! [[motors]]
//! axle = "rear"
//! gear_ratio = 9.73
//! envelope = "rear_envelope.csv"
//! losses = { p_base_w = 300, k_t = 0.35, k_i = 1.5, k_w = 0 }
//!
//! [drive]
//! split = "least-loss"          # or "fixed" with first_share_pct
//! driven = "both"               # "first" or "second": a dyno test with one axle rolling
//! ```
//!
//! Paths are relative to the vehicle file.

use evld_sim::{LossModel, TorqueSplit};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// One `[[motors]]` entry as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MachineSection {
    axle: Option<String>,
    gear_ratio: f64,
    /// The machine's rotor inertia [kg·m²] (default `[motor] inertia_kgm2`).
    inertia_kgm2: Option<f64>,
    fit: Option<String>,
    envelope: Option<String>,
    losses: Option<CoefficientsSection>,
    /// An efficiency-against-power curve file, with the machine's rated power.
    power_curve: Option<String>,
    rated_power_kw: Option<f64>,
    /// `linear` (default) or `step-lower` (FASTSim's `Step: Lower`).
    curve_interpolation: Option<String>,
    /// `mirrored` (default: η at |P|) or `signed` (FASTSim 3's reading at the signed fraction).
    curve_generating: Option<String>,
    /// The envelope of a curve's machine without an envelope file: constant torque to
    /// P_rated/T_peak, constant power above, to the top speed.
    peak_torque_nm: Option<f64>,
    top_speed_rpm: Option<f64>,
}

/// The thesis family's four coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct CoefficientsSection {
    p_base_w: f64,
    k_t: f64,
    k_i: f64,
    k_w: f64,
}

/// `[drive]` as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct DriveSection {
    split: Option<String>,
    first_share_pct: Option<f64>,
    driven: Option<String>,
}

/// Where a machine's losses and envelope come from.
#[derive(Debug, Clone, PartialEq)]
pub enum MachineSource {
    /// A fit.json: its model, and the envelope it records.
    Fit(PathBuf),
    /// An efficiency-against-power curve at a rated power, with its envelope.
    PowerCurve {
        /// The curve's file.
        curve: PathBuf,
        /// The rated power the curve's fractions are of [W].
        rated_power_w: f64,
        /// FASTSim's step to the lower point, else linear.
        step_lower: bool,
        /// Generating powers looked up at the signed fraction (FASTSim 3's reading), else at |P|.
        signed: bool,
        /// The envelope.
        envelope: CurveEnvelope,
    },
    /// An envelope file and the thesis family's coefficients.
    Coefficients {
        /// The envelope's file.
        envelope: PathBuf,
        /// The coefficients.
        model: LossModel,
    },
}

/// A curve machine's envelope.
#[derive(Debug, Clone, PartialEq)]
pub enum CurveEnvelope {
    /// An envelope file.
    File(PathBuf),
    /// Constant torque to P_rated/T_peak, constant power above, to the top speed.
    PeakTorque {
        /// T_peak [N·m].
        peak_torque_nm: f64,
        /// The top speed [rad/s].
        top_speed_radps: f64,
    },
}

/// One machine of the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct MachineSpec {
    /// Its axle's name as written (`front`, `rear`), else `motor 1`, `motor 2`.
    pub axle: String,
    /// Its overall gear ratio (shaft speed per wheel speed) [-].
    pub gear_ratio: f64,
    /// Its rotor's inertia [kg·m²], when the entry gives one (else the vehicle's `[motor]`).
    pub inertia_kgm2: Option<f64>,
    /// Its losses and envelope.
    pub source: MachineSource,
}

/// Which axles a run drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DrivenAxles {
    /// Both machines drive (the road, a four-wheel dyno).
    Both,
    /// The first machine's axle alone: the other axle stands still (a two-wheel dyno).
    First,
    /// The second machine's axle alone.
    Second,
}

/// A vehicle file's machines and how they share the torque.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveSpec {
    /// One or two machines, in the file's order.
    pub machines: Vec<MachineSpec>,
    /// The torque split between two.
    pub split: TorqueSplit,
    /// Which axles drive.
    pub driven: DrivenAxles,
}

impl DriveSpec {
    /// The machines that drive, in order (one, or both).
    pub fn driven_machines(&self) -> Vec<&MachineSpec> {
        match (self.driven, self.machines.as_slice()) {
            (DrivenAxles::First, [first, ..]) => vec![first],
            (DrivenAxles::Second, [_, second]) => vec![second],
            (_, all) => all.iter().collect(),
        }
    }
}

/// The file's `[[motors]]` and `[drive]` as a [`DriveSpec`] (`None` without `[[motors]]`);
/// `path` resolves the paths and names the file in messages.
pub(crate) fn drive_spec(
    motors: &[MachineSection],
    drive: Option<&DriveSection>,
    path: &Path,
) -> Result<Option<DriveSpec>, String> {
    if motors.is_empty() {
        if drive.is_some() {
            return Err("[drive] needs the machines it drives: give them as [[motors]]".to_owned());
        }
        return Ok(None);
    }
    if motors.len() > 2 {
        return Err(format!(
            "[[motors]] gives {} machines: evld drives one or two (one per axle)",
            motors.len()
        ));
    }
    let dir = path.parent().unwrap_or_else(|| Path::new(""));
    let mut machines = Vec::new();
    for (k, m) in motors.iter().enumerate() {
        let at = format!("[[motors]] {} ({})", k + 1, m.axle.as_deref().unwrap_or("no axle named"));
        if !(m.gear_ratio.is_finite() && m.gear_ratio > 0.0) {
            return Err(format!("{at}: gear_ratio = {}: must be a finite number above 0", m.gear_ratio));
        }
        if let Some(j) = m.inertia_kgm2
            && !(j.is_finite() && j >= 0.0)
        {
            return Err(format!("{at}: inertia_kgm2 = {j}: must be a finite number, 0 or above"));
        }
        let curve_keys = m.rated_power_kw.is_some()
            || m.curve_interpolation.is_some()
            || m.curve_generating.is_some()
            || m.peak_torque_nm.is_some()
            || m.top_speed_rpm.is_some();
        if m.power_curve.is_none() && curve_keys {
            return Err(format!(
                "{at}: rated_power_kw, curve_interpolation, curve_generating, peak_torque_nm and top_speed_rpm go with power_curve"
            ));
        }
        let source = match (&m.fit, &m.envelope, m.losses, &m.power_curve) {
            (None, envelope, None, Some(curve)) => curve_source(&at, m, dir, curve, envelope.as_deref())?,
            (Some(fit), None, None, None) => MachineSource::Fit(dir.join(fit)),
            (None, Some(envelope), Some(c), None) => {
                for (name, v) in [("p_base_w", c.p_base_w), ("k_t", c.k_t), ("k_i", c.k_i), ("k_w", c.k_w)] {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(format!(
                            "{at}: losses.{name} = {v}: must be a finite number, 0 or above"
                        ));
                    }
                }
                MachineSource::Coefficients {
                    envelope: dir.join(envelope),
                    model: LossModel {
                        p_base_w: c.p_base_w,
                        k_t: c.k_t,
                        k_i: c.k_i,
                        k_w: c.k_w,
                        ..LossModel::THESIS
                    },
                }
            }
            _ => {
                return Err(format!(
                    "{at}: give fit = \"FIT.json\" (its model and envelope), or envelope = \"ENVELOPE.csv\" with losses = {{ p_base_w, k_t, k_i, k_w }}, or power_curve = \"CURVE.csv\" with rated_power_kw and an envelope (envelope = \"…\", or peak_torque_nm with top_speed_rpm)"
                ));
            }
        };
        let axle = m.axle.clone().unwrap_or_else(|| format!("motor {}", k + 1));
        machines.push(MachineSpec { axle, gear_ratio: m.gear_ratio, inertia_kgm2: m.inertia_kgm2, source });
    }
    let split = match (drive.and_then(|d| d.split.as_deref()), drive.and_then(|d| d.first_share_pct)) {
        (None | Some("least-loss"), None) => TorqueSplit::MinimumLoss,
        (Some("fixed"), Some(pct)) => {
            if !(pct.is_finite() && (0.0..=100.0).contains(&pct)) {
                return Err(format!("[drive] first_share_pct = {pct}: must be from 0 to 100"));
            }
            TorqueSplit::FixedShare { first_share_frac: pct / 100.0 }
        }
        (Some("fixed"), None) => {
            return Err("[drive] split = \"fixed\" needs first_share_pct (the first machine's share of the wheel force)".to_owned());
        }
        (None | Some("least-loss"), Some(_)) => {
            return Err("[drive] first_share_pct goes with split = \"fixed\"".to_owned());
        }
        (Some(other), _) => {
            return Err(format!("[drive] split = \"{other}\": expected \"least-loss\" or \"fixed\""));
        }
    };
    let driven = match drive.and_then(|d| d.driven.as_deref()) {
        None | Some("both") => DrivenAxles::Both,
        Some("first") => DrivenAxles::First,
        Some("second") if machines.len() == 2 => DrivenAxles::Second,
        Some("second") => return Err("[drive] driven = \"second\": the file gives one machine".to_owned()),
        Some(other) => {
            return Err(format!("[drive] driven = \"{other}\": expected \"both\", \"first\" or \"second\""));
        }
    };
    Ok(Some(DriveSpec { machines, split, driven }))
}

/// A curve machine's source: its rated power, interpolation and envelope checked.
fn curve_source(
    at: &str,
    m: &MachineSection,
    dir: &Path,
    curve: &str,
    envelope: Option<&str>,
) -> Result<MachineSource, String> {
    let positive = |name: &str, v: Option<f64>| match v {
        Some(v) if v.is_finite() && v > 0.0 => Ok(v),
        Some(v) => Err(format!("{at}: {name} = {v}: must be a finite number above 0")),
        None => Err(format!("{at}: power_curve needs {name}")),
    };
    let rated_power_w = positive("rated_power_kw", m.rated_power_kw)? * 1000.0;
    let step_lower = match m.curve_interpolation.as_deref() {
        None | Some("linear") => false,
        Some("step-lower") => true,
        Some(other) => {
            return Err(format!(
                "{at}: curve_interpolation = \"{other}\": expected \"linear\" or \"step-lower\""
            ));
        }
    };
    let signed = match m.curve_generating.as_deref() {
        None | Some("mirrored") => false,
        Some("signed") => true,
        Some(other) => {
            return Err(format!("{at}: curve_generating = \"{other}\": expected \"mirrored\" or \"signed\""));
        }
    };
    let envelope = match (envelope, m.peak_torque_nm.is_some() || m.top_speed_rpm.is_some()) {
        (Some(file), false) => CurveEnvelope::File(dir.join(file)),
        (None, true) => CurveEnvelope::PeakTorque {
            peak_torque_nm: positive("peak_torque_nm", m.peak_torque_nm)?,
            top_speed_radps: crate::units::rpm_to_radps(positive("top_speed_rpm", m.top_speed_rpm)?),
        },
        (Some(_), true) => {
            return Err(format!("{at}: give envelope, or peak_torque_nm with top_speed_rpm: not both"));
        }
        (None, false) => {
            return Err(format!(
                "{at}: power_curve needs an envelope: envelope = \"…\", or peak_torque_nm with top_speed_rpm"
            ));
        }
    };
    Ok(MachineSource::PowerCurve { curve: dir.join(curve), rated_power_w, step_lower, signed, envelope })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `[[motors]]` and `[drive]` of a file's text alone (the vehicle reader reads them
    /// with the rest).
    fn spec(text: &str) -> Result<Option<DriveSpec>, String> {
        #[derive(serde::Deserialize)]
        struct Machines {
            #[serde(default)]
            motors: Vec<MachineSection>,
            drive: Option<DriveSection>,
        }
        let path = Path::new("/cars/awd.toml");
        let file: Machines = toml::from_str(text).map_err(|e| e.to_string())?;
        drive_spec(&file.motors, file.drive.as_ref(), path).map_err(|e| format!("{}: {e}", path.display()))
    }

    #[test]
    fn machines_resolve_relative_to_the_file_and_default_to_the_least_loss_split() {
        let s = spec(
            "[[motors]]\naxle = \"front\"\ngear_ratio = 9.0\nfit = \"f/fit.json\"\n\
             [[motors]]\ngear_ratio = 10.5\nenvelope = \"rear.csv\"\nlosses = { p_base_w = 100, k_t = 0.1, k_i = 1, k_w = 0 }\n",
        )
        .unwrap()
        .unwrap();
        assert_eq!(s.machines[0].source, MachineSource::Fit(PathBuf::from("/cars/f/fit.json")));
        assert_eq!(s.machines[1].axle, "motor 2");
        assert!(
            matches!(&s.machines[1].source, MachineSource::Coefficients { envelope, .. } if envelope == Path::new("/cars/rear.csv"))
        );
        assert_eq!(s.split, TorqueSplit::MinimumLoss);
        assert_eq!(s.driven_machines().len(), 2);
        assert!(spec("name = \"no machines\"").unwrap().is_none());
    }

    #[test]
    fn each_wrong_entry_is_named() {
        let one = "[[motors]]\ngear_ratio = 9.0\nfit = \"a.json\"\n";
        for (text, expected) in [
            (format!("{one}[drive]\nsplit = \"fixed\"\n"), "needs first_share_pct"),
            (format!("{one}[drive]\nsplit = \"fixed\"\nfirst_share_pct = 140\n"), "must be from 0 to 100"),
            (format!("{one}[drive]\nsplit = \"even\"\n"), "expected \"least-loss\" or \"fixed\""),
            (format!("{one}[drive]\ndriven = \"second\"\n"), "the file gives one machine"),
            ("[[motors]]\ngear_ratio = -9.0\nfit = \"a.json\"\n".to_owned(), "[[motors]] 1 (no axle named): gear_ratio = -9"),
            ("[[motors]]\ngear_ratio = 9.0\n".to_owned(), "give fit = \"FIT.json\""),
            ("[[motors]]\ngear_ratio = 9.0\nfit = \"a.json\"\nlosses = { p_base_w = 1, k_t = 1, k_i = 1, k_w = 1 }\n".to_owned(), "give fit"),
            (format!("{one}{one}{one}"), "gives 3 machines"),
            ("[drive]\nsplit = \"fixed\"\n".to_owned(), "[drive] needs the machines"),
        ] {
            let e = spec(&text).unwrap_err();
            assert!(e.contains(expected), "{text}: {e}");
            assert!(e.contains("/cars/awd.toml"), "{e}");
        }
        let dyno = spec(&format!(
            "{one}{one}[drive]\ndriven = \"second\"\nsplit = \"fixed\"\nfirst_share_pct = 40\n"
        ))
        .unwrap()
        .unwrap();
        assert_eq!(dyno.driven_machines().len(), 1);
        assert_eq!(dyno.split, TorqueSplit::FixedShare { first_share_frac: 0.4 });
    }

    #[test]
    fn a_curve_machine_needs_its_rated_power_and_an_envelope() {
        let curve = "[[motors]]\ngear_ratio = 9.0\npower_curve = \"c.csv\"\n";
        let s = spec(&format!(
            "{curve}rated_power_kw = 150\ncurve_interpolation = \"step-lower\"\ncurve_generating = \"signed\"\npeak_torque_nm = 300\ntop_speed_rpm = 12000\n"
        ))
        .unwrap()
        .unwrap();
        match &s.machines[0].source {
            MachineSource::PowerCurve { curve, rated_power_w, step_lower, signed, envelope } => {
                assert_eq!(curve, Path::new("/cars/c.csv"));
                assert!((rated_power_w - 150e3).abs() < 1e-9 && *step_lower && *signed);
                assert!(
                    matches!(envelope, CurveEnvelope::PeakTorque { peak_torque_nm, .. } if (*peak_torque_nm - 300.0).abs() < 1e-12)
                );
            }
            other => panic!("{other:?}"),
        }
        for (extra, expected) in [
            ("", "power_curve needs rated_power_kw"),
            ("rated_power_kw = 150\n", "power_curve needs an envelope"),
            ("rated_power_kw = 150\npeak_torque_nm = 300\n", "power_curve needs top_speed_rpm"),
            ("rated_power_kw = 150\nenvelope = \"e.csv\"\ntop_speed_rpm = 1\n", "not both"),
            (
                "rated_power_kw = 150\nenvelope = \"e.csv\"\ncurve_generating = \"up\"\n",
                "expected \"mirrored\" or \"signed\"",
            ),
        ] {
            let e = spec(&format!("{curve}{extra}")).unwrap_err();
            assert!(e.contains(expected), "{extra}: {e}");
        }
        let e = spec("[[motors]]\ngear_ratio = 9.0\nfit = \"a.json\"\nrated_power_kw = 1\n").unwrap_err();
        assert!(e.contains("go with power_curve"), "{e}");
    }

    /// The vehicle takes the first driven machine's ratio and the rotors' inertia reflected
    /// to its shaft; a `[transmission]` ratio beside the machines' is refused.
    #[test]
    fn the_vehicle_takes_the_first_driven_machines_ratio_and_the_reflected_inertia() {
        let car = |transmission: &str, drive: &str| {
            format!(
                "name = \"awd\"\n[mass]\nvehicle_kg = 2000.0\n[wheels]\ncount = 4\nradius_m = 0.35\ninertia_kgm2 = 1.0\n\
                 [motor]\ninertia_kgm2 = 0.05\n[transmission]\n{transmission}efficiency_pct = 97.0\n\
                 [road_load]\nc0_n = 150.0\nc2_n_per_mps2 = 0.4\n\
                 [[motors]]\naxle = \"front\"\ngear_ratio = 9.0\nfit = \"f.json\"\n\
                 [[motors]]\naxle = \"rear\"\ngear_ratio = 12.0\ninertia_kgm2 = 0.08\nfit = \"r.json\"\n{drive}"
            )
        };
        let path = Path::new("/cars/awd.toml");
        let both = crate::parse_vehicle(&car("", ""), path).unwrap();
        assert_eq!(both.params().gear_ratio.to_bits(), 9.0_f64.to_bits());
        let rho: f64 = 12.0 / 9.0;
        assert!((both.params().motor_inertia_kgm2 - (0.05 + 0.08 * rho * rho)).abs() < 1e-15);
        let rear_alone = crate::parse_vehicle(&car("", "[drive]\ndriven = \"second\"\n"), path).unwrap();
        assert_eq!(rear_alone.params().gear_ratio.to_bits(), 12.0_f64.to_bits());
        assert!((rear_alone.params().motor_inertia_kgm2 - 0.08).abs() < 1e-15);
        let e = crate::parse_vehicle(&car("gear_ratio = 9.0\n", ""), path).unwrap_err().to_string();
        assert!(e.contains("give the machines' alone"), "{e}");
        let e = crate::parse_vehicle(&car("", "[drive]\nsplit = \"half\"\n"), path).unwrap_err().to_string();
        assert!(e.contains("expected \"least-loss\" or \"fixed\""), "{e}");
    }
}
