//! Failure injection (MAV_CMD_INJECT_FAILURE, 420) as PX4 does it, and flight termination
//! (MAV_CMD_DO_FLIGHTTERMINATION, 185).
//!
//! PX4 (`FailureInjector`, `SimulatorMavlink`): p1 failure unit, p2 failure type, p3 instance
//! (1-based, 0 = all); the command is DENIED while `SYS_FAILURE_EN` is 0. Here:
//! - `SYSTEM_MOTOR`: OFF (no thrust), STUCK (frozen at its speed now), SLOW (half thrust), OK
//!   (healthy again); instance 0 = every rotor, 1..=n one rotor. The plant gets it at the next tick
//!   (`Plant::set_rotor_fault`); the flight software learns of it only from the ESC telemetry
//!   (`Sensors.rotor_speed_rad_s`), as PX4's failure detector does.
//! - `SYSTEM_BATTERY` OFF: the battery reads empty (0 %, flight software and telemetry).
//! - `SYSTEM_MAVLINK_SIGNAL` OFF: every inbound message is dropped (the data-link-loss failsafe
//!   fires after `COM_DL_LOSS_T`), except the INJECT_FAILURE that restores this unit (OK), so a test
//!   can end it; telemetry still goes out.
//! - `SYSTEM_RC_SIGNAL` OFF: MANUAL_CONTROL is dropped (the manual-control-loss failsafe fires
//!   after `COM_RC_LOSS_T`).
//! - `SENSOR_GYRO`, `SENSOR_ACCEL`, `SENSOR_MAG`, `SENSOR_BARO`, `SENSOR_GPS`,
//!   `SENSOR_DISTANCE_SENSOR` (instance 0 or 1: there is one of each): OK, OFF, STUCK, GARBAGE,
//!   WRONG, SLOW, applied by the sensor models at the next tick
//!   ([`crate::physics::sensors::faults`]); the flight software sees only what the sensors then
//!   deliver. DELAYED and INTERMITTENT: UNSUPPORTED. Optical flow, VIO and airspeed (not
//!   simulated): UNSUPPORTED with a STATUSTEXT.
//! - SERVO and AVOIDANCE, and types a unit does not simulate: UNSUPPORTED, as PX4 answers them.
//! - anything else (NaN or non-integral p1..p3, an unknown unit or type, an instance out of range):
//!   DENIED and nothing changes.
//!
//! May use the bridge, the context, px4 encodings, [`crate::physics::plant::RotorFault`], the
//! sensor fault types and `firmware`.

use super::commands::Command;
use super::Bridge;
use crate::mavlink::context::LinkCtx;
use crate::mavlink::px4::{failure_type as ty, failure_unit as unit};
use crate::mavlink::wire::{InMsg, Inbound};
use crate::physics::plant::RotorFault;
use crate::physics::sensors::faults::{SensorFault, SensorFaults, SensorUnit};
use ::mavlink::dialects::common::{MavCmd, MavMessage, MavResult};
use firmware::airframe::MAX_ROTORS;
use firmware::commander::Request;

/// STATUSTEXT of an INJECT_FAILURE refused because `SYS_FAILURE_EN` is 0.
pub const DISABLED_TEXT: &str = "Failure injection disabled: SYS_FAILURE_EN is 0";
/// STATUSTEXT of an INJECT_FAILURE for a sensor unit that is not simulated.
pub const SENSOR_TEXT: &str = "Failure injection: sensor not simulated";

/// What has been injected and not restored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InjectedFailures {
    /// Per rotor (motor order), what the plant should do.
    pub motors: [RotorFault; MAX_ROTORS],
    /// The battery reads empty.
    pub battery_off: bool,
    /// Inbound MAVLink is dropped.
    pub mavlink_signal_off: bool,
    /// MANUAL_CONTROL is dropped.
    pub rc_signal_off: bool,
    /// Per sensor unit, what its model should deliver.
    pub sensors: SensorFaults,
    /// Inbound messages dropped by the two signal failures.
    pub dropped: u64,
    generation: u64,
}

impl Default for InjectedFailures {
    fn default() -> Self {
        Self {
            motors: [RotorFault::Healthy; MAX_ROTORS],
            battery_off: false,
            mavlink_signal_off: false,
            rc_signal_off: false,
            sensors: SensorFaults::default(),
            dropped: 0,
            generation: 0,
        }
    }
}

impl InjectedFailures {
    /// Moves on every accepted injection: the loop re-applies the motor and sensor faults when it
    /// does.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Whether `inb` gets through the injected signal failures.
    pub fn admits(&self, inb: &Inbound) -> bool {
        let InMsg::Msg(msg) = &inb.msg else {
            return !self.mavlink_signal_off;
        };
        if self.mavlink_signal_off {
            return restores_mavlink_signal(msg);
        }
        // RC input is MANUAL_CONTROL and RC_CHANNELS_OVERRIDE (bridge::link, COM_RC_IN_MODE).
        !(self.rc_signal_off
            && matches!(
                msg,
                MavMessage::MANUAL_CONTROL(_) | MavMessage::RC_CHANNELS_OVERRIDE(_)
            ))
    }
}

