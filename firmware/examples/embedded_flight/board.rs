//! The board side: SysTick as an instruction counter, semihosting output and exit, the stack
//! measurement, and the panic handler that makes a surviving panic path a link error.

use crate::flight::{self, Console, Counter, Line};
use core::mem::{size_of, MaybeUninit};
use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::entry;
use firmware::vehicle::Vehicle;

/// Stack budget, bytes (issue 14: <= 8 KiB).
const STACK_BUDGET_B: u32 = 8 * 1024;
/// What cortex-m-rt's `paint-stack` writes over the whole stack at reset.
const PAINT: u32 = 0xCCCC_CCCC;

/// SysTick counting down from 2^24 - 1 at the core clock, extended to 32 bits in software.
/// Under `-icount shift=0` QEMU advances the clock by 1 ns per instruction, so one count is a
/// fixed number of instructions: 40 on mps2-an386 (25 MHz SysTick clock), calibrated at start
/// against a loop of 20 000 instructions and printed. Counts are returned in instructions (resolution 40).
struct SysTickCounter {
    last: u32,
    total: u32,
    instr_per_count: u32,
}

impl SysTickCounter {
    fn start(mut syst: SYST) -> Self {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(0x00FF_FFFF);
        syst.clear_current();
        syst.enable_counter();
        let mut c = Self {
            last: SYST::get_current(),
            total: 0,
            instr_per_count: 1,
        };
        let c0 = c.now();
        // A loop of CALIBRATION_NOPS / 2 passes of two instructions (`subs`, `bne`), plus the
        // `movw`: 20,001 instructions in 8 bytes of flash (20,000 `nop`s in a row took 40 kB).
        // SAFETY: only the scratch register is written; no memory, no stack.
        unsafe {
            core::arch::asm!(
                "movw {n}, #{passes}",
                "2:",
                "subs {n}, {n}, #1",
                "bne 2b",
                n = out(reg) _,
                passes = const CALIBRATION_NOPS / 2,
                options(nomem, nostack),
            )
        };
        let counts = c.now().wrapping_sub(c0);
        c.instr_per_count = (CALIBRATION_NOPS + counts / 2)
            .checked_div(counts)
            .unwrap_or(1)
            .max(1);
        c
    }
}

/// Length of the calibration run, instructions (a counted loop, two instructions a pass).
const CALIBRATION_NOPS: u32 = 20_000;

impl Counter for SysTickCounter {
    const REAL: bool = true;
    #[inline(always)]
    fn now(&mut self) -> u32 {
        let v = SYST::get_current();
        self.total = self.total.wrapping_add(
            (self.last.wrapping_sub(v) & 0x00FF_FFFF).wrapping_mul(self.instr_per_count),
        );
        self.last = v;
        self.total
    }
}

/// External interrupts of the board: QEMU's mps2-an386 gives its NVIC 32 (`num-irq`, as the
/// AN386 FPGA image). The vector table holds these, not the 240 (960 B of flash) cortex-m-rt
/// reserves when no device crate provides them (H14n; cortex-m-rt's `device` feature).
const IRQ_COUNT: usize = 32;

extern "C" {
    /// cortex-m-rt's default handler (a loop), `PROVIDE`d by its link.x.
    fn DefaultHandler();
}

/// The interrupt part of the vector table, at `ORIGIN(FLASH) + 0x40` (cortex-m-rt's contract
/// for a device crate's `__INTERRUPTS`). The example enables no interrupt, so every vector is
/// the default handler.
#[link_section = ".vector_table.interrupts"]
#[no_mangle]
static __INTERRUPTS: [unsafe extern "C" fn(); IRQ_COUNT] = [DefaultHandler; IRQ_COUNT];

struct Semihosting(Option<cortex_m_semihosting::hio::HostStream>);

impl Console for Semihosting {
    fn write(&mut self, bytes: &[u8]) {
        if let Some(out) = self.0.as_mut() {
            let _ = out.write_all(bytes);
        }
    }
}

extern "C" {
    static _stack_start: u32;
    static _stack_end: u32;
}

/// Bytes of stack used so far: from the top down to the lowest word that is no longer painted.
fn stack_used_b() -> u32 {
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let mut p = core::ptr::addr_of!(_stack_end) as usize;
    // SAFETY: [_stack_end, _stack_start) is the stack, RAM owned by this program; reading it
    // with volatile loads races with nothing (single thread, no interrupts enabled).
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    (top - p) as u32
}

