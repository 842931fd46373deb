//! Unit tests of the plant: hover, free fall, RK4 order, motor lag, contact, ground and ceiling
//! effect, through the public [`Plant`] API only.

use super::rigid_body::all_finite;
use super::*;
use firmware::airframe::Airframe;
use firmware::so3::{rot_from_axis_angle, rot_from_euler_zyx};

const G: f64 = 9.81;

fn iris_inertia() -> Mat3 {
    Mat3::from_diagonal(&Vec3::new(0.029125, 0.029125, 0.055225))
}

fn quad_params() -> PlantParams {
    PlantParams::new(Airframe::quad_x(), 1.5, iris_inertia())
}

fn quad_plant() -> Plant {
    Plant::new(quad_params(), VehicleState::at_rest(Vec3::zeros())).unwrap()
}

fn hover_speed(p: &PlantParams) -> f64 {
    let n = p.airframe.rotor_count() as f64;
    let c_t = p.airframe.rotors()[0].c_t;
    (p.mass_kg * p.gravity_m_s2 / (n * c_t)).sqrt()
}

/// A non-diagonal, physically valid inertia.
fn skew_inertia() -> Mat3 {
    Mat3::new(1.2, 0.1, -0.05, 0.1, 1.5, 0.2, -0.05, 0.2, 2.4)
}

fn state_distance(a: &VehicleState, b: &VehicleState) -> f64 {
    (a.pos_ned_m - b.pos_ned_m).norm()
        + (a.vel_ned_m_s - b.vel_ned_m_s).norm()
        + (a.rot_frd_to_ned - b.rot_frd_to_ned).norm()
        + (a.rate_frd_rad_s - b.rate_frd_rad_s).norm()
}

#[test]
fn free_fall_follows_g_t2_over_2() {
    let mut p = quad_plant();
    let dt = 1e-3;
    for k in 1..=1000 {
        p.step(&[0.0; MAX_ROTORS], dt);
        let t = k as f64 * dt;
        let s = p.state();
        assert!((s.pos_ned_m.z - 0.5 * G * t * t).abs() < 1e-9, "t = {t}");
        assert!((s.vel_ned_m_s.z - G * t).abs() < 1e-9);
    }
    let s = p.state();
    assert!(s.pos_ned_m.xy().norm() < 1e-12 && s.rate_frd_rad_s.norm() < 1e-12);
    assert!((p.accel_ned_m_s2() - Vec3::new(0.0, 0.0, G)).norm() < 1e-12);
    assert_eq!(p.rotor_wrench().thrust_n, 0.0);
}

#[test]
fn hover_speed_keeps_quad_x_still() {
    let params = quad_params();
    let w = hover_speed(&params);
    let cmd = [w; MAX_ROTORS];
    let start = VehicleState::at_rest(Vec3::new(1.0, -2.0, -10.0));
    // Ideal motors, and lagging motors already spun up to hover speed.
    for tau in [0.0, 0.03] {
        let mut params = params.clone();
        params.motor_time_constant_s = tau;
        let mut p = Plant::new(params, start).unwrap();
        p.set_rotor_speeds_rad_s(&cmd);
        for _ in 0..1000 {
            p.step(&cmd, 1e-3);
        }
        let d = state_distance(&p.state(), &start);
        assert!(d < 1e-9, "tau = {tau}: drift {d}");
        assert!(p.accel_ned_m_s2().norm() < 1e-9);
        assert!((p.rotor_wrench().thrust_n - 1.5 * G).abs() < 1e-9);
    }
}

