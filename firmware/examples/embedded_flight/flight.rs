//! The example's flight, board-independent: arm -> takeoff to 2.5 m -> hold in a crosswind ->
//! land, for one airframe, with the instructions of every stage of every step counted.
//!
//! No `core::fmt`: its float and padding code keeps panic paths, and this binary must have none
//! (docs/embedded.md, "No panic paths"). Text goes out through [`Console`] as bytes.

use crate::model::Plant;
use firmware::airframe::MAX_ROTORS;
use firmware::commander::{FlightMode, Request};
use firmware::fastmath::FastNorm;
use firmware::params::{ParamId, Params};
use firmware::sensors::SensorFrame;
use firmware::vehicle::probe::{Stage, StageProbe};
use firmware::vehicle::{Sensors, Vehicle, VehicleModel};
use firmware::{Real, Vec3};

/// Control and model period, s (1 kHz, as the SITL and the firmware tests).
pub const DT_S: Real = 1e-3;
/// Budget of one step in flight and tilted, estimator on, instructions (issue 14's target).
pub const STEP_BUDGET_INSTR: u32 = 5_000;
/// `R_33` below this counts as tilted: more than 2 deg from level (cos 2 deg).
const TILTED_R33: Real = 0.999_39;

/// A free-running instruction counter (wrapping u32; differences are instructions).
pub trait Counter {
    /// Whether the counter counts (false on the host: no figures, no budget).
    const REAL: bool;
    /// The count now.
    fn now(&mut self) -> u32;
}

/// Where text goes.
pub trait Console {
    /// Write `bytes` (no newline added).
    fn write(&mut self, bytes: &[u8]);
}

/// Instructions per stage of the steps measured so far.
#[derive(Clone, Copy, Default)]
pub struct StageStats {
    /// Sum over the measured steps, per [`Stage::ALL`] index.
    pub sum: [u64; Stage::COUNT],
    /// Largest single-step count, per stage.
    pub max: [u32; Stage::COUNT],
    /// Sum of whole steps.
    pub step_sum: u64,
    /// Largest whole step.
    pub step_max: u32,
    /// Steps measured.
    pub steps: u32,
}

impl StageStats {
    fn add(&mut self, per_stage: &[u32; Stage::COUNT]) {
        let mut total = 0u32;
        for ((sum, max), &n) in self.sum.iter_mut().zip(self.max.iter_mut()).zip(per_stage) {
            *sum += u64::from(n);
            *max = (*max).max(n);
            total = total.saturating_add(n);
        }
        self.step_sum += u64::from(total);
        self.step_max = self.step_max.max(total);
        self.steps += 1;
    }

    /// Mean of a sum over the measured steps (rounded down).
    pub fn mean(&self, sum: u64) -> u64 {
        div_rem(sum, self.steps.max(1)).0
    }
}

/// A [`StageProbe`] that counts the instructions of each stage with a [`Counter`] (the counter
/// reads themselves are outside the stages).
struct CountingProbe<'a, C: Counter> {
    counter: &'a mut C,
    current: Option<Stage>,
    mark: u32,
    per_stage: [u32; Stage::COUNT],
}

impl<C: Counter> StageProbe for CountingProbe<'_, C> {
    #[inline(always)]
    fn enter(&mut self, stage: Option<Stage>) {
        let now = self.counter.now();
        if let Some(slot) = self.current.and_then(|s| self.per_stage.get_mut(s.index())) {
            *slot = slot.saturating_add(now.wrapping_sub(self.mark));
        }
        self.current = stage;
        self.mark = self.counter.now();
    }
}

/// How one airframe's flight went.
pub struct FlightReport {
    /// Every step of the flight.
    pub all: StageStats,
    /// Steps in the air (above 0.5 m) and tilted more than 2 deg, estimator running.
    pub tilted: StageStats,
    /// The mode Hold was reached after the takeoff.
    pub took_off: bool,
    /// Largest distance from the hold point during the hold, mm.
    pub hold_err_mm: u32,
    /// Lowest and highest altitude during the hold, mm.
    pub hold_alt_mm: (i32, i32),
    /// Landed and disarmed on its own after the Land request.
    pub landed_disarmed: bool,
}

