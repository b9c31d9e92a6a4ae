//! Two machines, one per axle: two identical machines sharing 50/50 are one machine of twice
//! the torque (twice the active length: twice the base, iron and windage loss, half the
//! copper coefficient), and the least-loss split is never worse than a fixed one, share by
//! share (a property) and over a whole run.

mod common;

use evld_sim::{
    DriverModel, FeedForward, LossModel, Mode, Motor, MotorEnvelope, SimSettings, Summary, TorqueSplit,
    TwoMachines, simulate,
};
use proptest::prelude::*;

fn settings() -> SimSettings {
    SimSettings {
        driver: DriverModel::Force,
        mode: Mode::Physics,
        feed_forward: FeedForward::RoadLoadAndInertia,
    }
}

fn with_losses(motor: &Motor, model: LossModel) -> Motor {
    Motor { envelope: motor.envelope.clone(), losses: model.into() }
}

#[test]
fn two_identical_machines_half_and_half_are_one_machine_of_twice_the_torque() {
    let vehicle = common::car(1800.0, 9.0, 2.3);
    let half = common::ct_cp_motor(150.0, 60e3, 12_000.0);
    let pair = TwoMachines::new(
        half.clone(),
        9.0,
        half.clone(),
        9.0,
        TorqueSplit::FixedShare { first_share_frac: 0.5 },
    )
    .unwrap()
    .motor();
    let m = LossModel::THESIS;
    let twice = Motor {
        envelope: MotorEnvelope::new(
            half.envelope.shaft_speed_radps().to_vec(),
            half.envelope.max_torque_nm().iter().map(|t| 2.0 * t).collect(),
        )
        .unwrap(),
        losses: LossModel {
            p_base_w: 2.0 * m.p_base_w,
            k_t: m.k_t / 2.0,
            k_i: 2.0 * m.k_i,
            k_w: 2.0 * m.k_w,
            ..m
        }
        .into(),
    };
    for name in ["wltc_class3b", "us06"] {
        let cycle = common::cycle(name);
        let a = Summary::of(&simulate(&vehicle, &pair, &cycle, &settings()).unwrap());
        let b = Summary::of(&simulate(&vehicle, &twice, &cycle, &settings()).unwrap());
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1.0);
        assert!(
            close(a.battery_energy_j, b.battery_energy_j),
            "{name}: {} against {}",
            a.battery_energy_j,
            b.battery_energy_j
        );
        assert!(close(a.loss_energy_j, b.loss_energy_j), "{name}");
        assert!(close(a.distance_m, b.distance_m), "{name}");
        assert_eq!(a.traction_limited_steps, b.traction_limited_steps, "{name}");
    }
}

#[test]
fn over_a_run_the_least_loss_split_uses_no_more_energy_than_a_fixed_one() {
    let vehicle = common::car(2100.0, 9.0, 2.4);
    // A small induction-like front machine (high no-load loss) and a larger rear PMSM.
    let front = with_losses(
        &common::ct_cp_motor(180.0, 70e3, 14_000.0),
        LossModel { p_base_w: 150.0, k_t: 0.20, k_i: 2.5, k_w: 2e-7, iron_exponent: 1.0 },
    );
    let rear = with_losses(
        &common::ct_cp_motor(320.0, 150e3, 14_000.0),
        LossModel { p_base_w: 100.0, k_t: 0.08, k_i: 1.0, k_w: 0.0, iron_exponent: 1.0 },
    );
    let cycle = common::cycle("wltc_class3b");
    let energy = |split| {
        let motor = TwoMachines::new(front.clone(), 9.0, rear.clone(), 9.0, split).unwrap().motor();
        Summary::of(&simulate(&vehicle, &motor, &cycle, &settings()).unwrap()).battery_energy_j
    };
    let least = energy(TorqueSplit::MinimumLoss);
    for share in [0.0, 0.3, 0.5, 1.0] {
        let fixed = energy(TorqueSplit::FixedShare { first_share_frac: share });
        assert!(least <= fixed * (1.0 + 1e-12), "least-loss {least} J against {share} share {fixed} J");
    }
}

fn model(p_base: f64, k_t: f64, k_i: f64, k_w: f64) -> LossModel {
    LossModel { p_base_w: p_base, k_t, k_i, k_w, iron_exponent: 1.0 }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn the_least_loss_split_is_never_worse_than_any_fixed_split(
        first in (0.0..500.0_f64, 0.01..1.0_f64, 0.0..4.0_f64, 0.0..1e-6_f64),
        second in (0.0..500.0_f64, 0.01..1.0_f64, 0.0..4.0_f64, 0.0..1e-6_f64),
        peaks in (150.0..400.0_f64, 150.0..400.0_f64),
        second_gear in 5.0..13.0_f64,
        torque_frac in -1.0..1.0_f64,
        speed_frac in 0.0..1.0_f64,
        share in 0.0..1.0_f64,
    ) {
        let m1 = with_losses(&common::ct_cp_motor(peaks.0, 80e3, 14_000.0), model(first.0, first.1, first.2, first.3));
        let m2 = with_losses(&common::ct_cp_motor(peaks.1, 120e3, 14_000.0), model(second.0, second.1, second.2, second.3));
        let least = TwoMachines::new(m1.clone(), 9.0, m2.clone(), second_gear, TorqueSplit::MinimumLoss).unwrap();
        let fixed = TwoMachines::new(m1, 9.0, m2, second_gear, TorqueSplit::FixedShare { first_share_frac: share }).unwrap();
        let envelope = least.clone().motor().envelope;
        let w = speed_frac * envelope.max_speed_radps();
        let t = torque_frac * envelope.torque_at(w, evld_sim::Interpolation::Linear);
        let least_w = least.clone().motor().losses.total_w(t, w);
        let fixed_w = fixed.motor().losses.total_w(t, w);
        // Both splits give the torque asked.
        let (t1, t2) = least.torques_nm(t, w);
        prop_assert!((t1 + least.speed_ratio() * t2 - t).abs() <= 1e-9 * t.abs().max(1.0));
        prop_assert!(least_w <= fixed_w + 1e-9 * fixed_w.abs().max(1.0), "least {least_w} W, share {share}: {fixed_w} W at T {t}, ω {w}");
    }
}
