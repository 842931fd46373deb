//! Mission commands, as PX4: MAV_CMD_MISSION_START (p1 first item, -1 keeps the current one;
//! p2 ignored) -> AUTO.MISSION and arm, DENIED without a valid mission, with a NaN or
//! out-of-range p1, or when the mode change or the arming is refused; and
//! MAV_CMD_DO_SET_MISSION_CURRENT (p1 seq, p2 1 resets jump counters), FAILED out of range. May use the mission module, the context and `firmware`.

use super::MissionLink;
use crate::mavlink::context::LinkCtx;
use ::mavlink::dialects::common::{MavCmd, MavResult};
use firmware::commander::{FlightMode, Refusal, Request};

impl MissionLink {
    /// The MAV_RESULT of `command` with params `p` and, for a commander refusal, its reason (the
    /// bridge turns it into a STATUSTEXT). Other commands are UNSUPPORTED.
    pub fn command(
        &mut self,
        command: MavCmd,
        p: &[f32; 7],
        ctx: &mut LinkCtx,
    ) -> (MavResult, Option<Refusal>) {
        use MavResult::{
            MAV_RESULT_ACCEPTED as ACCEPTED, MAV_RESULT_DENIED as DENIED,
            MAV_RESULT_FAILED as FAILED,
        };
        let v = &mut *ctx.vehicle;
        let len = v.mission().len();
        match command {
            MavCmd::MAV_CMD_MISSION_START => {
                // PX4 Commander: DENIED without a valid mission or with p1 outside
                // [-1, count); else switch to Mission and arm, DENIED if either is refused.
                if !v.mission().is_valid() {
                    return (DENIED, Some(Refusal::NoMission));
                }
                let p1 = p[0];
                if !(p1.is_finite() && p1.fract() == 0.0 && p1 >= -1.0 && (p1 as f64) < len as f64)
                {
                    return (DENIED, None);
                }
                let mode = Request::SetMode(FlightMode::Mission);
                match v.request(ctx.now_s, mode, ctx.state, ctx.sensors) {
                    Ok(()) => {}
                    Err(r) if r.is_no_op() => {}
                    Err(r) => return (DENIED, Some(r)),
                }
                if p1 >= 0.0 {
                    let _ = v.mission_mut().set_current(p1 as u16, true);
                }
                if !v.commander().armed() {
                    let arm = Request::Arm { force: false };
                    if let Err(r) = v.request(ctx.now_s, arm, ctx.state, ctx.sensors) {
                        return (DENIED, Some(r));
                    }
                }
                (ACCEPTED, None)
            }
            MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT => {
                // PX4 navigator: FAILED unless p1 is a finite index of the mission.
                let k = p[0];
                if !(k.is_finite() && k >= 0.0 && k.fract() == 0.0 && (k as f64) < len as f64) {
                    return (FAILED, None);
                }
                let reset = p[1] == 1.0;
                match v.mission_mut().set_current(k as u16, reset) {
                    Ok(()) => (ACCEPTED, None),
                    Err(_) => (FAILED, None),
                }
            }
            _ => (MavResult::MAV_RESULT_UNSUPPORTED, None),
        }
    }
}