/// Instructions of one call of the maths primitives the core uses (`firmware::fastmath`'s; the
/// core links no libm, docs/embedded.md "Flash (H14k)"), on an argument the optimiser cannot see. Out of line, so that its
/// locals (an allocator, an estimator, a controller) are not part of `main`'s frame.
/// Measurement only, so in the report build only (`OCTOLINK_PANIC_REPORT=1`, which
/// `scripts/embedded-qemu.sh` runs for the figures): it alone links libm's `sinf`, `cosf`,
/// `tanf`, `asinf` and its own copies of the blocks into the link-check build's flash figure.
#[cfg(octolink_panic_report)]
#[inline(never)]
fn primitive_costs(counter: &mut SysTickCounter, console: &mut Semihosting) {
    use core::hint::black_box;
    use firmware::fastmath;
    let x = black_box(0.7f32);
    let mut l = Line::new();
    let mut cost = |name: &str, f: &dyn Fn(f32) -> f32| {
        // Averaged over 25 calls: the counter's resolution is 40 instructions.
        let c0 = counter.now();
        for _ in 0..25 {
            black_box(f(black_box(x)));
        }
        let n = counter.now().wrapping_sub(c0) / 25;
        l.str("  ").str(name).str(" ").num(u64::from(n));
        l.send(console);
    };
    cost("fastmath::sqrt_f32", &fastmath::sqrt_f32);
    cost("fastmath::tan_f32", &fastmath::tan_f32);
    cost("fastmath::atan2_f32", &|v| fastmath::atan2_f32(v, 0.3));
    cost("fastmath::asin_f32", &fastmath::asin_f32);
    cost("fastmath::sin_cos_f32", &|v| {
        let (s, c) = fastmath::sin_cos_f32(v);
        s + c
    });
    block_costs(counter, console);
}

/// Instructions of the core's building blocks on a tilted, turning quad-x (one call each,
/// averaged over 25 calls), to see where a step goes. Report build only, as [`primitive_costs`].
#[cfg(octolink_panic_report)]
fn block_costs(counter: &mut SysTickCounter, console: &mut Semihosting) {
    use core::hint::black_box;
    use firmware::allocation::Allocator;
    use firmware::control::estimator::{EstimatorParams, MomentumEstimator, MomentumMeasurement};
    use firmware::control::geometric::{GeometricController, GeometricGains, GeometricParams};
    use firmware::state::{VehicleState, Wrench};
    use firmware::trajectory::FlatOutput;
    use firmware::{so3, Vec3};
    let Some((_, Some(model), _)) = crate::flight(0) else {
        return;
    };
    let mut s = VehicleState::at_rest(Vec3::new(0.1, -0.2, -2.5));
    s.rot_frd_to_ned = so3::rot_from_euler_zyx(0.12, -0.08, 0.4);
    s.rate_frd_rad_s = Vec3::new(0.05, -0.02, 0.1);
    s.vel_ned_m_s = Vec3::new(0.2, 0.0, -0.1);
    let s = black_box(s);
    let alloc = Allocator::new(&model.airframe);
    let hover = Wrench {
        thrust_n: 14.7,
        torque_frd_nm: Vec3::new(0.01, -0.02, 0.005),
    };
    let omega = alloc.allocate(&hover).omega_rad_s;
    let mut est = MomentumEstimator::<8>::new(EstimatorParams {
        mass_kg: model.mass_kg,
        inertia_frd_kgm2: model.inertia_frd_kgm2,
        order: 1,
        pole_rad_s: 10.0,
        dt_s: 1e-3,
    })
    .ok();
    let geo = GeometricController::new(GeometricParams {
        mass_kg: model.mass_kg,
        inertia_frd_kgm2: model.inertia_frd_kgm2,
        gains: GeometricGains::seed(),
        max_tilt_rad: Some(0.6),
    });
    let reference = FlatOutput::hover(Vec3::new(0.0, 0.0, -2.5), 0.3);
    let mut l = Line::new();
    let mut cost = |name: &str, f: &mut dyn FnMut()| {
        let c0 = counter.now();
        for _ in 0..25 {
            f();
        }
        let n = counter.now().wrapping_sub(c0) / 25;
        l.str("  ").str(name).str(" ").num(u64::from(n));
        l.send(console);
    };
    cost("so3::euler_zyx", &mut || {
        black_box(so3::euler_zyx(&black_box(s).rot_frd_to_ned));
    });
    cost("MomentumMeasurement::from_state", &mut || {
        let _ = black_box(MomentumMeasurement::from_state(&black_box(s)));
    });
    let meas = MomentumMeasurement::from_state(&s).ok();
    cost("MomentumEstimator::update (order 1)", &mut || {
        if let (Some(e), Some(m)) = (est.as_mut(), meas.as_ref()) {
            let _ = black_box(e.update(black_box(m), &hover));
        }
    });
    cost("Allocator::wrench_of", &mut || {
        black_box(alloc.wrench_of(&black_box(omega)));
    });
    cost("Allocator::allocate", &mut || {
        black_box(alloc.allocate(&black_box(hover)));
    });
    cost("GeometricController::update", &mut || {
        black_box(geo.update(&black_box(s), &reference, &Vec3::zeros(), &Vec3::zeros()));
    });
}

