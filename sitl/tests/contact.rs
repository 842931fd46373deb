//! Ground contact of the plant: landing without bouncing, resting without sinking or drifting,
//! taking off, box tops as support, friction, levelling (issue 4, "Ground contact").

use firmware::airframe::{Airframe, MAX_ROTORS};
use firmware::state::{VehicleState, Wrench};
use firmware::{Mat3, Vec3};
use sitl::physics::environment::{BoxSurface, Environment};
use sitl::physics::plant::{Plant, PlantParams};

const G: f64 = 9.81;
const M: f64 = 1.5;
const DT: f64 = 1e-3;

fn params(gear_m: f64, env: Environment) -> PlantParams {
    let inertia = Mat3::from_diagonal(&Vec3::new(0.029125, 0.029125, 0.055225));
    let mut p = PlantParams::new(Airframe::quad_x(), M, inertia);
    p.landing_gear_height_m = gear_m;
    p.environment = env;
    p
}

/// Contact only (no ground effect), so that rotor speeds map to thrust exactly.
fn ground_no_effect() -> Environment {
    let mut e = Environment::ground();
    e.rotor_effects.enabled = false;
    e
}

fn speed_for_thrust(total_n: f64) -> f64 {
    (total_n / (4.0 * Airframe::quad_x().rotors()[0].c_t)).sqrt()
}

#[test]
fn dropped_from_half_a_metre_comes_to_rest_and_stays() {
    for gear in [0.0, 0.1] {
        let rest_z = -gear;
        let mut p = Plant::new(
            params(gear, Environment::ground()),
            VehicleState::at_rest(Vec3::new(0.0, 0.0, rest_z - 0.5)),
        )
        .unwrap();
        assert!(!p.on_ground());
        assert!((p.gear_height_m().unwrap() - 0.5).abs() < 1e-12);
        let idle = [0.0; MAX_ROTORS];
        let mut rest_at: Option<f64> = None;
        let mut max_after: f64 = 0.0;
        for k in 1..=5000 {
            p.step(&idle, DT);
            let t = k as f64 * DT;
            let s = p.state();
            // Never below the rest height (no penetration), never bouncing back up.
            assert!(
                s.pos_ned_m.z <= rest_z + 1e-12,
                "t {t}: z {}",
                s.pos_ned_m.z
            );
            if rest_at.is_none() && p.on_ground() && s.vel_ned_m_s.norm() == 0.0 {
                rest_at = Some(t);
            }
            if let Some(t0) = rest_at {
                max_after = max_after.max((s.pos_ned_m.z - rest_z).abs());
                assert!(
                    p.on_ground(),
                    "left the ground at {t} after resting at {t0}"
                );
                assert_eq!(s.vel_ned_m_s, Vec3::zeros());
            }
        }
        let t0 = rest_at.expect("never came to rest");
        // Free fall of 0.5 m takes sqrt(2 * 0.5 / g) = 0.319 s.
        assert!(t0 < 2.0 && t0 > 0.3, "rest at {t0}");
        // At rest on the touchdown step itself (perfectly inelastic).
        assert!(t0 < 0.321, "rest at {t0}");
        assert!(max_after < 1e-3, "{max_after}");
        assert_eq!(max_after, 0.0, "exactly held");
        assert_eq!(p.gear_height_m(), Some(0.0));
        // At rest the plant reports zero acceleration (an IMU reads -g) and the full weight on
        // the gear.
        assert!(p.accel_ned_m_s2().norm() < 1e-12);
        let c = p.contact().unwrap();
        assert!((c.normal_force_n - M * G).abs() < 1e-9);
        assert_eq!(c.surface_ned_m, 0.0);
    }
}

#[test]
fn resting_with_idle_rotors_stays_put_for_ten_seconds() {
    let gear = 0.1;
    let start = VehicleState::at_rest(Vec3::new(3.0, -2.0, -gear));
    let mut p = Plant::new(params(gear, Environment::ground()), start).unwrap();
    assert!(p.on_ground(), "starts on the ground");
    assert_eq!(p.gear_height_m(), Some(0.0));
    assert!(p.accel_ned_m_s2().norm() < 1e-12);
    // Idle rotors (a little thrust, well below the weight).
    let idle = [speed_for_thrust(0.2 * M * G); MAX_ROTORS];
    let mut max_drift: f64 = 0.0;
    let mut max_rate: f64 = 0.0;
    for _ in 0..10_000 {
        p.step(&idle, DT);
        let s = p.state();
        max_drift = max_drift.max((s.pos_ned_m - start.pos_ned_m).norm());
        max_drift = max_drift.max((s.rot_frd_to_ned - start.rot_frd_to_ned).norm());
        max_rate = max_rate.max(s.vel_ned_m_s.norm() + s.rate_frd_rad_s.norm());
        assert!(p.on_ground());
    }
    assert!(max_drift <= 1e-6, "drift {max_drift}");
    assert_eq!(max_drift, 0.0, "no drift at all");
    assert_eq!(max_rate, 0.0);
    // The gear carries the weight minus the idle thrust (ground effect included).
    let c = p.contact().unwrap();
    let thrust = p.rotor_wrench().thrust_n;
    assert!((c.normal_force_n - (M * G - thrust)).abs() < 1e-9);
}