impl FlightReport {
    /// The flight did what it should: Hold reached, held 2.5 m +- 0.3 m within 0.5 m of the
    /// hold point, landed and disarmed.
    pub fn flight_ok(&self) -> bool {
        self.hold_ok() && self.landed_disarmed
    }

    /// Hold reached, held 2.5 m +- 0.3 m within 0.5 m of the hold point.
    pub fn hold_ok(&self) -> bool {
        self.took_off
            && self.hold_err_mm <= 500
            && self.hold_alt_mm.0 >= 2_200 // MIS_TAKEOFF_ALT 2.5 m - 0.3 m
            && self.hold_alt_mm.1 <= 2_800
    }

    /// The check that fails the example: [`Self::flight_ok`], on the true state and on the EKF
    /// alike (`_ekf` kept for the callers: the EKF flight checked the hold only until its landing
    /// was detected, docs/embedded.md).
    pub fn passes(&self, _ekf: bool) -> bool {
        self.flight_ok()
    }
}

/// Default parameters with the momentum estimator on and fed back (OCT_EST_EN, OCT_EST_COMP);
/// with `ekf`, the onboard EKF too (EKF2_EN = 1: the vehicle flies on its estimate). Out of line:
/// its temporaries are not in the caller's frame (the start-up stack, `board::init_vehicle`).
#[inline(never)]
pub fn flight_params(ekf: bool) -> Params {
    let mut p = Params::new();
    // In range by the parameter table; a refusal would show up as a failed hold.
    let _ = p.set_id(ParamId::OctEstEn, 1.0);
    let _ = p.set_id(ParamId::OctEstComp, 1.0);
    #[cfg(feature = "ekf")]
    if ekf {
        let _ = p.set_id(ParamId::Ekf2En, 1.0);
    }
    #[cfg(not(feature = "ekf"))]
    let _ = ekf; // no EKF flight without the feature `ekf` (`crate::flight`)
    p
}

/// Longest wait for arming to be accepted, steps (30 s: the EKF's GPS checks need 10 s).
const ARM_WAIT_STEPS: u32 = 30_000;

/// The raw sensor samples of a step: with `ekf`, the model's ideal ones
/// ([`Plant::sensor_frame`]), else none. Without the feature `ekf` there is no EKF flight and the
/// samples' code is not built: a run-time `ekf` captured by the step's closure kept it in the
/// core's binary (1,284 B at opt-level "s"; H14n).
#[inline(always)]
fn raw_samples(plant: &Plant, ekf: bool) -> SensorFrame {
    #[cfg(feature = "ekf")]
    if ekf {
        return plant.sensor_frame(DT_S);
    }
    let _ = (plant, ekf);
    SensorFrame::default()
}

/// Send `req` to `vehicle` at `t_s` with the plant's state and its rotor and range-finder
/// readings; whether it was accepted. Out of line: inlined at its four call sites it took
/// ~120 bytes each (H14n).
#[inline(never)]
fn request(vehicle: &mut Vehicle, plant: &Plant, t_s: Real, req: Request) -> bool {
    let sensors = Sensors {
        alt_above_ground_m: Some(plant.alt_m().max(0.0)),
        rotor_speed_rad_s: Some(plant.omega_rad_s),
        ..Sensors::default()
    };
    vehicle.request(t_s, req, &plant.state, &sensors).is_ok()
}

