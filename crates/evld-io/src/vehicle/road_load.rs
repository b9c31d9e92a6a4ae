//! A vehicle file's `[road_load]`: coast-down coefficients (SI or EPA's lbf), or the thesis's
//! physical description (rolling resistance and aerodynamic drag).

use crate::units::{MPS_PER_MPH, N_PER_LBF, kmh_to_mps};
use evld_sim::{RoadLoad, RoadLoadPhysics};
use serde::Deserialize;

/// Either coast-down coefficients, or the thesis's physical description.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RoadLoadSection {
    c0_n: Option<f64>,
    c1_n_per_mps: Option<f64>,
    c2_n_per_mps2: Option<f64>,
    /// The certification road-load coefficients as published (EPA test-car lists):
    /// F = A + B·v + C·v² in lbf, lbf/mph, lbf/mph².
    a_lbf: Option<f64>,
    b_lbf_per_mph: Option<f64>,
    c_lbf_per_mph2: Option<f64>,
    rolling_f0: Option<f64>,
    rolling_f_ref: Option<f64>,
    rolling_ref_speed_kmh: Option<f64>,
    rolling_f2_s2pm2: Option<f64>,
    drag_coefficient: Option<f64>,
    frontal_area_m2: Option<f64>,
    air_density_kgpm3: Option<f64>,
    gravity_mps2: Option<f64>,
}

pub(super) fn road_load(section: &RoadLoadSection, mass_kg: f64) -> Result<RoadLoad, String> {
    let s = section;
    let coefficients = s.c0_n.is_some() || s.c1_n_per_mps.is_some() || s.c2_n_per_mps2.is_some();
    let imperial = s.a_lbf.is_some() || s.b_lbf_per_mph.is_some() || s.c_lbf_per_mph2.is_some();
    let physics = [s.rolling_f0, s.rolling_f_ref, s.rolling_f2_s2pm2, s.drag_coefficient, s.frontal_area_m2]
        .iter()
        .any(Option::is_some);
    if imperial {
        if coefficients || physics {
            return Err("[road_load] gives the coefficients in lbf (a_lbf, b_lbf_per_mph, c_lbf_per_mph2) and another description (c0_n…, or rolling_*, drag_coefficient…): give one".to_owned());
        }
        // Each named as written: the SI coefficients they become are not the user's keys.
        let need = |v: Option<f64>, name: &str| {
            let v = v.ok_or_else(|| {
                format!("[road_load] {name} is missing (a_lbf, b_lbf_per_mph and c_lbf_per_mph2 go together)")
            })?;
            // A target curve's B and C may be negative (a fitted coast-down); the road load
            // is checked against each cycle's speeds. A is the force at rest.
            if !(v.is_finite() && (v >= 0.0 || name != "a_lbf")) {
                return Err(format!(
                    "[road_load] {name} = {v}: must be a finite number{}",
                    if name == "a_lbf" { ", 0 or above" } else { "" }
                ));
            }
            Ok(v)
        };
        return Ok(RoadLoad {
            c0_n: need(s.a_lbf, "a_lbf")? * N_PER_LBF,
            c1_n_per_mps: need(s.b_lbf_per_mph, "b_lbf_per_mph")? * N_PER_LBF / MPS_PER_MPH,
            c2_n_per_mps2: need(s.c_lbf_per_mph2, "c_lbf_per_mph2")? * N_PER_LBF
                / (MPS_PER_MPH * MPS_PER_MPH),
        });
    }
    match (coefficients, physics) {
        (true, true) => Err("[road_load] gives both coast-down coefficients (c0_n, c1_n_per_mps, c2_n_per_mps2) and a physical description (rolling_*, drag_coefficient, ...): give one".to_owned()),
        (true, false) => Ok(RoadLoad {
            c0_n: s.c0_n.ok_or("[road_load] c0_n is missing")?,
            c1_n_per_mps: s.c1_n_per_mps.unwrap_or(0.0),
            c2_n_per_mps2: s.c2_n_per_mps2.ok_or("[road_load] c2_n_per_mps2 is missing")?,
        }),
        (false, _) => {
            let need = |v: Option<f64>, name: &str| v.ok_or_else(|| format!("[road_load] {name} is missing"));
            let rolling_f2_s2pm2 = s.rolling_f2_s2pm2.unwrap_or(0.0);
            let rolling_f0 = match (s.rolling_f0, s.rolling_f_ref, s.rolling_ref_speed_kmh) {
                (Some(f0), None, None) => f0,
                (None, Some(f), Some(v_kmh)) => f - rolling_f2_s2pm2 * kmh_to_mps(v_kmh).powi(2),
                _ => {
                    return Err("[road_load] give rolling_f0, or rolling_f_ref with rolling_ref_speed_kmh (f0 = f_ref − f2·v_ref²), or c0_n/c2_n_per_mps2".to_owned());
                }
            };
            let physics = RoadLoadPhysics {
                rolling_f0,
                rolling_f2_s2pm2,
                drag_coefficient: need(s.drag_coefficient, "drag_coefficient")?,
                frontal_area_m2: need(s.frontal_area_m2, "frontal_area_m2")?,
                air_density_kgpm3: s.air_density_kgpm3.unwrap_or(1.184),
                gravity_mps2: s.gravity_mps2.unwrap_or(9.81),
            };
            Ok(RoadLoad::from_physics(&physics, mass_kg))
        }
    }
}

#[cfg(test)]
mod road_load_tests {
    use super::*;

    fn section(text: &str) -> Result<RoadLoad, String> {
        let s: RoadLoadSection = toml::from_str(text).unwrap();
        road_load(&s, 1500.0)
    }

    /// EPA units: F [lbf] = A + B·v [mph] + C·v² at 60 mph equals the SI form at 26.8224 m/s.
    #[test]
    fn coefficients_in_lbf_are_the_si_ones() {
        let r = section("a_lbf = 30.0\nb_lbf_per_mph = 0.2\nc_lbf_per_mph2 = 0.018").unwrap();
        let lbf = 30.0 + 0.2 * 60.0 + 0.018 * 3600.0;
        let v = 60.0 * 1609.344 / 3600.0;
        let newtons = r.c0_n + r.c1_n_per_mps * v + r.c2_n_per_mps2 * v * v;
        assert!((newtons - lbf * 4.448_221_615_260_5).abs() < 1e-9, "{newtons}");
        let both =
            section("a_lbf = 30.0\nb_lbf_per_mph = 0.2\nc_lbf_per_mph2 = 0.018\nc0_n = 1.0").unwrap_err();
        assert!(both.contains("give one"), "{both}");
        let missing = section("a_lbf = 30.0\nc_lbf_per_mph2 = 0.018").unwrap_err();
        assert!(missing.contains("b_lbf_per_mph is missing"), "{missing}");
    }
}