#[test]
fn pure_yaw_torque_spins_up_linearly() {
    let mut p = quad_plant();
    let tau_z = 0.2;
    let i_zz = 0.055225;
    let wrench = Wrench {
        thrust_n: 1.5 * G,
        torque_frd_nm: Vec3::new(0.0, 0.0, tau_z),
    };
    let dt = 1e-3;
    for k in 1..=1000 {
        p.step_wrench(&wrench, dt);
        let t = k as f64 * dt;
        let w = p.state().rate_frd_rad_s;
        assert!((w.z - tau_z * t / i_zz).abs() < 1e-10 * (1.0 + w.z.abs()));
        assert!(w.x.abs() < 1e-15 && w.y.abs() < 1e-15);
    }
    // Yaw angle = 1/2 alpha t^2 (t = 1 s).
    let yaw = firmware::so3::euler_zyx(&p.state().rot_frd_to_ned).z;
    let expected = 0.5 * tau_z / i_zz;
    let wrapped = (expected + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
        - std::f64::consts::PI;
    assert!((yaw - wrapped).abs() < 1e-9, "yaw {yaw} vs {wrapped}");
    // The same through the external torque with the rotors at rest.
    let mut params = quad_params();
    params.torque_frd_nm = Vec3::new(0.0, 0.0, tau_z);
    let mut q = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
    for _ in 0..1000 {
        q.step(&[0.0; MAX_ROTORS], dt);
    }
    assert!((q.state().rate_frd_rad_s.z - tau_z / i_zz).abs() < 1e-10);
}

fn kinetic_energy_and_momentum(p: &Plant) -> (f64, Vec3) {
    let s = p.state();
    let i = p.params().inertia_frd_kgm2;
    let w = s.rate_frd_rad_s;
    (0.5 * w.dot(&(i * w)), s.rot_frd_to_ned * (i * w))
}

#[test]
fn torque_free_spin_conserves_energy_and_world_momentum() {
    let mut params = PlantParams::new(Airframe::quad_x(), 1.5, skew_inertia());
    params.gravity_m_s2 = 0.0;
    let mut start = VehicleState::at_rest(Vec3::zeros());
    start.rate_frd_rad_s = Vec3::new(1.0, 0.5, 2.0); // not along a principal axis
    let mut p = Plant::new(params, start).unwrap();
    let (e0, l0) = kinetic_energy_and_momentum(&p);
    let zero = Wrench::default();
    let mut max_rate_change: f64 = 0.0;
    for _ in 0..10_000 {
        p.step_wrench(&zero, 1e-3);
        let (e, l) = kinetic_energy_and_momentum(&p);
        assert!((e - e0).abs() < 1e-6 * e0, "energy {e} vs {e0}");
        assert!((l - l0).norm() < 1e-6 * l0.norm(), "momentum {l} vs {l0}");
        max_rate_change =
            max_rate_change.max((p.state().rate_frd_rad_s - start.rate_frd_rad_s).norm());
    }
    // The body rate really moves (the case is not trivially steady).
    assert!(max_rate_change > 0.1, "{max_rate_change}");
    let r = p.state().rot_frd_to_ned;
    assert!((r.transpose() * r - Mat3::identity()).amax() < 1e-12);
    assert!((p.attitude().norm() - 1.0).abs() < 1e-14);
}

#[test]
fn attitude_quaternion_stays_unit_on_a_fast_tumble() {
    let mut p = Plant::new(
        PlantParams::new(Airframe::quad_x(), 1.5, skew_inertia()),
        VehicleState::at_rest(Vec3::zeros()),
    )
    .unwrap();
    let mut s = p.state();
    s.rate_frd_rad_s = Vec3::new(20.0, -15.0, 25.0);
    p.set_state(s);
    for _ in 0..2000 {
        p.step_wrench(&Wrench::default(), MAX_SUBSTEP_S);
        let n = p.att_frd_to_ned.quaternion().norm();
        assert!((n - 1.0).abs() < 1e-12, "quaternion norm {n}");
    }
    let r = p.state().rot_frd_to_ned;
    assert!((r.transpose() * r - Mat3::identity()).amax() < 1e-12);
    assert!((r.determinant() - 1.0).abs() < 1e-12);
}

#[test]
fn external_force_gives_f_over_m() {
    let f = Vec3::new(0.5, -0.3, 0.2);
    let mut params = quad_params();
    params.force_ned_n = f;
    params.gravity_m_s2 = 0.0;
    let mut p = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
    let a = f / 1.5;
    assert!((p.accel_ned_m_s2() - a).norm() < 1e-15);
    for _ in 0..500 {
        p.step(&[0.0; MAX_ROTORS], 1e-3);
    }
    let s = p.state();
    assert!((p.accel_ned_m_s2() - a).norm() < 1e-15);
    assert!((s.vel_ned_m_s - a * 0.5).norm() < 1e-12);
    assert!((s.pos_ned_m - a * 0.125).norm() < 1e-12);
    // With gravity and hover thrust the force is all that is left.
    let mut params = quad_params();
    params.force_ned_n = f;
    let w_hover = hover_speed(&params);
    let mut p = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
    p.step(&[w_hover; MAX_ROTORS], 1e-3);
    assert!((p.accel_ned_m_s2() - a).norm() < 1e-9);
}

#[test]
fn motor_lag_reaches_63_percent_at_tau() {
    let tau = 0.05;
    let mut params = quad_params();
    params.motor_time_constant_s = tau;
    let mut p = Plant::new(params.clone(), VehicleState::at_rest(Vec3::zeros())).unwrap();
    let cmd = [1000.0; MAX_ROTORS];
    let dt = 1e-3;
    for _ in 0..50 {
        p.step(&cmd, dt);
    }
    let expected = 1000.0 * (1.0 - (-1.0f64).exp());
    for w in &p.rotor_speeds_rad_s()[..4] {
        assert!((w - expected).abs() < 1e-9, "{w} vs {expected}");
        assert!((w / 1000.0 - 0.632).abs() < 1e-3);
    }
    // One long call (sub-stepped) lands on the same exact solution.
    let mut q = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
    q.step(&cmd, tau);
    assert!((q.rotor_speeds_rad_s()[0] - expected).abs() < 1e-9);
    // tau = 0: the speed is the command at once.
    let mut r = quad_plant();
    r.step(&cmd, dt);
    assert_eq!(r.rotor_speeds_rad_s()[0], 1000.0);
}

#[test]
fn lagging_thrust_is_integrated_inside_the_step() {
    // Level, no gravity: v_z(t) = -(n c_T / m) * integral of w(t)^2, w = c (1 - exp(-t/tau)).
    let tau = 0.04;
    let c = 900.0;
    let mut params = quad_params();
    params.motor_time_constant_s = tau;
    params.gravity_m_s2 = 0.0;
    let mut p = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
    let t_end = 0.2;
    for _ in 0..200 {
        p.step(&[c; MAX_ROTORS], 1e-3);
    }
    let e1 = (-t_end / tau).exp();
    let integral = c * c * (t_end - 2.0 * tau * (1.0 - e1) + 0.5 * tau * (1.0 - e1 * e1));
    let k = 4.0 * Airframe::quad_x().rotors()[0].c_t / 1.5;
    // RK4 on v_dot(t) is Simpson's rule: error ~ h^4/2880 |f'''(T) - f'''(0)| ~ 4e-10 here.
    // Holding the start-of-step speed instead would be off by ~1e-3.
    let vz = p.state().vel_ned_m_s.z;
    assert!(
        (vz + k * integral).abs() < 1e-8,
        "{vz} vs {}",
        -k * integral
    );
}

/// Final state after `t_end` of a tumbling, thrusting vehicle stepped at `dt`.
fn rotating_run(dt: f64, t_end: f64, rotors: bool) -> VehicleState {
    let mut params = PlantParams::new(Airframe::quad_x(), 1.5, skew_inertia() * 0.05);
    params.force_ned_n = Vec3::new(0.3, -0.2, 0.1);
    params.torque_frd_nm = Vec3::new(0.01, 0.0, -0.02);
    params.motor_time_constant_s = 0.03;
    let mut start = VehicleState::at_rest(Vec3::zeros());
    start.rot_frd_to_ned = rot_from_euler_zyx(0.3, -0.2, 0.5);
    start.rate_frd_rad_s = Vec3::new(4.0, -3.0, 6.0);
    let mut p = Plant::new(params, start).unwrap();
    let wrench = Wrench {
        thrust_n: 12.0,
        torque_frd_nm: Vec3::new(0.05, -0.03, 0.02),
    };
    let mut cmd = [0.0; MAX_ROTORS];
    cmd[..4].copy_from_slice(&[700.0, 650.0, 900.0, 800.0]);
    let n = (t_end / dt).round() as usize;
    for _ in 0..n {
        if rotors {
            p.step(&cmd, dt);
        } else {
            p.step_wrench(&wrench, dt);
        }
    }
    p.state()
}

#[test]
fn rk4_is_fourth_order() {
    let t_end = 1.0;
    for rotors in [false, true] {
        let reference = rotating_run(1.0 / 8000.0, t_end, rotors);
        let err = |dt: f64| state_distance(&rotating_run(dt, t_end, rotors), &reference);
        let (e4, e2, e1) = (err(0.004), err(0.002), err(0.001));
        let (r1, r2) = (e4 / e2, e2 / e1);
        assert!(e4 > 1e-8, "error too small to measure: {e4}");
        for r in [r1, r2] {
            assert!(
                (13.0..19.0).contains(&r),
                "rotors {rotors}: ratios {r1} {r2} ({e4} {e2} {e1})"
            );
        }
    }
}

#[test]
fn rotor_wrench_is_effectiveness_times_speed_squared() {
    for name in firmware::airframe::PRESET_NAMES {
        let af = Airframe::preset(name).unwrap();
        let params = PlantParams::new(af, 2.0, iris_inertia());
        let mut p = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
        let mut cmd = [0.0; MAX_ROTORS];
        for (i, c) in cmd.iter_mut().enumerate().take(af.rotor_count()) {
            *c = 300.0 + 61.0 * i as f64 + 17.0 * ((i * i) % 5) as f64;
        }
        p.step(&cmd, 1e-3);
        let w = p.rotor_speeds_rad_s();
        assert_eq!(w, cmd);
        let w2 = nalgebra::SVector::<f64, MAX_ROTORS>::from_fn(|i, _| w[i] * w[i]);
        let expected = af.effectiveness() * w2;
        let got = p.rotor_wrench().as_vector();
        assert!(
            (got - expected).amax() < 1e-12 * expected.amax(),
            "{name}: {got} vs {expected}"
        );
        let thrusts: f64 = p.rotor_thrusts_n().iter().sum();
        assert!((thrusts - expected[0]).abs() < 1e-12 * expected[0]);
    }
}

#[test]
fn thrust_gains_scale_thrust_and_its_moment_only() {
    let mut p = quad_plant();
    let w = 700.0;
    p.set_rotor_speeds_rad_s(&[w; MAX_ROTORS]);
    let base = p.rotor_wrench();
    assert!(base.torque_frd_nm.norm() < 1e-12);
    let mut gains = [1.0; MAX_ROTORS];
    gains[0] = 1.2; // rotor 1: front right (x = 0.13, y = 0.22), CCW
    p.set_rotor_thrust_gains(gains);
    let t1 = Airframe::quad_x().rotors()[0].c_t * w * w;
    let got = p.rotor_wrench();
    assert!((got.thrust_n - base.thrust_n - 0.2 * t1).abs() < 1e-12);
    let expected_torque = Vec3::new(-0.22 * 0.2 * t1, 0.13 * 0.2 * t1, 0.0);
    assert!((got.torque_frd_nm - expected_torque).norm() < 1e-12);
    assert!((p.rotor_thrusts_n()[0] - 1.2 * t1).abs() < 1e-12);
    p.set_rotor_thrust_gains([f64::NAN; MAX_ROTORS]);
    assert_eq!(p.rotor_thrust_gains(), [1.0; MAX_ROTORS]);
    p.set_rotor_thrust_gains([-3.0; MAX_ROTORS]);
    assert_eq!(p.rotor_wrench().thrust_n, 0.0);
}

#[test]
fn commands_are_clamped_and_non_finite_ones_are_omega_min() {
    let rotors = Airframe::quad_x();
    let af = Airframe::new(rotors.rotors(), 100.0, 1000.0).unwrap();
    let params = PlantParams::new(af, 1.5, iris_inertia());
    let mut p = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
    assert_eq!(p.rotor_speeds_rad_s(), [100.0; MAX_ROTORS]);
    let mut cmd = [500.0; MAX_ROTORS];
    cmd[0] = f64::NAN;
    cmd[1] = f64::INFINITY;
    cmd[2] = 5000.0;
    cmd[3] = -20.0;
    p.step(&cmd, 1e-3);
    assert_eq!(&p.rotor_speeds_rad_s()[..4], &[100.0, 100.0, 1000.0, 100.0]);
    assert!(all_finite(&p.state().pos_ned_m) && all_finite(&p.accel_ned_m_s2()));
    // Non-finite wrench components count as zero.
    p.step_wrench(
        &Wrench {
            thrust_n: f64::NAN,
            torque_frd_nm: Vec3::new(f64::INFINITY, 0.0, 0.0),
        },
        1e-3,
    );
    assert_eq!(p.rotor_wrench(), Wrench::default());
    assert!(state_is_finite(&p.state()));
}

fn state_is_finite(s: &VehicleState) -> bool {
    all_finite(&s.pos_ned_m)
        && all_finite(&s.vel_ned_m_s)
        && all_finite(&s.rate_frd_rad_s)
        && s.rot_frd_to_ned.iter().all(|v| v.is_finite())
}

#[test]
fn bad_dt_does_nothing_and_long_dt_is_substepped() {
    let mut p = quad_plant();
    let before = p.state();
    for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        p.step(&[0.0; MAX_ROTORS], dt);
        p.step_wrench(&Wrench::default(), dt);
    }
    assert_eq!(p.state(), before);
    // A tumbling vehicle stepped by 2 s in one call stays finite and matches 1 ms steps.
    let mut start = VehicleState::at_rest(Vec3::zeros());
    start.rate_frd_rad_s = Vec3::new(3.0, 1.0, -2.0);
    let mut a = quad_plant();
    a.set_state(start);
    let mut b = a.clone();
    a.step(&[800.0; MAX_ROTORS], 2.0);
    for _ in 0..2000 {
        b.step(&[800.0; MAX_ROTORS], 1e-3);
    }
    assert!(state_is_finite(&a.state()));
    assert!(state_distance(&a.state(), &b.state()) < 1e-6);
}