/// A single flight of `vehicle` (built for `model`) against the model, in a 2 N north wind;
/// with `ekf`, the board gives the model's ideal sensor samples every step
/// ([`Plant::sensor_frame`]).
// Out of line: its locals (the model, the samples, the statistics) are not on the stack while
// the vehicle is configured (start-up stack, docs/embedded.md).
#[inline(never)]
pub fn fly<C: Counter>(
    vehicle: &mut Vehicle,
    model: &VehicleModel,
    counter: &mut C,
    ekf: bool,
) -> FlightReport {
    let mut plant = Plant::new(model, Vec3::new(2.0, 0.0, 0.0));
    let mut t_s: Real = 0.0;
    let mut report = FlightReport {
        all: StageStats::default(),
        tilted: StageStats::default(),
        took_off: false,
        hold_err_mm: u32::MAX,
        hold_alt_mm: (i32::MAX, i32::MIN),
        landed_disarmed: false,
    };
    let mut tick =
        |vehicle: &mut Vehicle, plant: &mut Plant, t_s: &mut Real, r: &mut FlightReport| {
            let sensors = Sensors {
                alt_above_ground_m: Some(plant.alt_m().max(0.0)),
                rotor_speed_rad_s: Some(plant.omega_rad_s),
                raw: raw_samples(plant, ekf),
                ..Sensors::default()
            };
            let mut probe = CountingProbe {
                counter: &mut *counter,
                current: None,
                mark: 0,
                per_stage: [0; Stage::COUNT],
            };
            let out = vehicle.step_probed(*t_s, &plant.state, &sensors, &mut probe);
            let per_stage = probe.per_stage;
            r.all.add(&per_stage);
            let tilted = plant.state.rot_frd_to_ned.m33 < TILTED_R33;
            if plant.alt_m() > 0.5 && tilted && vehicle.estimated_mass_kg().is_some() {
                r.tilted.add(&per_stage);
            }
            let omega: [Real; MAX_ROTORS] = out.omega_cmd_rad_s;
            plant.step(&omega, DT_S);
            *t_s += DT_S;
            while vehicle.pop_event().is_some() {}
        };
    for _ in 0..500 {
        tick(vehicle, &mut plant, &mut t_s, &mut report);
    }
    // Arming is refused until the pre-flight checks pass (with the EKF: aligned, GPS checks).
    let mut armed = request(vehicle, &plant, t_s, Request::Arm { force: false });
    let mut waited = 0;
    while !armed && waited < ARM_WAIT_STEPS {
        tick(vehicle, &mut plant, &mut t_s, &mut report);
        waited += 1;
        if waited % 100 == 0 {
            armed = request(vehicle, &plant, t_s, Request::Arm { force: false });
        }
    }
    let takeoff = request(
        vehicle,
        &plant,
        t_s,
        Request::Takeoff {
            altitude_above_home_m: None,
        },
    );
    if !(armed && takeoff) {
        return report;
    }
    for _ in 0..20_000 {
        tick(vehicle, &mut plant, &mut t_s, &mut report);
        if vehicle.commander().mode() == FlightMode::Hold {
            report.took_off = true;
            break;
        }
    }
    // Settle 2 s, then hold 3 s and measure how well.
    for _ in 0..2_000 {
        tick(vehicle, &mut plant, &mut t_s, &mut report);
    }
    let hold_point = plant.state.pos_ned_m;
    let mut worst_m: Real = 0.0;
    for _ in 0..3_000 {
        tick(vehicle, &mut plant, &mut t_s, &mut report);
        let alt_mm = (plant.alt_m() * 1000.0) as i32;
        report.hold_alt_mm = (
            report.hold_alt_mm.0.min(alt_mm),
            report.hold_alt_mm.1.max(alt_mm),
        );
        worst_m = worst_m.max((plant.state.pos_ned_m - hold_point).fast_norm());
    }
    report.hold_err_mm = (worst_m * 1000.0) as u32;
    if !request(vehicle, &plant, t_s, Request::Land) {
        return report;
    }
    for _ in 0..30_000 {
        tick(vehicle, &mut plant, &mut t_s, &mut report);
        if !vehicle.commander().armed() {
            report.landed_disarmed = plant.alt_m() < 0.05;
            break;
        }
    }
    report
}

/// A line of text built without `core::fmt`. Its methods stay out of line (`#[inline(never)]`):
/// inlined at each of the ~100 places that print, they took ~15 kB of flash at opt-level 3
/// (docs/embedded.md, "Flash").
pub struct Line {
    buf: [u8; 160],
    len: usize,
}

impl Line {
    /// An empty line.
    pub fn new() -> Self {
        Self {
            buf: [0; 160],
            len: 0,
        }
    }

    /// Append `s` (cut at the buffer's end).
    pub fn str(&mut self, s: &str) -> &mut Self {
        self.bytes(s.as_bytes())
    }

    /// Append `bytes` (cut at the buffer's end): the one copy loop of the text output, out of
    /// line and a byte at a time (nothing counted runs it; opt-level 3 unrolled and vectorised
    /// each copy loop into hundreds of bytes).
    #[inline(never)]
    fn bytes(&mut self, bytes: &[u8]) -> &mut Self {
        for &b in bytes {
            let Some(slot) = self.buf.get_mut(self.len) else {
                break;
            };
            *slot = core::hint::black_box(b);
            self.len += 1;
        }
        self
    }