#[test]
fn resting_under_a_small_side_force_does_not_creep() {
    let gear = 0.1;
    let start = VehicleState::at_rest(Vec3::new(0.0, 0.0, -gear));
    let mut prm = params(gear, ground_no_effect());
    // 0.5 N sideways: far below mu m g = 8.8 N.
    prm.force_ned_n = Vec3::new(0.5, -0.3, 0.0);
    prm.torque_frd_nm = Vec3::new(0.01, -0.02, 0.005);
    let mut p = Plant::new(prm, start).unwrap();
    for _ in 0..5000 {
        p.step(&[0.0; MAX_ROTORS], DT);
    }
    let s = p.state();
    assert_eq!(s.pos_ned_m, start.pos_ned_m);
    assert_eq!(s.rot_frd_to_ned, start.rot_frd_to_ned);
    assert!(p.accel_ned_m_s2().norm() < 1e-12);
    assert!(p.ang_accel_frd_rad_s2().norm() < 1e-12);
}

#[test]
fn thrust_above_weight_takes_off() {
    let gear = 0.1;
    let mut p = Plant::new(
        params(gear, ground_no_effect()),
        VehicleState::at_rest(Vec3::new(0.0, 0.0, -gear)),
    )
    .unwrap();
    assert!(p.on_ground());
    // 10 % below the weight: stays.
    let below = [speed_for_thrust(0.9 * M * G); MAX_ROTORS];
    for _ in 0..500 {
        p.step(&below, DT);
    }
    assert!(p.on_ground());
    assert_eq!(p.state().pos_ned_m.z, -gear);
    // 10 % above: lifts off at once and climbs with a = 0.1 g.
    let above = [speed_for_thrust(1.1 * M * G); MAX_ROTORS];
    p.step(&above, DT);
    assert!(!p.on_ground());
    for _ in 1..1000 {
        p.step(&above, DT);
        assert!(!p.on_ground());
    }
    let climbed = -gear - p.state().pos_ned_m.z;
    let expected = 0.5 * 0.1 * G * 1.0 * 1.0;
    assert!((climbed - expected).abs() < 1e-6, "{climbed} vs {expected}");
    assert!((p.gear_height_m().unwrap() - expected).abs() < 1e-6);
    assert!((p.accel_ned_m_s2().z + 0.1 * G).abs() < 1e-9);
    assert!(p.contact().is_none());
}

#[test]
fn takeoff_with_ideal_actuators_and_landing_again() {
    let gear = 0.05;
    let mut p = Plant::new(
        params(gear, Environment::ground()),
        VehicleState::at_rest(Vec3::new(0.0, 0.0, -gear)),
    )
    .unwrap();
    let up = Wrench {
        thrust_n: 1.2 * M * G,
        torque_frd_nm: Vec3::zeros(),
    };
    for _ in 0..500 {
        p.step_wrench(&up, DT);
    }
    assert!(!p.on_ground());
    assert!(p.state().pos_ned_m.z < -gear - 0.1);
    // Thrust cut: falls back, lands, rests.
    for _ in 0..2000 {
        p.step_wrench(&Wrench::default(), DT);
    }
    assert!(p.on_ground());
    assert_eq!(p.state().pos_ned_m.z, -gear);
    assert_eq!(p.state().vel_ned_m_s, Vec3::zeros());
}

#[test]
fn sliding_landing_is_stopped_by_friction() {
    let gear = 0.1;
    let mut start = VehicleState::at_rest(Vec3::new(0.0, 0.0, -gear - 0.2));
    start.vel_ned_m_s = Vec3::new(2.0, 0.0, 1.0);
    let mut p = Plant::new(params(gear, ground_no_effect()), start).unwrap();
    let mut landed_x = None;
    for _ in 0..3000 {
        p.step(&[0.0; MAX_ROTORS], DT);
        if landed_x.is_none() && p.on_ground() {
            landed_x = Some(p.state().pos_ned_m.x);
        }
    }
    let s = p.state();
    assert!(p.on_ground());
    assert_eq!(s.vel_ned_m_s, Vec3::zeros());
    // Coulomb: the impact impulse takes mu * v_z, then a = mu g decelerates the rest.
    let mu = Environment::default().friction_coefficient;
    let x0 = landed_x.unwrap();
    let v_imp = 2.0 - mu * (1.0f64 + 2.0 * G * 0.2).sqrt();
    let slide = v_imp * v_imp / (2.0 * mu * G);
    assert!(
        (s.pos_ned_m.x - x0 - slide).abs() < 0.01,
        "slid {} vs {slide}",
        s.pos_ned_m.x - x0
    );
}

