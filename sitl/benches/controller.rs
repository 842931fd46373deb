//! Cost of the control path and of a whole seed Ex. 5 flight.
//!
//! - `geometric_alloc_quad_x`, `geometric_alloc_octo_x`: one geometric controller step (seed
//!   eq. 47-59 with the closed-loop R_d derivatives) plus control allocation to rotor speeds, at a
//!   state slightly off the Ex. 5 reference mid-flight (unsaturated allocation: the 1 kHz path);
//!   `geometric_step` is the controller alone.
//! - `ex5_closed_loop_20s`: the 20 s Ex. 5 flight at 1 kHz (20 000 reference samples, controller
//!   steps and plant steps with ideal actuators, as `octolink run scenarios/seed/ex5-geometric.toml`
//!   does), without recording. Real-time factor = 20 s / reported time; the throughput line gives
//!   controller steps per second (real-time factor = that / 1000).
//! - `ex5_run_scenario_20s`: the same flight through `sitl::headless::runner::run_scenario`, i.e. with the
//!   recorder (statistics of every step, one row kept in ten): the difference is the recording.
//!
//! Run: `cargo bench -p sitl --bench controller -- --warm-up-time 1 --measurement-time 3`.
use std::path::PathBuf;
use std::time::Instant;

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use firmware::airframe::Airframe;
use firmware::allocation::Allocator;
use firmware::control::geometric::{GeometricController, GeometricGains, GeometricParams};
use firmware::so3::rot_from_euler_zyx;
use firmware::state::VehicleState;
use firmware::trajectory::{LineTrajectory, TimeLaw};
use firmware::{Mat3, Vec3};
use sitl::headless::runner::{initial_state, run_scenario, Reference};
use sitl::headless::scenario::Scenario;
use sitl::physics::plant::{Plant, PlantParams};

fn seed_params() -> GeometricParams {
    GeometricParams {
        mass_kg: 1.5,
        inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(1.2416, 1.2416, 2.4832)),
        gains: GeometricGains::seed(),
        max_tilt_rad: None,
    }
}

fn seed_line() -> LineTrajectory {
    LineTrajectory {
        start_ned_m: Vec3::new(0.0, 0.0, 1.0),
        end_ned_m: Vec3::new(1.0, 1.0, 4.0),
        start_yaw_rad: 0.0,
        end_yaw_rad: 20f64.to_radians(),
        duration_s: 20.0,
        law: TimeLaw::Quintic,
    }
}

fn ex5_scenario() -> Scenario {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/seed/ex5-geometric.toml");
    Scenario::from_file(&path).expect("scenarios/seed/ex5-geometric.toml loads")
}

fn bench_step(c: &mut Criterion) {
    let controller = GeometricController::new(seed_params());
    let reference = seed_line().sample(7.3);
    // Errors of the size Ex. 5 flies with (1e-5 m, 1e-5 rad): the allocation is not saturated.
    let state = VehicleState {
        pos_ned_m: reference.pos_ned_m + Vec3::new(1e-5, -2e-5, 5e-6),
        vel_ned_m_s: reference.vel_ned_m_s + Vec3::new(-1e-5, 0.0, 2e-5),
        rot_frd_to_ned: rot_from_euler_zyx(1e-5, -2e-5, reference.yaw_rad + 5e-6),
        rate_frd_rad_s: Vec3::new(1e-4, -2e-4, 5e-4),
    };
    let zero = Vec3::zeros();
    c.bench_function("geometric_step", |b| {
        b.iter(|| {
            controller.update(
                black_box(&state),
                black_box(&reference),
                black_box(&zero),
                black_box(&zero),
            )
        })
    });
    for (name, airframe) in [
        ("geometric_alloc_quad_x", Airframe::quad_x()),
        (
            "geometric_alloc_octo_x",
            Airframe::preset("octo-x").expect("preset"),
        ),
    ] {
        let allocator = Allocator::new(&airframe);
        let out = controller.update(&state, &reference, &zero, &zero);
        assert!(!allocator.allocate(&out.wrench).saturated, "{name}");
        c.bench_function(name, |b| {
            b.iter(|| {
                let out = controller.update(
                    black_box(&state),
                    black_box(&reference),
                    black_box(&zero),
                    black_box(&zero),
                );
                allocator.allocate(&out.wrench).omega_rad_s
            })
        });
    }
}

