//! MAV_CMD_PREFLIGHT_CALIBRATION: a simulated sensor calibration (gyro, accelerometer, level
//! horizon, magnetometer) that speaks PX4's `[cal] ...` STATUSTEXT protocol
//! (`calibration_messages.h`), which QGroundControl and MAVSDK `Calibration`
//! (`calibration_statustext_parser.cpp`) parse: started, progress, orientation prompts (the sim
//! stands still and level, so every side is "detected" at once), side results, done / failed /
//! cancelled. It also answers the command IN_PROGRESS with the progress (MAVSDK's "new
//! interface") every [`PROGRESS_ACK_S`], then ACCEPTED when done (FAILED if it failed).
//!
//! Selection as PX4's Commander: p1 = 1 gyro, p2 = 1 mag, p5 = 1 accel, p5 = 2 level horizon;
//! p3 (baro), p4 (RC), p6 (airspeed), p7 (ESC) = 1 are UNSUPPORTED (no such sensors in the sim);
//! all zero cancels a running calibration (ACCEPTED; the calibration's own final ACK is
//! CANCELLED). NaN counts as 0 (MAVSDK sends NaN for the unused
//! parameters), infinity is DENIED. Refused TEMPORARILY_REJECTED while armed or while
//! another calibration runs (PX4); NaN or a value that selects nothing is DENIED. Arming during a
//! calibration fails it. Done writes the CAL_* / SENS_BOARD_* parameters (ideal sensors: device
//! ids of PX4 SITL's simulated sensors, zero offsets) and sends their PARAM_VALUE.
//! Decisions: `docs/orbit-follow-calibration.md`. May use the bridge, params, wire and firmware.

use super::params::param_value;
use super::Bridge;
use crate::mavlink::context::LinkCtx;
use crate::mavlink::wire::{self, Dest, Inbound, Outbound, AUTOPILOT_COMPONENT_ID};
use crate::physics::core::CoreVehicle;
use ::mavlink::dialects::common::{MavCmd, MavMessage, MavResult, MavSeverity, COMMAND_ACK_DATA};
use firmware::params::{ParamType, Params};

/// Interval of the IN_PROGRESS acknowledgements, s.
pub const PROGRESS_ACK_S: f64 = 0.25;
/// Duration of the gyro and level calibrations, s.
pub const GYRO_DURATION_S: f64 = 2.0;
/// Time per side of the accelerometer and magnetometer calibrations (6 sides), s.
pub const SIDE_DURATION_S: f64 = 0.5;
/// Device id PX4 SITL gives its simulated IMU (accel and gyro).
pub const SIM_IMU_DEVICE_ID: f64 = 1_310_988.0;
/// Device id PX4 SITL gives its simulated magnetometer.
pub const SIM_MAG_DEVICE_ID: f64 = 197_388.0;
/// The six sides, in PX4's order.
const SIDES: [&str; 6] = ["back", "front", "left", "right", "up", "down"];

/// Which calibration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalKind {
    /// Gyro (p1 = 1).
    Gyro,
    /// Accelerometer, 6 sides (p5 = 1).
    Accel,
    /// Level horizon (p5 = 2).
    Level,
    /// Magnetometer, 6 sides (p2 = 1).
    Mag,
}

impl CalKind {
    fn name(self) -> &'static str {
        match self {
            CalKind::Gyro => "gyro",
            CalKind::Accel => "accel",
            CalKind::Level => "level",
            CalKind::Mag => "mag",
        }
    }
    fn duration_s(self) -> f64 {
        match self {
            CalKind::Gyro | CalKind::Level => GYRO_DURATION_S,
            CalKind::Accel | CalKind::Mag => SIDE_DURATION_S * SIDES.len() as f64,
        }
    }
}

/// A calibration in progress.
#[derive(Clone, Debug)]
pub struct CalRun {
    kind: CalKind,
    started_s: f64,
    /// Texts already sent (index into the script).
    sent: usize,
    last_ack_s: f64,
    dest: Dest,
    target_system: u8,
    target_component: u8,
    /// Cancelled by an all-zero PREFLIGHT_CALIBRATION.
    cancelled: bool,
}

