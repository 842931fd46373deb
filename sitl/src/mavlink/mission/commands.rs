//! Mission commands: MAV_CMD_MISSION_START (p1 first item; NaN or < 0 keeps the current one; p2
//! ignored) -> AUTO.MISSION, and MAV_CMD_DO_SET_MISSION_CURRENT (p1 seq, p2 1 resets jump
//! counters). May use the mission module, the context and `firmware`.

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
            MAV_RESULT_TEMPORARILY_REJECTED as TEMPORARILY_REJECTED,
        };
        let v = &mut *ctx.vehicle;
        let len = v.mission().len();
        let seq_param = |x: f32| -> Result<Option<u16>, ()> {
            if x.is_nan() || x < 0.0 {
                Ok(None)
            } else if x.is_finite() && x.fract() == 0.0 && (x as usize) < len {
                Ok(Some(x as u16))
            } else {
                Err(())
            }
        };
        match command {
            MavCmd::MAV_CMD_MISSION_START => {
                // Without a mission the mode request below refuses (no valid mission).
                let first = match seq_param(p[0]) {
                    Ok(f) => f,
                    Err(()) if len == 0 => None,
                    Err(()) => return (DENIED, None),
                };
                let req = Request::SetMode(FlightMode::Mission);
                match v.request(ctx.now_s, req, ctx.state, ctx.sensors) {
                    Ok(()) => {}
                    Err(r) if r.is_no_op() => {}
                    Err(r) => return (TEMPORARILY_REJECTED, Some(r)),
                }
                if let Some(k) = first {
                    let _ = v.mission_mut().set_current(k, true);
                }
                (ACCEPTED, None)
            }
            MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT => {
                if p[0].is_nan() {
                    return (DENIED, None);
                }
                let Ok(Some(k)) = seq_param(p[0]) else {
                    return (DENIED, None);
                };
                let reset = p[1] == 1.0;
                match v.mission_mut().set_current(k, reset) {
                    Ok(()) => (ACCEPTED, None),
                    Err(_) => (DENIED, None),
                }
            }
            _ => (MavResult::MAV_RESULT_UNSUPPORTED, None),
        }
    }
}
