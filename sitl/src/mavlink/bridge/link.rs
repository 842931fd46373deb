//! Link state the telemetry needs beyond the vehicle: RC input from RC_CHANNELS_OVERRIDE (and the
//! RC_CHANNELS it echoes), the flight clock of FLIGHT_INFORMATION, and the per-link message builder
//! that serves both next to [`telemetry::build`].
//!
//! RC_CHANNELS_OVERRIDE is RC input, as PX4 treats it (`MavlinkReceiver::handle_message_rc_channels_override`
//! publishes `input_rc`): channels 1-4 are roll, pitch, throttle, yaw (PX4's default RC_MAP_*),
//! PWM µs, 1000..2000 (centre 1500; throttle 1000 = 0, 2000 = 1). Roll/pitch/yaw high = right /
//! forward / clockwise. A channel at 0 or 65535 ("released" / "ignore") in 1-4 makes the message
//! carry no stick input (counted in [`Bridge::setpoints_ignored`]). The sticks reach the commander
//! through the same path as MANUAL_CONTROL, so the manual modes fly from them and RC loss
//! (COM_RC_LOSS_T, NAV_RCL_ACT) applies when they stop. COM_RC_IN_MODE picks the sources: 0 RC only,
//! 1 MANUAL_CONTROL only, 2 and 3 both, 4 none. RC_CHANNELS is streamed only while RC input is
//! fresh (PX4 sends it on each `input_rc`), with the override's channels.
//!
//! May use the bridge, the context, telemetry and `firmware`.

use super::Bridge;
use crate::mavlink::context::{LinkCtx, Snapshot};
use crate::mavlink::telemetry;
use ::mavlink::dialects::common::{
    MavMessage, FLIGHT_INFORMATION_DATA, RC_CHANNELS_DATA, RC_CHANNELS_OVERRIDE_DATA,
};
use ::mavlink::MessageData;
use firmware::commander::ManualInput;

/// Channels RC_CHANNELS_OVERRIDE carries.
pub const RC_CHANNELS: usize = 18;

/// The last RC input received.
#[derive(Clone, Copy, Debug, Default)]
pub struct RcInput {
    /// Channel values, PWM µs (0: not sent).
    pub channels: [u16; RC_CHANNELS],
    /// When it arrived, s since boot (`None`: never).
    pub at_s: Option<f64>,
}

/// Arming and takeoff times for FLIGHT_INFORMATION.
#[derive(Clone, Copy, Debug, Default)]
pub struct FlightClock {
    /// UTC µs at arming (0: disarmed).
    pub arming_utc_us: u64,
    /// UTC µs at takeoff (0: not flying since this arming).
    pub takeoff_utc_us: u64,
    /// Armings since boot (the flight id).
    pub flights: u64,
    armed: bool,
    landed: bool,
}

fn utc_us() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64)
}

impl FlightClock {
    /// Follow the commander's armed and landed state (once per tick).
    pub fn update(&mut self, armed: bool, landed: bool) {
        if armed && !self.armed {
            self.arming_utc_us = utc_us();
            self.takeoff_utc_us = 0;
            self.flights += 1;
        } else if !armed {
            self.arming_utc_us = 0;
            self.takeoff_utc_us = 0;
        }
        if armed && !landed && self.landed && self.takeoff_utc_us == 0 {
            self.takeoff_utc_us = utc_us();
        }
        self.armed = armed;
        self.landed = landed;
    }
}

/// Stick value of a PWM channel, -1..1 around 1500 µs (`None`: released or ignored).
fn stick(pwm: u16) -> Option<f64> {
    (pwm != 0 && pwm != u16::MAX).then(|| ((f64::from(pwm) - 1500.0) / 500.0).clamp(-1.0, 1.0))
}

