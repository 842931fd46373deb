//! Cost of one plant step: quad-X through its rotors (with motor lag), and an ideal wrench.
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use firmware::airframe::{Airframe, MAX_ROTORS};
use firmware::state::{VehicleState, Wrench};
use firmware::{Mat3, Vec3};
use sitl::physics::environment::{BoxSurface, Environment};
use sitl::physics::plant::{Plant, PlantParams};

fn quad_x_plant() -> Plant {
    let inertia = Mat3::from_diagonal(&Vec3::new(0.029125, 0.029125, 0.055225));
    let mut params = PlantParams::new(Airframe::quad_x(), 1.5, inertia);
    params.motor_time_constant_s = 0.02;
    let mut start = VehicleState::at_rest(Vec3::new(0.0, 0.0, -10.0));
    start.rate_frd_rad_s = Vec3::new(0.1, -0.2, 0.3);
    Plant::new(params, start).expect("valid plant")
}

fn bench_plant(c: &mut Criterion) {
    let dt = 1e-3;
    let hover = (1.5 * 9.81 / (4.0 * 5.84e-6_f64)).sqrt();
    let mut cmd = [0.0; MAX_ROTORS];
    cmd[..4].copy_from_slice(&[hover + 5.0, hover - 5.0, hover + 3.0, hover - 3.0]);

    let mut plant = quad_x_plant();
    plant.set_rotor_speeds_rad_s(&[hover; MAX_ROTORS]);
    let start = plant.state();
    c.bench_function("plant_step_quad_x", |b| {
        b.iter(|| {
            plant.step(black_box(&cmd), black_box(dt));
            black_box(plant.accel_ned_m_s2().z)
        });
        plant.set_state(start);
    });

    // Near the ground and half over a table: per-rotor ground-effect gains at every RK4 stage
    // and the contact check.
    let mut plant = quad_x_plant();
    let mut params = plant.params().clone();
    params.environment = Environment {
        ground: true,
        boxes: vec![BoxSurface {
            min_ned_m: Vec3::new(0.0, -1.0, -0.8),
            max_ned_m: Vec3::new(2.0, 1.0, 0.0),
        }],
        ..Environment::default()
    };
    params.landing_gear_height_m = 0.1;
    plant.set_params(params).expect("valid params");
    let mut near = start;
    near.pos_ned_m = Vec3::new(0.0, 0.0, -0.92);
    plant.set_state(near);
    c.bench_function("plant_step_quad_x_ground_effect", |b| {
        b.iter(|| {
            plant.step(black_box(&cmd), black_box(dt));
            black_box(plant.accel_ned_m_s2().z)
        });
        plant.set_state(near);
    });

    let mut plant = quad_x_plant();
    let wrench = Wrench {
        thrust_n: 1.5 * 9.81,
        torque_frd_nm: Vec3::new(0.001, -0.002, 0.003),
    };
    c.bench_function("plant_step_wrench", |b| {
        b.iter(|| {
            plant.step_wrench(black_box(&wrench), black_box(dt));
            black_box(plant.accel_ned_m_s2().z)
        });
        plant.set_state(start);
    });
}

criterion_group!(benches, bench_plant);
criterion_main!(benches);
