//! Unit tests of the disturbances (drag, gust, payload, external wrench), the rotor faults and
//! the presets, through the public [`Plant`] API (and the gust process directly for its
//! statistics).

use super::disturbance::Gust;
use super::*;
use firmware::airframe::Airframe;

const G: f64 = 9.81;

fn quad_params() -> PlantParams {
    presets::preset("quad-x").unwrap().plant_params()
}

fn plant_at_rest(p: PlantParams) -> Plant {
    Plant::new(p, VehicleState::at_rest(Vec3::new(0.0, 0.0, -10.0))).unwrap()
}

fn hover_speed(p: &PlantParams, mass_kg: f64) -> f64 {
    let n = p.airframe.rotor_count() as f64;
    (mass_kg * G / (n * p.airframe.rotors()[0].c_t)).sqrt()
}

fn wind(v: Vec3) -> Disturbance {
    Disturbance {
        wind_ned_m_s: v,
        ..Disturbance::default()
    }
}

#[test]
fn drag_is_quadratic_in_the_air_relative_velocity_and_opposes_it() {
    let mut p = plant_at_rest(quad_params());
    assert_eq!(p.drag_force_ned_n(), Vec3::zeros(), "still air, at rest");
    p.set_disturbance(wind(Vec3::new(4.0, 0.0, 0.0))).unwrap();
    let expected = 0.5 * AIR_DENSITY_KG_M3 * DEFAULT_DRAG_AREA_M2 * 16.0;
    let f = p.drag_force_ned_n();
    assert!(
        (f.x - expected).abs() < 1e-12 && f.y == 0.0 && f.z == 0.0,
        "{f}"
    );
    assert!((expected - 0.49).abs() < 1e-3, "documented 0.49 N at 4 m/s");
    // It enters the dynamics: horizontal acceleration F / m (rotors off, free fall otherwise).
    let a = p.accel_ned_m_s2();
    assert!((a.x - expected / 1.5).abs() < 1e-12, "{a}");
    // Twice the relative speed gives four times the force.
    p.set_disturbance(wind(Vec3::new(8.0, 0.0, 0.0))).unwrap();
    assert!((p.drag_force_ned_n().x - 4.0 * expected).abs() < 1e-12);
    // Moving with the air: no drag.
    let mut s = p.state();
    s.vel_ned_m_s = Vec3::new(8.0, 0.0, 0.0);
    p.set_state(s);
    assert!(p.drag_force_ned_n().norm() < 1e-12);
    // Moving through still air: drag against the motion.
    p.set_disturbance(Disturbance::default()).unwrap();
    let d = p.drag_force_ned_n();
    assert!(d.x < 0.0 && (d.x + 4.0 * expected).abs() < 1e-12, "{d}");
}

#[test]
fn no_drag_area_means_no_air() {
    let params = PlantParams::new(Airframe::quad_x(), 1.5, Mat3::identity() * 0.03);
    assert_eq!(params.drag_area_m2, 0.0);
    let mut p = plant_at_rest(params);
    p.set_disturbance(wind(Vec3::new(10.0, 0.0, 0.0))).unwrap();
    assert_eq!(p.drag_force_ned_n(), Vec3::zeros());
}

#[test]
fn wind_pushes_a_hovering_plant_downwind() {
    let params = quad_params();
    let w = hover_speed(&params, params.mass_kg);
    let mut p = plant_at_rest(params);
    p.set_rotor_speeds_rad_s(&[w; firmware::airframe::MAX_ROTORS]);
    p.set_disturbance(wind(Vec3::new(0.0, -4.0, 0.0))).unwrap();
    for _ in 0..100 {
        p.step(&[w; firmware::airframe::MAX_ROTORS], 0.01);
    }
    let s = p.state();
    assert!(
        s.vel_ned_m_s.y < -0.15 && s.vel_ned_m_s.y > -4.0,
        "{}",
        s.vel_ned_m_s
    );
    assert!(s.pos_ned_m.x.abs() < 1e-9 && (s.pos_ned_m.z + 10.0).abs() < 1e-6);
}