#[test]
fn invalid_parameters_and_states_are_refused() {
    let ok = quad_params();
    let rest = VehicleState::at_rest(Vec3::zeros());
    type Breaker = fn(&mut PlantParams);
    let cases: [(Breaker, PlantError); 9] = [
        (|p| p.mass_kg = 0.0, PlantError::Mass),
        (|p| p.mass_kg = f64::NAN, PlantError::Mass),
        (|p| p.inertia_frd_kgm2[(2, 2)] = -1.0, PlantError::Inertia),
        (|p| p.inertia_frd_kgm2[(0, 1)] = 0.01, PlantError::Inertia),
        (
            |p| p.motor_time_constant_s = -0.1,
            PlantError::MotorTimeConstant,
        ),
        (
            |p| p.force_ned_n.x = f64::INFINITY,
            PlantError::ExternalForce,
        ),
        (|p| p.torque_frd_nm.y = f64::NAN, PlantError::ExternalTorque),
        (|p| p.gravity_m_s2 = f64::NAN, PlantError::Gravity),
        (
            |p| p.airframe.omega_max_rad_s = -1.0,
            PlantError::SpeedLimits,
        ),
    ];
    for (break_it, err) in cases {
        let mut p = ok.clone();
        break_it(&mut p);
        assert_eq!(Plant::new(p.clone(), rest).err(), Some(err));
        assert_eq!(p.validate(), Err(err));
    }
    let mut bad = rest;
    bad.rot_frd_to_ned[(0, 0)] = 2.0;
    assert_eq!(Plant::new(ok.clone(), bad).err(), Some(PlantError::State));
    bad.rot_frd_to_ned = -Mat3::identity(); // orthogonal, det -1
    assert_eq!(Plant::new(ok.clone(), bad).err(), Some(PlantError::State));
    bad = rest;
    bad.vel_ned_m_s.y = f64::NAN;
    let mut p = Plant::new(ok.clone(), rest).unwrap();
    assert_eq!(p.try_set_state(bad), Err(PlantError::State));
    assert_eq!(p.state(), rest);
    let mut broken = ok.clone();
    broken.mass_kg = -1.0;
    assert_eq!(p.set_params(broken), Err(PlantError::Mass));
    assert_eq!(p.params(), &ok);
}

