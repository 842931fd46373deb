//! MAV_CMD_DO_ORBIT (MAVSDK `Action.do_orbit`, QGC's Orbit button) -> [`Request::Orbit`], and its
//! two-step answer: IN_PROGRESS (progress 0) at once, ACCEPTED at the first tick the vehicle flies
//! the orbit (FAILED if it left Orbit mode before).
//!
//! Parameters (MAVLink spec, PX4 `FlightTaskOrbit::applyCommandParameters`): p1 radius m
//! (positive: clockwise), p2 tangential speed m/s, p3 ORBIT_YAW_BEHAVIOUR 0..4 (5 = unchanged), p4 orbits
//! (ignored, as PX4: unlimited), centre p5/p6 (COMMAND_LONG: lat/lon deg; COMMAND_INT: x/y 1e-7
//! deg, INT32_MAX = unset), p7 altitude AMSL m (whatever the frame, as PX4; COMMAND_INT needs a
//! global frame). NaN (COMMAND_LONG) / INT32_MAX (COMMAND_INT x, y) mean "unset"; anything else that is
//! not finite, out of range, or an impossible latitude/longitude is DENIED with no state change.
//! Decisions: `docs/orbit-follow-calibration.md`. May use the bridge, commands, px4 and firmware.

use super::commands::Command;
use super::Bridge;
use crate::mavlink::context::{LinkCtx, Snapshot};
use crate::mavlink::wire::{Inbound, OutMsg, Outbound, AUTOPILOT_COMPONENT_ID};
use ::mavlink::dialects::common::{MavCmd, MavFrame, MavResult};
use firmware::commander::{FlightMode, OrbitRequest, OrbitYaw, Refusal, Request};
use nalgebra::Vector2;

/// ORBIT_YAW_BEHAVIOUR_UNCHANGED (MAVLink): keep the current yaw behaviour.
const YAW_BEHAVIOUR_UNCHANGED: u8 = 5;

/// An orbit accepted with IN_PROGRESS, waiting for its final ACK.
#[derive(Clone, Copy, Debug)]
pub struct PendingAck {
    dest: crate::mavlink::wire::Dest,
    target_system: u8,
    target_component: u8,
}

impl Bridge {
    /// DO_ORBIT: parse, request, and answer IN_PROGRESS (final ACK from [`Bridge::orbit_tick`]).
    pub(super) fn orbit(&mut self, inb: &Inbound, c: &Command, ctx: &mut LinkCtx) -> MavResult {
        let Some(req) = self.orbit_request(c) else {
            return MavResult::MAV_RESULT_DENIED;
        };
        match ctx
            .vehicle
            .request(ctx.now_s, Request::Orbit(req), ctx.state, ctx.sensors)
        {
            Ok(()) => {
                self.orbit_ack = Some(PendingAck {
                    dest: inb.reply_dest(),
                    target_system: inb.sender_system(),
                    target_component: inb.header.component_id,
                });
                MavResult::MAV_RESULT_IN_PROGRESS
            }
            Err(Refusal::InvalidParameter) => MavResult::MAV_RESULT_DENIED,
            Err(r) => {
                // PX4's Commander: "Orbit command rejected", TEMPORARILY_REJECTED.
                self.refused(r);
                MavResult::MAV_RESULT_TEMPORARILY_REJECTED
            }
        }
    }

    /// The firmware request of `c`; `None` (DENIED) for a value that is neither valid nor unset.
    fn orbit_request(&self, c: &Command) -> Option<OrbitRequest> {
        let p = &c.params;
        let opt = |v: f32| -> Option<Option<f64>> {
            if v.is_nan() {
                Some(None)
            } else if v.is_finite() {
                Some(Some(f64::from(v)))
            } else {
                None
            }
        };
        let radius_m = opt(p[0])?;
        let speed_m_s = opt(p[1])?;
        let yaw = match opt(p[2])? {
            None => None,
            Some(y) if y == f64::from(YAW_BEHAVIOUR_UNCHANGED) => None,
            Some(y) if y >= 0.0 && y.fract() == 0.0 && y < 256.0 => {
                Some(OrbitYaw::from_mavlink(y as u8)?)
            }
            Some(_) => return None,
        };
        let (lat, lon) = c.lat_lon_deg;
        let lat_lon = match c.frame {
            Some(frame) => {
                let global = matches!(
                    frame,
                    MavFrame::MAV_FRAME_GLOBAL
                        | MavFrame::MAV_FRAME_GLOBAL_INT
                        | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
                        | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
                        | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT
                        | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT
                );
                if !global {
                    return None;
                }
                // COMMAND_INT: x or y INT32_MAX (NaN here) leaves the centre unset.
                (lat.is_finite() && lon.is_finite()).then_some((lat, lon))
            }
            None => match (opt(lat as f32)?, opt(lon as f32)?) {
                (Some(_), Some(_)) => Some((lat, lon)),
                (None, None) => None,
                // One of the two set: an incomplete centre.
                _ => return None,
            },
        };
        let center_ned_m = match lat_lon {
            None => None,
            Some((lat, lon)) => {
                if !(-90.0..=90.0).contains(&lat) || !(-180.0..=180.0).contains(&lon) {
                    return None;
                }
                let (n, e, _) = self.origin.to_local(lat, lon, self.origin.alt_amsl_m);
                Some(Vector2::new(n, e))
            }
        };
        // AMSL whatever the frame, as PX4 (FlightTaskOrbit: `_global_local_alt0 - param7`).
        let z_ned_m = opt(p[6])?.map(|alt| self.origin.alt_amsl_m - alt);
        Some(OrbitRequest {
            radius_m,
            speed_m_s,
            yaw,
            center_ned_m,
            z_ned_m,
        })
    }

    /// Once per tick after the vehicle stepped: the final ACK of an orbit that started.
    pub(super) fn orbit_tick(&mut self, snap: &Snapshot) {
        let Some(a) = self.orbit_ack.take() else {
            return;
        };
        let result = if snap.vehicle.commander().mode() == FlightMode::Orbit {
            MavResult::MAV_RESULT_ACCEPTED
        } else {
            MavResult::MAV_RESULT_FAILED
        };
        let cmd = MavCmd::MAV_CMD_DO_ORBIT as u16;
        for e in self.executed.values_mut() {
            if e.result == MavResult::MAV_RESULT_IN_PROGRESS {
                e.result = result;
            }
        }
        self.out.push(Outbound {
            dest: a.dest,
            component_id: AUTOPILOT_COMPONENT_ID,
            msg: OutMsg::Ack {
                command: cmd,
                result: result as u8,
                target_system: a.target_system,
                target_component: a.target_component,
            },
        });
    }
}
