//! What the commander reports: events (STATUSTEXT), their severities, disarm reasons, and the
//! fixed-size event queue.

use super::modes::{per_mode, FlightMode};
use super::EVENT_QUEUE_LEN;

/// Why the vehicle disarmed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DisarmReason {
    /// Disarm request, landed.
    Command,
    /// Forced disarm request (kill; possibly in the air).
    Forced,
    /// COM_DISARM_PRFLT: no takeoff after arming.
    AutoPreflight,
    /// COM_DISARM_LAND: landed after a flight.
    AutoLanded,
    /// A failsafe with action Terminate or Lockdown.
    Failsafe,
}

/// STATUSTEXT severity (syslog / MAVLink MAV_SEVERITY order, 0 most severe).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Severity {
    /// 0.
    Emergency,
    /// 1.
    Alert,
    /// 2.
    Critical,
    /// 3.
    Error,
    /// 4.
    Warning,
    /// 5.
    Notice,
    /// 6.
    Info,
}

/// A notice for the operator (the link turns those with a text into STATUSTEXT).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Event {
    /// Mode changed; `failsafe` when the commander itself switched.
    ModeChanged {
        /// Previous mode.
        from: FlightMode,
        /// New mode.
        to: FlightMode,
        /// Switched by a failsafe.
        failsafe: bool,
    },
    /// Armed.
    Armed {
        /// Pre-arm checks were skipped.
        forced: bool,
    },
    /// Disarmed.
    Disarmed(DisarmReason),
    /// The land detector saw the vehicle leave the ground.
    TakeoffDetected,
    /// Takeoff altitude reached (mode becomes Hold).
    TakeoffDone,
    /// The land detector saw the vehicle land.
    Landed,
    /// Offboard setpoints stopped for COM_OF_LOSS_T.
    OffboardLost,
    /// Manual input stopped for COM_RC_LOSS_T in a manual mode while armed.
    ManualControlLost,
    /// The position estimate became invalid in a mode that needs it.
    PositionLost,
    /// No GCS heartbeat for COM_DL_LOSS_T.
    DataLinkLost,
    /// GCS heartbeats again.
    DataLinkRegained,
    /// Battery at or below BAT_LOW_THR.
    BatteryLow,
    /// Battery at or below BAT_CRIT_THR.
    BatteryCritical,
    /// Battery at or below BAT_EMERGEN_THR.
    BatteryEmergency,
    /// Outside GF_MAX_HOR_DIST / GF_MAX_VER_DIST.
    GeofenceBreach,
    /// Home changed (the link sends HOME_POSITION).
    HomeSet,
    /// The failure detector found a rotor whose measured speed does not follow its command
    /// (`rotor`: 0-based motor-order index; the text names it 1-based, as PX4's motor numbers).
    MotorFailure {
        /// Motor-order index, 0-based, < `airframe::MAX_ROTORS`.
        rotor: usize,
    },
    /// The failure detector found roll past FD_FAIL_R or pitch past FD_FAIL_P for longer than
    /// FD_FAIL_R_TTRI / FD_FAIL_P_TTRI (PX4's "critical failure").
    AttitudeFailure,
    /// Flight termination: motors off, latched until reboot (command or failure detector).
    Terminated,
    /// The onboard estimator stopped fusing the GPS while armed (PX4 `estimatorCheck.cpp`).
    GnssFusionStopped,
    /// The onboard estimator started fusing the GPS while armed.
    GnssFusionStarted,
}

/// STATUSTEXT of [`Event::MotorFailure`] per rotor (1-based in the text, as PX4's motor numbers).
const MOTOR_FAILURE_TEXT: [&str; crate::airframe::MAX_ROTORS] = [
    "Motor failure detected: motor 1",
    "Motor failure detected: motor 2",
    "Motor failure detected: motor 3",
    "Motor failure detected: motor 4",
    "Motor failure detected: motor 5",
    "Motor failure detected: motor 6",
    "Motor failure detected: motor 7",
    "Motor failure detected: motor 8",
    "Motor failure detected: motor 9",
    "Motor failure detected: motor 10",
    "Motor failure detected: motor 11",
    "Motor failure detected: motor 12",
];

