//! Tests of the headless loop: a tick's finiteness, recording off.

use super::*;
use crate::headless::output::EnvSample;
use firmware::airframe::MAX_ROTORS;
use firmware::control::estimator::WrenchEstimate;
use firmware::control::stack::ControlOutput;
use firmware::state::{VehicleState, Wrench};

/// `Tick::sample` says "finite" exactly when the row it would build is all finite, for a NaN
/// or an infinity in each input, without computing the Euler angles.
#[test]
fn tick_finiteness_matches_its_row() {
    let state = VehicleState::at_rest(Vec3::new(0.1, -0.2, -1.0));
    let out = ControlOutput {
        wrench: Wrench {
            thrust_n: 14.7,
            torque_frd_nm: Vec3::new(0.01, 0.0, -0.02),
        },
        pos_err_ned_m: Vec3::new(1e-3, 0.0, 0.0),
        vel_err_ned_m_s: Vec3::zeros(),
        att_err: Vec3::zeros(),
        rate_err_frd_rad_s: Vec3::zeros(),
        estimate: Some(WrenchEstimate::default()),
        attitude_desired: None,
    };
    let omega = [500.0; MAX_ROTORS];
    let env = EnvSample {
        gear_height_m: Some(0.3),
        ..EnvSample::default()
    };
    let pos_des = Vec3::new(0.0, 0.0, -1.0);
    let check = |s: &VehicleState, o: &ControlOutput, w: &[f64; MAX_ROTORS], e: &EnvSample| {
        let tick = Tick {
            time_s: 0.5,
            state: s,
            pos_des_ned_m: &pos_des,
            out: o,
            rotor_omega_rad_s: w,
            rotor_count: 4,
            env: Some(e),
        };
        (tick.sample().finite, tick.row().all_finite())
    };
    assert_eq!(check(&state, &out, &omega, &env), (true, true));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for i in 0..9 {
            let mut s = state;
            s.rot_frd_to_ned[i] = bad;
            let (fast, row) = check(&s, &out, &omega, &env);
            assert_eq!(fast, row, "rot[{i}] = {bad}");
        }
        let mut s = state;
        s.rate_frd_rad_s.y = bad;
        assert_eq!(check(&s, &out, &omega, &env), (false, false));
        let mut o = out;
        o.wrench.thrust_n = bad;
        assert_eq!(check(&state, &o, &omega, &env), (false, false));
        let mut o = out;
        o.estimate = Some(WrenchEstimate {
            torque_rpy_nm: Vec3::new(0.0, bad, 0.0),
            ..WrenchEstimate::default()
        });
        assert_eq!(check(&state, &o, &omega, &env), (false, false));
        let mut w = omega;
        w[3] = bad;
        assert_eq!(check(&state, &out, &w, &env), (false, false));
        // Beyond rotor_count: ignored, as in the row.
        let mut w = omega;
        w[4] = bad;
        assert_eq!(check(&state, &out, &w, &env), (true, true));
        let mut e = env;
        e.gear_height_m = Some(bad);
        assert_eq!(check(&state, &out, &omega, &e), (false, false));
    }
}

/// With recording off the loop runs the same flight and records nothing.
#[test]
fn recording_off_records_nothing() {
    let text = include_str!("../../../../scenarios/seed/ex5-geometric.toml").replacen(
        "duration_s = 20.0",
        "duration_s = 1.0",
        1,
    );
    let sc = Scenario::from_toml_str(&text).expect("scenario");
    let off =
        run_scenario_recording(&sc, Reference::from_scenario(&sc), Recording::Off).expect("runs");
    assert_eq!(off.recorder.len(), 0);
    assert_eq!(off.recorder.rows().len(), 0);
    assert!(off.summary.wall_time_s > 0.0);
    let on = run_scenario(&sc).expect("runs");
    assert!(on.summary.stable, "{:?}", on.failure);
    assert_eq!(on.summary.samples, 1001);
    assert_eq!(on.recorder.rows().len(), 101);
}