/// The `[cal]` script of `kind`: (time after the start, s; text), in order.
fn script(kind: CalKind) -> Vec<(f64, String)> {
    let mut s = vec![(0.0, format!("[cal] calibration started: 2 {}", kind.name()))];
    match kind {
        CalKind::Gyro | CalKind::Level => {
            for i in 1..=10 {
                let t = kind.duration_s() * f64::from(i) / 10.0;
                s.push((t, format!("[cal] progress <{}>", i * 10)));
            }
        }
        CalKind::Accel | CalKind::Mag => {
            let g = firmware::GRAVITY_M_S2;
            for (k, side) in SIDES.iter().enumerate() {
                let t0 = SIDE_DURATION_S * k as f64;
                let pending = SIDES.iter().skip(k).copied().collect::<Vec<_>>().join(" ");
                s.push((t0, format!("[cal] pending: {pending}")));
                s.push((t0, "[cal] hold vehicle still on a pending side".to_string()));
                s.push((t0 + 0.05, format!("[cal] {side} orientation detected")));
                let pct = |f: f64| (((k as f64 + f) / SIDES.len() as f64) * 100.0).round() as u32;
                if kind == CalKind::Accel {
                    s.push((
                        t0 + 0.05,
                        format!("[cal] Hold still, measuring {side} side"),
                    ));
                    s.push((t0 + 0.3, format!("[cal] progress <{}>", pct(0.6))));
                    // Gravity as the still accelerometer measures it on that side (FRD).
                    let r = match *side {
                        "back" => [-g, 0.0, 0.0],
                        "front" => [g, 0.0, 0.0],
                        "left" => [0.0, -g, 0.0],
                        "right" => [0.0, g, 0.0],
                        "up" => [0.0, 0.0, g],
                        _ => [0.0, 0.0, -g],
                    };
                    s.push((
                        t0 + 0.45,
                        format!(
                            "[cal] {side} side result: [{:8.4} {:8.4} {:8.4} ]",
                            r[0], r[1], r[2]
                        ),
                    ));
                } else {
                    s.push((t0 + 0.05, "[cal] Rotate vehicle".to_string()));
                    for f in [0.3, 0.6, 0.9] {
                        s.push((
                            t0 + f * SIDE_DURATION_S,
                            format!("[cal] {side} side calibration: progress <{}>", pct(f)),
                        ));
                    }
                }
                s.push((
                    t0 + SIDE_DURATION_S - 0.01,
                    format!("[cal] {side} side done, rotate to a different side"),
                ));
            }
            s.push((kind.duration_s(), "[cal] progress <100>".to_string()));
        }
    }
    s.push((
        kind.duration_s(),
        format!("[cal] calibration done: {}", kind.name()),
    ));
    s
}

/// The parameters `kind` writes when done (name, value, type).
fn results(kind: CalKind) -> &'static [(&'static str, f64, ParamType)] {
    use ParamType::{F32, I32};
    match kind {
        CalKind::Gyro => &[
            ("CAL_GYRO0_ID", SIM_IMU_DEVICE_ID, I32),
            ("CAL_GYRO0_XOFF", 0.0, F32),
            ("CAL_GYRO0_YOFF", 0.0, F32),
            ("CAL_GYRO0_ZOFF", 0.0, F32),
        ],
        CalKind::Accel => &[("CAL_ACC0_ID", SIM_IMU_DEVICE_ID, I32)],
        CalKind::Level => &[
            ("SENS_BOARD_X_OFF", 0.0, F32),
            ("SENS_BOARD_Y_OFF", 0.0, F32),
        ],
        CalKind::Mag => &[("CAL_MAG0_ID", SIM_MAG_DEVICE_ID, I32)],
    }
}

/// What PREFLIGHT_CALIBRATION's parameters ask for.
enum Selection {
    Start(CalKind),
    Cancel,
    Unsupported,
    Invalid,
}

fn select(p: &[f32; 7]) -> Selection {
    // NaN = not selected (MAVSDK sends NaN for the unused parameters; PX4 compares with 1).
    if p.iter().any(|x| x.is_infinite()) {
        return Selection::Invalid;
    }
    let on: Vec<(usize, f32)> = p
        .iter()
        .copied()
        .enumerate()
        .filter(|(_, x)| !x.is_nan() && *x != 0.0)
        .collect();
    match on.as_slice() {
        [] => Selection::Cancel,
        [(0, v)] if *v == 1.0 => Selection::Start(CalKind::Gyro),
        [(1, v)] if *v == 1.0 => Selection::Start(CalKind::Mag),
        [(4, v)] if *v == 1.0 => Selection::Start(CalKind::Accel),
        [(4, v)] if *v == 2.0 => Selection::Start(CalKind::Level),
        [(2 | 3 | 5 | 6, v)] if *v == 1.0 => Selection::Unsupported,
        _ => Selection::Invalid,
    }
}

