//! Octolink's controller core on a Cortex-M4F (QEMU mps2-an386): flies quad-x and octo-x (and the
//! quad-x again on the onboard EKF fed the model's ideal samples)
//! through arm -> takeoff 2.5 m -> hold -> land against a small rigid-body model, prints the
//! instructions of each stage of a step, the stack used and the sizes, and exits non-zero (through
//! semihosting) when the flight fails or a budget is exceeded. See docs/embedded.md.
//!
//! Run (the runner is in `.cargo/config.toml`):
//! `cargo run --release -p firmware-f32 --target thumbv7em-none-eabihf --example embedded_flight`
//!
//! On the host (`cargo run --release -p firmware-f32 --example embedded_flight`) it flies the
//! same script in f32 without counting, as a check of the flight itself.
//!
//! The board glue needs `unsafe` (SysTick registers, linker symbols, semihosting); the core keeps
//! `forbid(unsafe_code)`.
#![cfg_attr(target_os = "none", no_std, no_main)]

// The example belongs to the f32 package (`firmware/f32`); its modules say `firmware::`.
extern crate firmware_f32 as firmware;

mod flight;
mod model;

#[cfg(target_os = "none")]
mod board;

use firmware::airframe::Airframe;
use firmware::vehicle::VehicleModel;
use firmware::{Mat3, Vec3};

/// How many flights [`flight`] has (the EKF flight only with the feature `ekf`).
pub const FLIGHT_COUNT: usize = if cfg!(feature = "ekf") { 3 } else { 2 };

/// Flight `i` of the example (name, model, EKF2_EN): PX4's quad-x (the Iris, 1.5 kg) and an
/// octo-x (2.5 kg) on the true state (issue 14's budgets), then the quad-x on the onboard EKF;
/// `None` past the last. The model is `None` for an airframe that fails to build (the example
/// then fails). One flight at a time and out of line: a board's `main` holds one model, not the
/// three (under LTO an array of all three put ~2 kB into the start-up stack).
#[inline(never)]
pub fn flight(i: usize) -> Option<(&'static str, Option<VehicleModel>, bool)> {
    let quad = || VehicleModel {
        airframe: Airframe::quad_x(),
        mass_kg: 1.5,
        inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(0.029125, 0.029125, 0.055225)),
    };
    match i {
        0 => Some(("quad-x", Some(quad()), false)),
        1 => Some((
            "octo-x",
            Airframe::preset("octo-x").map(|airframe| VehicleModel {
                airframe,
                mass_kg: 2.5,
                inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(0.06, 0.06, 0.11)),
            }),
            false,
        )),
        // Issue 18: the onboard EKF's cost per tick, fed the model's ideal sensor samples (a
        // core built without the EKF, feature `ekf` off, flies the two flights above only).
        #[cfg(feature = "ekf")]
        2 => Some(("quad-x+ekf2", Some(quad()), true)),
        _ => None,
    }
}

#[cfg(not(target_os = "none"))]
fn main() {
    use flight::{Console, Counter};
    struct NoCounter;
    impl Counter for NoCounter {
        const REAL: bool = false;
        fn now(&mut self) -> u32 {
            0
        }
    }
    struct Stdout;
    impl Console for Stdout {
        fn write(&mut self, bytes: &[u8]) {
            use std::io::Write;
            let _ = std::io::stdout().write_all(bytes);
        }
    }
    let mut ok = true;
    for (name, model, ekf) in (0..FLIGHT_COUNT).filter_map(flight) {
        let Some(model) = model else {
            println!("{name}: airframe does not build");
            ok = false;
            continue;
        };
        let mut vehicle = firmware::vehicle::Vehicle::new(model, flight::flight_params(ekf));
        let report = flight::fly(&mut vehicle, &model, &mut NoCounter, ekf);
        flight::print_report::<NoCounter>(name, &report, &mut Stdout, !ekf);
        ok &= report.passes(ekf);
    }
    std::process::exit(if ok { 0 } else { 1 });
}