/// Paint the free stack again (from its bottom up to 256 bytes below the current stack pointer),
/// so that [`stack_used_b`] then measures what runs after this call.
#[inline(never)]
fn repaint_stack() {
    let sp = cortex_m::register::msp::read() as usize;
    let mut p = core::ptr::addr_of!(_stack_end) as usize;
    while p + 256 < sp {
        // SAFETY: below the stack pointer by more than this frame: unused stack, owned by us.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// The core's vehicle, in a static whose reset value is all zero bits, so it is in `.bss`
/// (cleared by cortex-m-rt at reset; no flash image, docs/embedded.md "Putting the core on a
/// board", point 3). A `static mut VEHICLE: Vehicle = Vehicle::empty()` would be valid from reset
/// too, but `empty()` has non-zero members (default parameters, unit quaternions, enum tags), so
/// its 13 kB image would sit in `.data` and in flash. Zero bits are an unconfigured `Vehicle`
/// (the guarantee on `firmware::vehicle::Vehicle`, tested by `firmware/tests/vehicle_static.rs`);
/// [`init_vehicle`] configures it in place before anything else reads it.
static mut VEHICLE: MaybeUninit<Vehicle> = MaybeUninit::zeroed();

extern "C" {
    static __sbss: u32;
    static __ebss: u32;
}

/// The vehicle's static is in `.bss` (no flash image): checked at run time against the linker's
/// bounds, so that a non-zero initial value (which moves it to `.data`) fails the run.
fn vehicle_in_bss() -> bool {
    let v = core::ptr::addr_of!(VEHICLE) as usize;
    let (lo, hi) = (
        core::ptr::addr_of!(__sbss) as usize,
        core::ptr::addr_of!(__ebss) as usize,
    );
    lo <= v && v + size_of::<Vehicle>() <= hi
}

/// Configure [`VEHICLE`] for `model`, in place (`Vehicle::configure` writes member by member, so
/// the stack carries only the largest member being set, not the vehicle).
#[inline(never)]
fn init_vehicle(model: &firmware::vehicle::VehicleModel, ekf: bool) -> &'static mut Vehicle {
    // SAFETY: single-threaded, no interrupt touches VEHICLE, and the caller drops the previous
    // reference before calling again, so this is the only reference to it. Its bytes are a valid
    // `Vehicle`: zero bits at reset (`Vehicle`'s documented guarantee: an unconfigured vehicle),
    // a configured vehicle after the first call.
    let vehicle = unsafe { (*core::ptr::addr_of_mut!(VEHICLE)).assume_init_mut() };
    vehicle.configure(model, &flight::flight_params(ekf));
    // Opaque to the optimiser: with the static's address known, whole-program LTO propagates it
    // into the step's callees that have one caller (`Allocator::allocate`: its field loads became
    // absolute-address loads, 43 to 88 instructions more a step); through `black_box` they stay
    // base-plus-offset loads from the argument.
    core::hint::black_box(vehicle)
}

#[entry]
fn main() -> ! {
    // SAFETY: the only use of the core peripherals in this program.
    let cp = unsafe { cortex_m::Peripherals::steal() };
    let mut counter = SysTickCounter::start(cp.SYST);
    let mut console = Semihosting(cortex_m_semihosting::hio::hstdout().ok());
    let mut l = Line::new();

    l.str("SysTick: ")
        .num(u64::from(counter.instr_per_count))
        .str(" instructions per count (a 20000-instruction loop), figures below in instructions");
    l.send(&mut console);
    #[cfg(octolink_panic_report)]
    primitive_costs(&mut counter, &mut console);
    // The start-up figure is the vehicle's (main's frame + `init_vehicle`), not the cost
    // measurements' above: paint their stack again.
    repaint_stack();

    // `flights`: both airframes flew the script; `targets`: issue 14's budgets held.
    let (mut flights, mut targets) = (true, true);
    // The step budget (mean in flight, tilted) of the budget flights, enforced by default (H14g).
    let mut steps_within = true;
    // Stack peaks: start-up (`Vehicle::configure` on the static) and the control loop alone.
    // The loop peak of the EKF flight (EKF2_EN = 1) is kept apart: the budget is of the others.
    let (mut init_stack_b, mut loop_stack_b, mut ekf_loop_stack_b) = (0u32, 0u32, 0u32);
    for (name, model, ekf) in (0..crate::FLIGHT_COUNT).filter_map(crate::flight) {
        let Some(model) = model else {
            l.str(name).str(": airframe does not build");
            l.send(&mut console);
            flights = false;
            continue;
        };
        let vehicle = init_vehicle(&model, ekf);
        init_stack_b = init_stack_b.max(stack_used_b());
        repaint_stack();
        let report = flight::fly(vehicle, &model, &mut counter, ekf);
        let peak = if ekf {
            &mut ekf_loop_stack_b
        } else {
            &mut loop_stack_b
        };
        *peak = (*peak).max(stack_used_b());
        repaint_stack();
        let within = flight::print_report::<SysTickCounter>(name, &report, &mut console, !ekf);
        targets &= within;
        steps_within &= within;
        flights &= report.passes(ekf);
    }
    l.str("stack used by the control loop (steps, requests, model, counting): ")
        .num(u64::from(loop_stack_b))
        .str(" bytes, budget ")
        .num(u64::from(STACK_BUDGET_B))
        .str(if loop_stack_b <= STACK_BUDGET_B {
            " met"
        } else {
            " EXCEEDED"
        });
    l.send(&mut console);
    // No EKF flight in a core built without the EKF (feature `ekf`).
    if cfg!(feature = "ekf") {
        l.str("stack used by the control loop on the onboard EKF (EKF2_EN = 1, no budget): ")
            .num(u64::from(ekf_loop_stack_b))
            .str(" bytes");
        l.send(&mut console);
    }
    l.str("stack used at start-up (Vehicle::configure on the static): ")
        .num(u64::from(init_stack_b))
        .str(" bytes, budget ")
        .num(u64::from(STACK_BUDGET_B))
        .str(if init_stack_b <= STACK_BUDGET_B {
            " met"
        } else {
            " EXCEEDED"
        });
    l.send(&mut console);
    let in_bss = vehicle_in_bss();
    l.str("size_of::<Vehicle>(): ")
        .num(size_of::<Vehicle>() as u64)
        .str(if in_bss {
            " bytes (static, .bss)"
        } else {
            " bytes (static, NOT in .bss)"
        });
    l.send(&mut console);
    targets &= loop_stack_b <= STACK_BUDGET_B && init_stack_b <= STACK_BUDGET_B;
    // The budgets met so far, which CI enforces by default (scripts/embedded-qemu.sh greps this
    // line; the others are printed and enforced only with OCTOLINK_EMBEDDED_TARGETS=enforce).
    let enforced = loop_stack_b <= STACK_BUDGET_B && init_stack_b <= STACK_BUDGET_B && steps_within;
    l.str("embedded_flight: enforced budgets (control-loop and start-up stack <= ")
        .num(u64::from(STACK_BUDGET_B))
        .str(" B, step <= ")
        .num(u64::from(flight::STEP_BUDGET_INSTR))
        .str(" instructions) ")
        .str(if enforced { "PASS" } else { "FAIL" });
    l.send(&mut console);
    l.str("embedded_flight: flights ")
        .str(if flights { "PASS" } else { "FAIL" })
        .str(", targets ")
        .str(if targets { "MET" } else { "NOT MET" });
    l.send(&mut console);
    let ok = flights && targets && in_bss;
    cortex_m_semihosting::debug::exit(if ok {
        cortex_m_semihosting::debug::EXIT_SUCCESS
    } else {
        cortex_m_semihosting::debug::EXIT_FAILURE
    });
    // Not reached (QEMU stops at the exit call); a board without a debugger halts here.
    cortex_m::asm::udf()
}

/// Reports the panic and fails, in builds with `OCTOLINK_PANIC_REPORT=1` (to find a panic path).
#[cfg(octolink_panic_report)]
#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    use core::fmt::Write;
    if let Ok(mut out) = cortex_m_semihosting::hio::hstdout() {
        let _ = writeln!(out, "PANIC: {info}");
    }
    cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
    // Not reached (QEMU stops at the exit call); a board without a debugger halts here.
    cortex_m::asm::udf()
}

/// The link-time "no panic paths" check: this handler calls a function that exists nowhere, so
/// the example links only when the optimiser removed every call to the panic machinery.
#[cfg(not(octolink_panic_report))]
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    extern "Rust" {
        #[link_name = "\n\nerror: a panic path survives in the embedded build (see docs/embedded.md: rebuild with OCTOLINK_PANIC_REPORT=1 to find it)\n\n"]
        fn panic_path_survives() -> !;
    }
    // SAFETY: never runs: the symbol is undefined on purpose, so a reachable call fails the link.
    unsafe { panic_path_survives() }
}