#[test]
#[should_panic(expected = "params_mut")]
fn invalid_params_through_params_mut_panic_at_next_step() {
    let mut p = quad_plant();
    p.params_mut().mass_kg = 0.0;
    p.step(&[0.0; MAX_ROTORS], 1e-3);
}

#[test]
fn params_mut_and_set_state_take_effect() {
    let mut p = quad_plant();
    let r = rot_from_axis_angle(&Vec3::new(0.0, 0.6, 0.8), 0.7);
    let mut s = VehicleState::at_rest(Vec3::new(1.0, 2.0, -3.0));
    s.rot_frd_to_ned = r;
    s.vel_ned_m_s = Vec3::new(0.1, 0.0, 0.0);
    p.set_state(s);
    assert!(state_distance(&p.state(), &s) < 1e-14);
    p.params_mut().gravity_m_s2 = 0.0;
    p.params_mut().force_ned_n = Vec3::new(0.0, 3.0, 0.0);
    p.step(&[0.0; MAX_ROTORS], 1e-3);
    assert!((p.accel_ned_m_s2() - Vec3::new(0.0, 2.0, 0.0)).norm() < 1e-12);
    // Tilted hover thrust: the acceleration points along -R e3 (plus g).
    let mut q = quad_plant();
    q.set_state(s);
    let w = hover_speed(q.params());
    q.step(&[w; MAX_ROTORS], 1e-3);
    let z_body = q.state().rot_frd_to_ned.column(2).into_owned();
    let a = q.accel_ned_m_s2();
    assert!((a - (Vec3::new(0.0, 0.0, G) - z_body * G)).norm() < 1e-9);
}