/// The INJECT_FAILURE (MAVLINK_SIGNAL, OK) that ends a MAVLink signal failure.
fn restores_mavlink_signal(msg: &MavMessage) -> bool {
    let (cmd, p1, p2) = match msg {
        MavMessage::COMMAND_LONG(c) => (c.command, c.param1, c.param2),
        MavMessage::COMMAND_INT(c) => (c.command, c.param1, c.param2),
        _ => return false,
    };
    cmd == MavCmd::MAV_CMD_INJECT_FAILURE
        && small_int(p1) == Some(unit::SYSTEM_MAVLINK_SIGNAL)
        && small_int(p2) == Some(ty::OK)
}

/// A command parameter that must be a small non-negative integer (0..=255); `None` for NaN,
/// infinities, negatives, fractions and larger values.
fn small_int(p: f32) -> Option<u8> {
    (p.is_finite() && (0.0..=255.0).contains(&p) && p.fract() == 0.0).then_some(p as u8)
}

impl Bridge {
    /// MAV_CMD_INJECT_FAILURE: p1 unit, p2 type, p3 instance (see the module docs).
    pub(super) fn inject_failure(&mut self, c: &Command, ctx: &LinkCtx) -> MavResult {
        use MavResult::{MAV_RESULT_ACCEPTED as ACCEPTED, MAV_RESULT_DENIED as DENIED};
        let p = &c.params;
        if !self.sim_params.failure_injection_enabled() {
            self.warn(DISABLED_TEXT);
            return DENIED;
        }
        let (Some(u), Some(t), Some(instance)) =
            (small_int(p[0]), small_int(p[1]), small_int(p[2]))
        else {
            return DENIED;
        };
        if t > ty::INTERMITTENT {
            return DENIED;
        }
        let mut next = self.failures;
        let r = match u {
            0..=unit::SENSOR_LAST => {
                let Some(su) = SensorUnit::from_failure_unit(u) else {
                    self.warn(SENSOR_TEXT);
                    return MavResult::MAV_RESULT_UNSUPPORTED;
                };
                if instance > 1 {
                    return DENIED;
                }
                let fault = match t {
                    ty::OK => SensorFault::Ok,
                    ty::OFF => SensorFault::Off,
                    ty::STUCK => SensorFault::Stuck,
                    ty::GARBAGE => SensorFault::Garbage,
                    ty::WRONG => SensorFault::Wrong,
                    ty::SLOW => SensorFault::Slow,
                    _ => return self.unsupported("sensors", t),
                };
                next.sensors.set(su, fault);
                ACCEPTED
            }
            unit::SYSTEM_MOTOR => {
                let n = ctx.vehicle.model().airframe.rotor_count();
                let fault = match t {
                    ty::OK => RotorFault::Healthy,
                    ty::OFF => RotorFault::Off,
                    ty::STUCK => RotorFault::Stuck,
                    ty::SLOW => RotorFault::Slow,
                    _ => return self.unsupported("motor", t),
                };
                let rotors = match usize::from(instance) {
                    0 => 0..n,
                    k if k <= n => k - 1..k,
                    _ => return DENIED,
                };
                for (i, m) in next.motors.iter_mut().enumerate() {
                    if rotors.contains(&i) {
                        *m = fault;
                    }
                }
                ACCEPTED
            }
            unit::SYSTEM_BATTERY | unit::SYSTEM_RC_SIGNAL | unit::SYSTEM_MAVLINK_SIGNAL => {
                if instance > 1 {
                    return DENIED;
                }
                let off = match t {
                    ty::OK => false,
                    ty::OFF => true,
                    _ => return self.unsupported("this unit", t),
                };
                match u {
                    unit::SYSTEM_BATTERY => next.battery_off = off,
                    unit::SYSTEM_RC_SIGNAL => next.rc_signal_off = off,
                    _ => next.mavlink_signal_off = off,
                }
                ACCEPTED
            }
            unit::SYSTEM_SERVO | unit::SYSTEM_AVOIDANCE => {
                self.warn("Failure injection: no servos or avoidance to fail");
                MavResult::MAV_RESULT_UNSUPPORTED
            }
            _ => return DENIED,
        };
        next.generation += 1;
        self.failures = next;
        r
    }

    fn unsupported(&mut self, what: &str, t: u8) -> MavResult {
        self.warn(&format!("Failure type {t} not simulated for {what}"));
        MavResult::MAV_RESULT_UNSUPPORTED
    }

    /// MAV_CMD_DO_FLIGHTTERMINATION: p1 > 0.5 terminates (motors off at once, latched until
    /// reboot) while armed; DENIED when disarmed, for p1 <= 0.5 (termination cannot be undone) and
    /// for NaN.
    pub(super) fn flight_termination(&mut self, c: &Command, ctx: &mut LinkCtx) -> MavResult {
        let p1 = c.params[0];
        if !(p1.is_finite() && p1 > 0.5) {
            return MavResult::MAV_RESULT_DENIED;
        }
        match ctx.vehicle.request(
            ctx.now_s,
            Request::FlightTermination,
            ctx.state,
            ctx.sensors,
        ) {
            Ok(()) => MavResult::MAV_RESULT_ACCEPTED,
            Err(r) if r.is_no_op() => MavResult::MAV_RESULT_ACCEPTED,
            Err(r) => {
                self.refused(r);
                MavResult::MAV_RESULT_DENIED
            }
        }
    }
}