    /// Append `n` in decimal.
    #[inline(never)]
    pub fn num(&mut self, n: u64) -> &mut Self {
        let mut digits = [0u8; 20];
        let mut i = digits.len();
        let mut n = n;
        loop {
            i -= 1;
            let (q, r) = div_rem(n, 10);
            if let Some(d) = digits.get_mut(i) {
                *d = b'0' + r as u8;
            }
            n = q;
            if n == 0 || i == 0 {
                break;
            }
        }
        self.bytes(digits.get(i..).unwrap_or(&[]))
    }

    /// Append `n` in decimal with its sign.
    pub fn int(&mut self, n: i64) -> &mut Self {
        if n < 0 {
            self.str("-");
        }
        self.num(n.unsigned_abs())
    }

    /// Write the line and a newline to `console`, and empty it.
    #[inline(never)]
    pub fn send(&mut self, console: &mut impl Console) {
        self.str("\n");
        console.write(self.buf.get(..self.len).unwrap_or(&[]));
        self.len = 0;
    }
}

/// (`n / d`, `n % d`) for `d` > 0, by shift and subtract on 32-bit halves: the binary has no
/// 64-bit division routine (compiler_builtins' `u64_div_rem`, 864 B at opt-level "s"; H14n).
/// Out of line; a few thousand instructions a call, only while the report prints.
#[inline(never)]
fn div_rem(n: u64, d: u32) -> (u64, u32) {
    let (mut q, mut r) = (0u64, 0u64);
    for bit in (0..64).rev() {
        r = (r << 1) | ((n >> bit) & 1);
        q <<= 1;
        if r >= u64::from(d) {
            r -= u64::from(d);
            q |= 1;
        }
    }
    (q, r as u32)
}

/// Print the figures of `report` for `name`; whether the budgets hold (always true when the
/// counter is not real).
///
/// `budget`: the flight is one of issue 14's budget flights (EKF2_EN = 0); otherwise its figures
/// are printed and no budget applies.
#[inline(never)]
pub fn print_report<C: Counter>(
    name: &str,
    r: &FlightReport,
    console: &mut impl Console,
    budget: bool,
) -> bool {
    let mut l = Line::new();
    l.str(name)
        .str(": took off ")
        .str(if r.took_off { "yes" } else { "NO" })
        .str(", hold error ")
        .num(u64::from(r.hold_err_mm))
        .str(" mm, hold altitude ")
        .int(i64::from(r.hold_alt_mm.0))
        .str("..")
        .int(i64::from(r.hold_alt_mm.1))
        .str(" mm, landed and disarmed ")
        .str(if r.landed_disarmed { "yes" } else { "NO" });
    l.send(console);
    if !C::REAL {
        return true;
    }
    for (label, s) in [
        ("whole flight", &r.all),
        ("in flight, tilted, estimator on", &r.tilted),
    ] {
        l.str(name)
            .str(" instructions per step, ")
            .str(label)
            .str(" (")
            .num(u64::from(s.steps))
            .str(" steps): mean / max");
        l.send(console);
        for stage in Stage::ALL {
            let i = stage.index();
            l.str("  ")
                .str(stage.name())
                .str(" ")
                .num(s.mean(s.sum.get(i).copied().unwrap_or(0)))
                .str(" / ")
                .num(u64::from(s.max.get(i).copied().unwrap_or(0)));
            l.send(console);
        }
        l.str("  step ")
            .num(s.mean(s.step_sum))
            .str(" / ")
            .num(u64::from(s.step_max));
        l.send(console);
    }
    if !budget {
        l.str(name)
            .str(": onboard EKF figure (EKF2_EN = 1, ideal samples), no budget");
        l.send(console);
        return true;
    }
    let within =
        r.tilted.steps > 0 && r.tilted.mean(r.tilted.step_sum) <= u64::from(STEP_BUDGET_INSTR);
    l.str(name)
        .str(": step budget ")
        .num(u64::from(STEP_BUDGET_INSTR))
        .str(" instructions (mean in flight, tilted) ")
        .str(if within { "met" } else { "EXCEEDED" });
    l.send(console);
    within
}