impl Event {
    /// STATUSTEXT text (at most 50 characters); `None` for events the link reports otherwise
    /// (plain mode changes go out in HEARTBEAT, home in HOME_POSITION).
    pub fn text(&self) -> Option<&'static str> {
        Some(match self {
            Event::ModeChanged {
                to, failsafe: true, ..
            } => {
                per_mode!(*to, "Failsafe activated: switching to ", "")
            }
            Event::ModeChanged { .. } | Event::HomeSet => return None,
            Event::Armed { forced: false } => "Armed by external command",
            Event::Armed { forced: true } => "Armed by external command (forced)",
            Event::Disarmed(DisarmReason::Command) => "Disarmed by external command",
            Event::Disarmed(DisarmReason::Forced) => "Disarmed by external command (forced)",
            Event::Disarmed(DisarmReason::AutoPreflight) => "Disarmed by auto preflight disarming",
            Event::Disarmed(DisarmReason::AutoLanded) => "Disarmed by landing",
            Event::Disarmed(DisarmReason::Failsafe) => "Disarmed by failsafe",
            Event::TakeoffDetected => "Takeoff detected",
            Event::TakeoffDone => "Takeoff altitude reached",
            Event::Landed => "Landing detected",
            Event::OffboardLost => "Failsafe: offboard control lost",
            Event::ManualControlLost => "Failsafe: manual control lost",
            Event::PositionLost => "Failsafe: position estimate lost",
            Event::DataLinkLost => "Connection to ground station lost",
            Event::DataLinkRegained => "Connection to ground station regained",
            Event::BatteryLow => "Low battery level",
            Event::BatteryCritical => "Critical battery level",
            Event::BatteryEmergency => "Emergency battery level, land now",
            Event::GeofenceBreach => "Geofence exceeded",
            Event::MotorFailure { rotor } => MOTOR_FAILURE_TEXT
                .get(*rotor)
                .copied()
                .unwrap_or("Motor failure detected"),
            Event::AttitudeFailure => "Critical failure detected: attitude",
            Event::Terminated => "Flight termination active",
            Event::GnssFusionStopped => "GNSS data fusion stopped",
            Event::GnssFusionStarted => "GNSS data fusion started",
        })
    }

    /// Severity for STATUSTEXT.
    pub fn severity(&self) -> Severity {
        match self {
            Event::ModeChanged { failsafe: true, .. }
            | Event::OffboardLost
            | Event::ManualControlLost
            | Event::PositionLost
            | Event::BatteryCritical
            | Event::GeofenceBreach
            | Event::MotorFailure { .. }
            | Event::AttitudeFailure
            | Event::Disarmed(DisarmReason::Failsafe) => Severity::Critical,
            Event::BatteryEmergency | Event::Terminated => Severity::Emergency,
            Event::DataLinkLost | Event::BatteryLow | Event::GnssFusionStopped => Severity::Warning,
            Event::Disarmed(DisarmReason::Forced) => Severity::Warning,
            _ => Severity::Info,
        }
    }
}

/// Fixed-size FIFO of events; when full the oldest is dropped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct EventQueue {
    pub(super) buf: [Option<Event>; EVENT_QUEUE_LEN],
    pub(super) head: usize,
    pub(super) len: usize,
    pub(super) dropped: u32,
}

impl EventQueue {
    pub(super) const fn new() -> Self {
        Self {
            buf: [None; EVENT_QUEUE_LEN],
            head: 0,
            len: 0,
            dropped: 0,
        }
    }
    /// Out of line (cold: only when something happens): inlined, its ~100 bytes were copied
    /// into each of the five functions that push (docs/embedded.md, "Flash (H14j)").
    #[inline(never)]
    pub(super) fn push(&mut self, e: Event) {
        if self.len == EVENT_QUEUE_LEN {
            if let Some(slot) = self.buf.get_mut(self.head) {
                *slot = None;
            }
            self.head = (self.head + 1) % EVENT_QUEUE_LEN;
            self.len -= 1;
            self.dropped = self.dropped.saturating_add(1);
        }
        if let Some(slot) = self.buf.get_mut((self.head + self.len) % EVENT_QUEUE_LEN) {
            *slot = Some(e);
        }
        self.len += 1;
    }
    pub(super) fn pop(&mut self) -> Option<Event> {
        if self.len == 0 {
            return None;
        }
        let e = self.buf.get_mut(self.head).and_then(Option::take);
        self.head = (self.head + 1) % EVENT_QUEUE_LEN;
        self.len -= 1;
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn queue_drops_oldest() {
        let mut q = EventQueue::new();
        for _ in 0..EVENT_QUEUE_LEN {
            q.push(Event::Landed);
        }
        q.push(Event::TakeoffDone);
        assert_eq!(q.dropped, 1);
        let mut n = 0;
        let mut last = None;
        while let Some(e) = q.pop() {
            n += 1;
            last = Some(e);
        }
        assert_eq!(n, EVENT_QUEUE_LEN);
        assert_eq!(last, Some(Event::TakeoffDone));
    }
}