impl Bridge {
    /// PREFLIGHT_CALIBRATION: start (IN_PROGRESS), cancel, or refuse.
    pub(super) fn preflight_calibration(
        &mut self,
        inb: &Inbound,
        p: &[f32; 7],
        ctx: &mut LinkCtx,
    ) -> MavResult {
        match select(p) {
            Selection::Invalid => MavResult::MAV_RESULT_DENIED,
            Selection::Unsupported => MavResult::MAV_RESULT_UNSUPPORTED,
            Selection::Cancel => match self.calibration.as_mut() {
                // Ended at the next tick, after this command's ACK.
                Some(run) if !run.cancelled => {
                    run.cancelled = true;
                    MavResult::MAV_RESULT_ACCEPTED
                }
                _ => MavResult::MAV_RESULT_DENIED,
            },
            Selection::Start(_) if ctx.vehicle.commander().armed() => {
                self.warn("Calibration denied: vehicle armed");
                MavResult::MAV_RESULT_TEMPORARILY_REJECTED
            }
            Selection::Start(_) if self.calibration.is_some() => {
                self.warn("Calibration denied: calibration running");
                MavResult::MAV_RESULT_TEMPORARILY_REJECTED
            }
            Selection::Start(kind) => {
                self.calibration = Some(CalRun {
                    kind,
                    started_s: ctx.now_s,
                    sent: 0,
                    last_ack_s: ctx.now_s,
                    dest: inb.reply_dest(),
                    target_system: inb.sender_system(),
                    target_component: inb.header.component_id,
                    cancelled: false,
                });
                MavResult::MAV_RESULT_IN_PROGRESS
            }
        }
    }

    fn info(&mut self, text: &str) {
        self.out
            .push(wire::statustext(MavSeverity::MAV_SEVERITY_INFO, text));
    }

    fn calibration_ack(&mut self, run: &CalRun, result: MavResult, progress: u8) {
        let ack = COMMAND_ACK_DATA {
            command: MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION,
            result,
            progress,
            result_param2: 0,
            target_system: run.target_system,
            target_component: run.target_component,
        };
        self.out.push(Outbound {
            dest: run.dest,
            component_id: AUTOPILOT_COMPONENT_ID,
            msg: wire::OutMsg::Msg(MavMessage::COMMAND_ACK(ack)),
        });
    }

    /// Once per tick after the vehicle stepped, at `now_s`: the calibration's texts, progress
    /// ACKs, and at the end its parameters and final ACK.
    pub(super) fn calibration_tick(&mut self, now_s: f64, v: &mut CoreVehicle) {
        let Some(mut run) = self.calibration.take() else {
            return;
        };
        if run.cancelled {
            self.info("[cal] calibration cancelled");
            self.calibration_ack(&run, MavResult::MAV_RESULT_CANCELLED, 0);
            return;
        }
        if v.commander().armed() {
            self.out.push(wire::statustext(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "[cal] calibration failed: vehicle armed",
            ));
            self.calibration_ack(&run, MavResult::MAV_RESULT_FAILED, 0);
            return;
        }
        let elapsed = now_s - run.started_s;
        let steps = script(run.kind);
        while let Some((t, text)) = steps.get(run.sent) {
            if *t > elapsed {
                break;
            }
            self.info(text);
            run.sent += 1;
        }
        if run.sent >= steps.len() {
            for (name, value, ty) in results(run.kind) {
                if v.set_param(name, *value, *ty).is_ok() {
                    if let Some(i) = Params::index_of(name) {
                        if let Some(m) = param_value(v.params(), &self.sim_params, i) {
                            self.out.push(Outbound::msg(Dest::All, m));
                        }
                    }
                }
            }
            self.calibration_ack(&run, MavResult::MAV_RESULT_ACCEPTED, 100);
            return;
        }
        if now_s - run.last_ack_s >= PROGRESS_ACK_S {
            run.last_ack_s = now_s;
            let pct = (elapsed / run.kind.duration_s() * 100.0).clamp(0.0, 99.0) as u8;
            self.calibration_ack(&run, MavResult::MAV_RESULT_IN_PROGRESS, pct);
        }
        self.calibration = Some(run);
    }
}