impl Bridge {
    /// RC_CHANNELS_OVERRIDE -> RC input (see the module docs).
    pub(super) fn rc_override(&mut self, m: &RC_CHANNELS_OVERRIDE_DATA, ctx: &mut LinkCtx) {
        if m.target_system != self.system_id && m.target_system != 0 {
            return;
        }
        if matches!(ctx.vehicle.params().com_rc_in_mode(), 1 | 4) {
            self.setpoints_ignored += 1;
            return;
        }
        let ch = [
            m.chan1_raw,
            m.chan2_raw,
            m.chan3_raw,
            m.chan4_raw,
            m.chan5_raw,
            m.chan6_raw,
            m.chan7_raw,
            m.chan8_raw,
            m.chan9_raw,
            m.chan10_raw,
            m.chan11_raw,
            m.chan12_raw,
            m.chan13_raw,
            m.chan14_raw,
            m.chan15_raw,
            m.chan16_raw,
            m.chan17_raw,
            m.chan18_raw,
        ];
        let (Some(roll), Some(pitch), Some(thr), Some(yaw)) =
            (stick(ch[0]), stick(ch[1]), stick(ch[2]), stick(ch[3]))
        else {
            self.setpoints_ignored += 1;
            return;
        };
        let input = ManualInput {
            x: pitch,
            y: roll,
            z: (thr + 1.0) / 2.0,
            r: yaw,
        };
        if ctx.vehicle.set_manual_input(ctx.now_s, input).is_err() {
            self.setpoints_ignored += 1;
            return;
        }
        self.rc = RcInput {
            channels: ch.map(|c| if c == u16::MAX { 0 } else { c }),
            at_s: Some(ctx.now_s),
        };
    }

    /// Whether MANUAL_CONTROL is a manual input source now (COM_RC_IN_MODE 1, 2, 3).
    pub(super) fn joystick_allowed(ctx: &LinkCtx) -> bool {
        !matches!(ctx.vehicle.params().com_rc_in_mode(), 0 | 4)
    }

    /// Every message `id` stands for on a link, appended to `out`: the bridge-state ones (see
    /// [`Bridge::link_message`]), else [`telemetry::build_all`].
    pub fn link_messages(&self, id: u32, s: &Snapshot, out: &mut Vec<MavMessage>) {
        match id {
            RC_CHANNELS_DATA::ID | FLIGHT_INFORMATION_DATA::ID => {
                out.extend(self.link_message(id, s));
            }
            _ => telemetry::build_all(id, s, out),
        }
    }

    /// Message `id` for a link: the bridge-state ones (RC_CHANNELS, FLIGHT_INFORMATION), else
    /// [`telemetry::build`].
    pub fn link_message(&self, id: u32, s: &Snapshot) -> Option<MavMessage> {
        match id {
            RC_CHANNELS_DATA::ID => self.rc_channels(s),
            FLIGHT_INFORMATION_DATA::ID => {
                Some(MavMessage::FLIGHT_INFORMATION(FLIGHT_INFORMATION_DATA {
                    arming_time_utc: self.flight.arming_utc_us,
                    takeoff_time_utc: self.flight.takeoff_utc_us,
                    flight_uuid: self.flight.flights,
                    time_boot_ms: (s.now_s * 1000.0) as u32,
                    landing_time: 0,
                }))
            }
            _ => telemetry::build(id, s),
        }
    }

    fn rc_channels(&self, s: &Snapshot) -> Option<MavMessage> {
        let at = self.rc.at_s?;
        if s.now_s - at > s.vehicle.params().com_rc_loss_t_s() {
            return None;
        }
        let c = self.rc.channels;
        let count = c.iter().rposition(|v| *v != 0).map_or(0, |i| i + 1);
        Some(MavMessage::RC_CHANNELS(RC_CHANNELS_DATA {
            time_boot_ms: (s.now_s * 1000.0) as u32,
            chan1_raw: c[0],
            chan2_raw: c[1],
            chan3_raw: c[2],
            chan4_raw: c[3],
            chan5_raw: c[4],
            chan6_raw: c[5],
            chan7_raw: c[6],
            chan8_raw: c[7],
            chan9_raw: c[8],
            chan10_raw: c[9],
            chan11_raw: c[10],
            chan12_raw: c[11],
            chan13_raw: c[12],
            chan14_raw: c[13],
            chan15_raw: c[14],
            chan16_raw: c[15],
            chan17_raw: c[16],
            chan18_raw: c[17],
            chancount: count as u8,
            // Full strength (254; 255 would mean "unknown").
            rssi: 254,
        }))
    }
}