#[test]
fn tilted_touchdown_levels_out_and_keeps_heading() {
    let gear = 0.1;
    let yaw = 0.7;
    let mut start = VehicleState::at_rest(Vec3::new(0.0, 0.0, -gear - 0.05));
    start.rot_frd_to_ned = firmware::so3::rot_from_euler_zyx(0.15, -0.1, yaw);
    start.rate_frd_rad_s = Vec3::new(0.5, -0.3, 0.2);
    let mut p = Plant::new(params(gear, Environment::ground()), start).unwrap();
    for _ in 0..1000 {
        p.step(&[0.0; MAX_ROTORS], DT);
    }
    let s = p.state();
    assert!(p.on_ground());
    let b3 = s.rot_frd_to_ned * Vec3::z();
    assert!((b3 - Vec3::z()).norm() < 1e-6, "still tilted: {b3}");
    assert_eq!(s.rate_frd_rad_s, Vec3::zeros());
    let e = firmware::so3::euler_zyx(&s.rot_frd_to_ned);
    assert!((e.z - yaw).abs() < 0.05, "heading {} vs {yaw}", e.z);
}

#[test]
fn box_top_supports_a_vehicle_above_it_only() {
    let gear = 0.1;
    let table = BoxSurface {
        min_ned_m: Vec3::new(-0.5, -0.5, -0.75),
        max_ned_m: Vec3::new(0.5, 0.5, 0.0),
    };
    let env = Environment {
        ground: true,
        boxes: vec![table],
        ..ground_no_effect()
    };
    // Dropped onto the table.
    let mut p = Plant::new(
        params(gear, env.clone()),
        VehicleState::at_rest(Vec3::new(0.2, 0.1, -0.75 - gear - 0.3)),
    )
    .unwrap();
    for _ in 0..2000 {
        p.step(&[0.0; MAX_ROTORS], DT);
    }
    assert!(p.on_ground());
    assert_eq!(p.contact().unwrap().surface_ned_m, -0.75);
    assert_eq!(p.state().pos_ned_m.z, -0.75 - gear);
    assert_eq!(p.gear_height_m(), Some(0.0));
    // Beside the table: falls to the ground.
    let mut q = Plant::new(
        params(gear, env.clone()),
        VehicleState::at_rest(Vec3::new(1.0, 0.0, -0.75 - gear - 0.3)),
    )
    .unwrap();
    assert!((q.gear_height_m().unwrap() - 1.05).abs() < 1e-12);
    for _ in 0..2000 {
        q.step(&[0.0; MAX_ROTORS], DT);
    }
    assert_eq!(q.contact().unwrap().surface_ned_m, 0.0);
    assert_eq!(q.state().pos_ned_m.z, -gear);
    // Under the table top (gear below it, e.g. flown in sideways): the top does not snap the
    // vehicle up; it lands on the ground.
    let mut r = Plant::new(
        params(gear, env),
        VehicleState::at_rest(Vec3::new(0.0, 0.0, -0.4)),
    )
    .unwrap();
    for _ in 0..2000 {
        r.step(&[0.0; MAX_ROTORS], DT);
    }
    assert_eq!(r.state().pos_ned_m.z, -gear);
}

#[test]
fn contact_is_stable_at_slow_physics_rates_and_with_motor_lag() {
    // 5 ms steps (the plant's longest sub-step) and a lagging motor spinning down at touchdown.
    let gear = 0.1;
    let mut prm = params(gear, Environment::ground());
    prm.motor_time_constant_s = 0.03;
    let mut p = Plant::new(prm, VehicleState::at_rest(Vec3::new(0.0, 0.0, -gear - 0.5))).unwrap();
    p.set_rotor_speeds_rad_s(&[speed_for_thrust(0.8 * M * G); MAX_ROTORS]);
    for _ in 0..1000 {
        p.step(&[0.0; MAX_ROTORS], 5e-3);
    }
    assert!(p.on_ground());
    assert_eq!(p.state().pos_ned_m.z, -gear);
    // A vehicle placed under the ground (set_state) is pushed back onto it at the next step.
    let mut s = p.state();
    s.pos_ned_m.z = 0.3;
    p.set_state(s);
    p.step(&[0.0; MAX_ROTORS], 1e-3);
    assert_eq!(p.state().pos_ned_m.z, -gear);
}