fn gust_trace(seed: u64, steps: usize) -> Vec<Vec3> {
    let mut p = plant_at_rest(quad_params());
    p.set_disturbance(Disturbance {
        gust_amplitude_m_s: 2.0,
        gust_seed: seed,
        ..Disturbance::default()
    })
    .unwrap();
    (0..steps)
        .map(|_| {
            p.step(&[0.0; firmware::airframe::MAX_ROTORS], 0.004);
            p.gust_ned_m_s()
        })
        .collect()
}

#[test]
fn gust_is_deterministic_per_seed() {
    let a = gust_trace(42, 500);
    assert_eq!(a, gust_trace(42, 500), "same seed, same steps, same gusts");
    assert_ne!(a, gust_trace(43, 500), "another seed, other gusts");
    assert!(a.iter().all(|g| g.norm() > 0.0 && g.norm() < 20.0));
    // A new seed restarts the process at 0; an amplitude change keeps its state (scaled).
    let mut p = plant_at_rest(quad_params());
    let mut d = Disturbance {
        gust_amplitude_m_s: 1.0,
        gust_seed: 5,
        ..Disturbance::default()
    };
    p.set_disturbance(d).unwrap();
    p.step(&[0.0; firmware::airframe::MAX_ROTORS], 0.1);
    let g1 = p.gust_ned_m_s();
    d.gust_amplitude_m_s = 2.0;
    p.set_disturbance(d).unwrap();
    assert!((p.gust_ned_m_s() - g1 * 2.0).norm() < 1e-12);
    d.gust_seed = 6;
    p.set_disturbance(d).unwrap();
    assert_eq!(p.gust_ned_m_s(), Vec3::zeros());
}