/// The Ex. 5 loop of `sitl::headless::runner::run_scenario` without the recorder: returns the final position
/// error (so that nothing is optimised away).
fn ex5_closed_loop(sc: &Scenario) -> f64 {
    let inertia = Mat3::from_diagonal(&Vec3::from(sc.vehicle.inertia_kgm2));
    let c = &sc.controller;
    let controller = GeometricController::new(GeometricParams {
        mass_kg: sc.vehicle.mass_kg,
        inertia_frd_kgm2: inertia,
        gains: GeometricGains {
            kp: Vec3::from(c.kp),
            kv: Vec3::from(c.kv),
            kr: Vec3::from(c.kr),
            kw: Vec3::from(c.kw),
        },
        max_tilt_rad: None,
    });
    let params = PlantParams::new(
        sc.plant_airframe().expect("airframe"),
        sc.plant_mass_kg(),
        Mat3::from_diagonal(&Vec3::from(sc.plant_inertia_kgm2())),
    );
    let reference = Reference::from_scenario(sc);
    let x0 = initial_state(sc, &reference.sample(0.0));
    let mut plant = Plant::new(params, x0).expect("plant");
    let dt = sc.controller_dt_s();
    let steps = (sc.duration_s / dt).round() as usize;
    let zero = Vec3::zeros();
    let mut e_p = 0.0;
    for k in 0..=steps {
        let r = reference.sample(k as f64 * dt);
        let out = controller.update(&plant.state(), &r, &zero, &zero);
        e_p = out.pos_err_ned_m.norm();
        if k < steps {
            plant.step_wrench(&out.wrench, dt);
        }
    }
    e_p
}

fn bench_closed_loop(c: &mut Criterion) {
    let sc = ex5_scenario();
    assert!(sc.plant.ideal_actuators && sc.physics_substeps() == 1);
    // Same figure as `octolink run`: the loop above is the runner's, minus recording.
    let e = ex5_closed_loop(&sc);
    let summary = run_scenario(&sc).expect("runs").summary;
    assert!(
        (e - summary.final_position_error_m).abs() <= 1e-12,
        "bench loop {e} vs runner {}",
        summary.final_position_error_m
    );
    let steps = (sc.duration_s / sc.controller_dt_s()).round() as u64;
    report_real_time_factor(&sc, 50);
    let mut group = c.benchmark_group("ex5");
    group.throughput(Throughput::Elements(steps));
    group.sample_size(20);
    group.bench_function("ex5_closed_loop_20s", |b| {
        b.iter(|| ex5_closed_loop(black_box(&sc)))
    });
    group.bench_function("ex5_run_scenario_20s", |b| {
        b.iter(|| {
            run_scenario(black_box(&sc))
                .expect("runs")
                .summary
                .final_position_error_m
        })
    });
    group.finish();
}

/// On-CPU time of this thread, ns (Linux `/proc/thread-self/schedstat`), if readable: unlike wall
/// time it does not count the time other processes had the core.
fn thread_cpu_time_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// Prints the best wall time of `runs` flights and their mean on-CPU time, each as a real-time
/// factor: a figure that a loaded machine (other builds running) disturbs less than the mean.
fn report_real_time_factor(sc: &Scenario, runs: usize) {
    let mut best = f64::INFINITY;
    let cpu0 = thread_cpu_time_ns();
    for _ in 0..runs {
        let t0 = Instant::now();
        black_box(ex5_closed_loop(black_box(sc)));
        best = best.min(t0.elapsed().as_secs_f64());
    }
    let cpu = match (cpu0, thread_cpu_time_ns()) {
        (Some(a), Some(b)) => Some((b - a) as f64 * 1e-9 / runs as f64),
        _ => None,
    };
    let sim = sc.duration_s;
    println!(
        "ex5 closed loop (20 s, no recording): best wall {:.3} ms = {:.0}x real time over {runs} runs",
        best * 1e3,
        sim / best
    );
    if let Some(c) = cpu {
        println!(
            "ex5 closed loop (20 s, no recording): mean on-CPU {:.3} ms = {:.0}x real time",
            c * 1e3,
            sim / c
        );
    }
}

criterion_group!(benches, bench_step, bench_closed_loop);
criterion_main!(benches);