#[test]
fn gust_has_unit_variance_and_its_correlation_time() {
    let mut g = Gust::new(1);
    let h = 0.05;
    let n = 400_000; // 20 000 s, 10 000 correlation times
    let lag = (GUST_TIME_CONSTANT_S / h).round() as usize;
    let mut xs = Vec::with_capacity(n);
    for _ in 0..n {
        g.step(h);
        xs.push(g.unit().x);
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    let cov = (0..n - lag)
        .map(|i| (xs[i] - mean) * (xs[i + lag] - mean))
        .sum::<f64>()
        / (n - lag) as f64;
    assert!(mean.abs() < 0.05, "mean {mean}");
    assert!((var - 1.0).abs() < 0.1, "variance {var}");
    let rho = cov / var;
    assert!(
        (rho - (-1.0f64).exp()).abs() < 0.05,
        "autocorrelation at T: {rho}"
    );
}

#[test]
fn payload_adds_mass_and_bad_values_change_nothing() {
    let params = quad_params();
    let w = hover_speed(&params, params.mass_kg);
    let mut p = plant_at_rest(params);
    p.set_rotor_speeds_rad_s(&[w; firmware::airframe::MAX_ROTORS]);
    assert!(p.accel_ned_m_s2().norm() < 1e-9, "hovering");
    let d = Disturbance {
        payload_kg: 0.3,
        ..Disturbance::default()
    };
    p.set_disturbance(d).unwrap();
    assert_eq!(p.true_mass_kg(), 1.8);
    // Thrust m g of 1.5 kg on 1.8 kg: a = g (1 - 1.5 / 1.8) downwards.
    let expected = G * (1.0 - 1.5 / 1.8);
    assert!((p.accel_ned_m_s2().z - expected).abs() < 1e-9);
    for bad in [-5.0, f64::NAN, f64::INFINITY, 15.0, 1e9] {
        let e = p.set_disturbance(Disturbance {
            payload_kg: bad,
            ..Disturbance::default()
        });
        assert_eq!(e, Err(PlantError::Payload), "payload {bad}");
        assert_eq!(p.disturbance(), d, "unchanged after {bad}");
    }
    // Dropping it: back to hover.
    p.set_disturbance(Disturbance::default()).unwrap();
    assert!(p.accel_ned_m_s2().norm() < 1e-9);
}

#[test]
fn out_of_range_disturbances_are_refused_without_change() {
    let mut p = plant_at_rest(quad_params());
    let nan = Vec3::new(f64::NAN, 0.0, 0.0);
    let cases = [
        (wind(nan), PlantError::Wind),
        (wind(Vec3::new(0.0, 51.0, 0.0)), PlantError::Wind),
        (
            Disturbance {
                gust_amplitude_m_s: -1.0,
                ..Disturbance::default()
            },
            PlantError::Gust,
        ),
        (
            Disturbance {
                gust_amplitude_m_s: 21.0,
                ..Disturbance::default()
            },
            PlantError::Gust,
        ),
        (
            Disturbance {
                ext_force_ned_n: nan,
                ..Disturbance::default()
            },
            PlantError::ExternalForce,
        ),
        (
            Disturbance {
                ext_force_ned_n: Vec3::new(0.0, 0.0, 2000.0),
                ..Disturbance::default()
            },
            PlantError::ExternalForce,
        ),
        (
            Disturbance {
                ext_torque_frd_nm: Vec3::new(0.0, f64::INFINITY, 0.0),
                ..Disturbance::default()
            },
            PlantError::ExternalTorque,
        ),
    ];
    let before = p.state();
    for (d, err) in cases {
        assert_eq!(p.set_disturbance(d), Err(err), "{d:?}");
        assert_eq!(p.disturbance(), Disturbance::default());
        assert_eq!(p.state(), before);
    }
}

#[test]
fn external_wrench_adds_to_the_parameters_wrench() {
    let mut params = quad_params();
    params.force_ned_n = Vec3::new(0.3, 0.0, 0.0);
    let mut p = plant_at_rest(params);
    p.set_disturbance(Disturbance {
        ext_force_ned_n: Vec3::new(0.3, 0.6, 0.0),
        ext_torque_frd_nm: Vec3::new(0.0, 0.0, 0.011045),
        ..Disturbance::default()
    })
    .unwrap();
    let a = p.accel_ned_m_s2();
    assert!(
        (a.x - 0.6 / 1.5).abs() < 1e-12 && (a.y - 0.6 / 1.5).abs() < 1e-12,
        "{a}"
    );
    // Yaw: 0.011045 N m on Izz 0.055225 kg m^2 = 0.2 rad/s^2 (rotors at omega_min: balanced).
    assert!((p.ang_accel_frd_rad_s2().z - 0.2).abs() < 1e-9);
}

fn stepped(p: &mut Plant, cmd: f64, seconds: f64) {
    let n = (seconds / 0.002).round() as usize;
    for _ in 0..n {
        p.step(&[cmd; firmware::airframe::MAX_ROTORS], 0.002);
    }
}

#[test]
fn rotor_faults_off_stuck_slow_show_in_the_true_speeds() {
    let params = quad_params();
    let w = hover_speed(&params, params.mass_kg);
    let mut p = plant_at_rest(params);
    p.set_rotor_speeds_rad_s(&[w; firmware::airframe::MAX_ROTORS]);
    assert_eq!(
        p.rotor_faults(),
        [RotorFault::Healthy; firmware::airframe::MAX_ROTORS]
    );

    p.set_rotor_fault(0, RotorFault::Off).unwrap();
    p.set_rotor_fault(1, RotorFault::Stuck).unwrap();
    p.set_rotor_fault(2, RotorFault::Slow).unwrap();
    let f = p.rotor_faults();
    assert_eq!(
        &f[..4],
        &[
            RotorFault::Off,
            RotorFault::Stuck,
            RotorFault::Slow,
            RotorFault::Healthy
        ]
    );
    // Command more than hover: the healthy rotor follows, the others show their fault.
    let cmd = 1000.0;
    stepped(&mut p, cmd, 0.5); // 25 motor time constants
    let speeds = p.rotor_speeds_rad_s();
    assert!(speeds[0] < 1e-6, "off spins down to 0: {}", speeds[0]);
    assert!((speeds[1] - w).abs() < 1e-9, "stuck at {w}: {}", speeds[1]);
    let slow = cmd * core::f64::consts::FRAC_1_SQRT_2;
    assert!((speeds[2] - slow).abs() < 1e-6, "slow: {}", speeds[2]);
    assert!((speeds[3] - cmd).abs() < 1e-6, "healthy: {}", speeds[3]);
    let t = p.rotor_thrusts_n();
    let c_t = p.params().airframe.rotors()[0].c_t;
    assert!(t[0] < 1e-9);
    assert!(
        (t[2] - 0.5 * c_t * cmd * cmd).abs() < 1e-6,
        "slow = half thrust"
    );
    // Off spins down through the motor lag, not at once.
    let mut q = plant_at_rest(quad_params());
    q.set_rotor_speeds_rad_s(&[w; firmware::airframe::MAX_ROTORS]);
    q.set_rotor_fault(3, RotorFault::Off).unwrap();
    stepped(&mut q, w, 0.02); // one time constant
    let w3 = q.rotor_speeds_rad_s()[3];
    assert!((w3 - w * (-1.0f64).exp()).abs() < 1e-6 * w, "{w3}");
    // Healthy again: follows the command.
    p.set_rotor_fault(0, RotorFault::Healthy).unwrap();
    p.set_rotor_fault(1, RotorFault::Healthy).unwrap();
    p.set_rotor_fault(2, RotorFault::Healthy).unwrap();
    stepped(&mut p, cmd, 0.5);
    assert!(p.rotor_speeds_rad_s()[..4]
        .iter()
        .all(|s| (s - cmd).abs() < 1e-6));
}

#[test]
fn rotor_fault_index_out_of_range_is_refused() {
    let mut p = plant_at_rest(quad_params());
    for i in [4, 7, 12, usize::MAX] {
        assert_eq!(
            p.set_rotor_fault(i, RotorFault::Off),
            Err(PlantError::RotorIndex)
        );
    }
    assert_eq!(
        p.rotor_faults(),
        [RotorFault::Healthy; firmware::airframe::MAX_ROTORS]
    );
    let mut octo = plant_at_rest(presets::preset("octo-x").unwrap().plant_params());
    assert!(octo.set_rotor_fault(7, RotorFault::Off).is_ok());
    assert_eq!(
        octo.set_rotor_fault(8, RotorFault::Off),
        Err(PlantError::RotorIndex)
    );
}

#[test]
fn presets_are_consistent() {
    let get = |n: &str| presets::preset(n).unwrap();
    assert!(presets::preset("tri-y").is_none());
    let (quad, plus, hexa, octo) = (
        get("quad-x"),
        get("quad-plus"),
        get("hexa-x"),
        get("octo-x"),
    );
    assert_eq!(quad.mass_kg, 1.5);
    assert_eq!(
        quad.inertia_frd_kgm2.diagonal(),
        Vec3::new(0.029125, 0.029125, 0.055225)
    );
    assert_eq!(plus.mass_kg, 1.5);
    for (small, big) in [(&quad, &hexa), (&hexa, &octo), (&plus, &hexa)] {
        assert!(big.mass_kg > small.mass_kg);
        for k in 0..3 {
            assert!(big.inertia_frd_kgm2[(k, k)] > small.inertia_frd_kgm2[(k, k)]);
        }
        assert!(big.airframe.rotor_count() > small.airframe.rotor_count());
    }
    for (v, n) in [(&quad, 4), (&plus, 4), (&hexa, 6), (&octo, 8)] {
        assert_eq!(v.airframe.rotor_count(), n);
        let params = v.plant_params();
        params.validate().unwrap();
        assert_eq!(params.drag_area_m2, DEFAULT_DRAG_AREA_M2);
        let hover = v.mass_kg * G / v.airframe.max_thrust_n();
        assert!(
            (0.4..0.6).contains(&hover),
            "hover at {hover} of max thrust"
        );
        let i = v.inertia_frd_kgm2;
        assert!(i[(2, 2)] <= i[(0, 0)] + i[(1, 1)], "a real body");
    }
}
