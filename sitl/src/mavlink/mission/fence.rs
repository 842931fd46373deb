//! Fence (MAV_MISSION_TYPE_FENCE) and rally (MAV_MISSION_TYPE_RALLY) transfers, as PX4's
//! `MavlinkMissionManager` answers them:
//!
//! - **Upload**: MISSION_COUNT (more than `FENCE_CAPACITY` = 64 fence items or
//!   `RALLY_CAPACITY` = 8 rally points: MAV_MISSION_NO_SPACE at once, nothing allocated) ->
//!   MISSION_REQUEST_INT of that type per item -> MISSION_ITEM_INT (or MISSION_ITEM) -> each
//!   item converted to the local frame and validated as it arrives (`firmware::geofence`: codes
//!   in `docs/geofence.md`) -> MISSION_ACK. The new fence or rally list replaces the old one only
//!   when the last item passed the whole-fence check (open polygon); a refused, cancelled or
//!   timed-out upload leaves the stored one as it was. COUNT 0 and MISSION_CLEAR_ALL of the type
//!   (or ALL) clear it. Retries and the final-ACK repeat as the mission upload ([`super::RETRY_S`],
//!   [`super::MAX_RETRIES`]). One fence/rally upload at a time, independent of a mission upload;
//!   another client's COUNT meanwhile is DENIED.
//! - **Download**: served by [`super::download`] from [`MissionLink::list`] (items as uploaded).
//! - The opaque id (ACK, MISSION_COUNT, MISSION_CURRENT fence_id / rally_points_id) is the CRC-32
//!   of the items, as the mission's.
//!
//! May use the mission module's state and helpers, the context, px4 encodings, geo and `firmware`.

use super::convert::{item_crc, to_input, RawItem, Xy};
use super::rally::push_rally;
use super::{
    ack, ack_accepted, ack_error, request, warn, MissionLink, Partner, MAX_RETRIES, RETRY_S,
    TYPE_FENCE, TYPE_MISSION, TYPE_RALLY,
};
use crate::mavlink::context::LinkCtx;
use crate::mavlink::geo::GeoOrigin;
use crate::mavlink::wire::{Outbound, UndecodedItem};
use crate::physics::core::CoreVehicle;
use ::mavlink::dialects::common::{MavMessage, MavMissionResult, MISSION_ACK_DATA};
use firmware::geofence::{
    cmd, FenceItem, GeofenceBuilder, RallyPoints, FENCE_CAPACITY, RALLY_CAPACITY,
};
use firmware::mission::ItemError;
use num_traits::FromPrimitive;

/// What an upload builds.
enum Building {
    Fence(Box<GeofenceBuilder>),
    Rally(RallyPoints),
}

/// A fence or rally upload in progress.
struct GeoUpload {
    partner: Partner,
    mission_type: u8,
    count: u16,
    next: u16,
    items: Vec<RawItem>,
    building: Building,
    last_sent_s: f64,
    retries: u32,
}

/// Fence and rally state of the link: the items as uploaded (the firmware holds the fence and the
/// rally points themselves), the upload in progress, the last finished upload.
#[derive(Default)]
pub struct GeoLink {
    fence: Vec<RawItem>,
    rally: Vec<RawItem>,
    upload: Option<GeoUpload>,
    /// (partner, mission_type, count, opaque_id) of the last accepted upload.
    last: Option<(Partner, u8, u16, u32)>,
    /// Fence and rally uploads accepted.
    pub uploads_accepted: u64,
    /// Fence and rally uploads refused, cancelled or timed out.
    pub uploads_failed: u64,
}

fn is_geo(t: u8) -> bool {
    t == TYPE_FENCE || t == TYPE_RALLY
}

fn crc_of(items: &[RawItem]) -> u32 {
    let crc = items.iter().fold(0, item_crc);
    if crc == 0 && !items.is_empty() {
        1
    } else {
        crc
    }
}

/// The local position of a fence or rally item: north-east, m, and z (NED down m for AMSL and
/// local frames, up above home for relative frames), by the waypoint conversion (frames,
/// lat/lon range checks). lat = lon = 0 (no position) is INVALID_PARAM5_X.
pub fn local_position(
    raw: &RawItem,
    xy: Xy,
    origin: &GeoOrigin,
) -> Result<([f64; 2], f64), ItemError> {
    let as_waypoint = RawItem {
        command: firmware::mission::cmd::NAV_WAYPOINT,
        ..*raw
    };
    let input = to_input(&as_waypoint, xy, origin)?;
    let ne = input.ne_m.ok_or(ItemError::InvalidParam(5))?;
    Ok((ne, input.z))
}

/// One uploaded fence item as the firmware's [`FenceItem`] (5000..=5004, else UNSUPPORTED).
pub fn fence_item(raw: &RawItem, xy: Xy, origin: &GeoOrigin) -> Result<FenceItem, ItemError> {
    if !(cmd::RETURN_POINT..=cmd::CIRCLE_EXCLUSION).contains(&raw.command) {
        return Err(ItemError::Unsupported);
    }
    let (ne_m, _) = local_position(raw, xy, origin)?;
    Ok(FenceItem {
        command: raw.command,
        param1: f64::from(raw.params[0]),
        ne_m,
    })
}

/// PX4's navigator message when the mission has an item the fence does not allow (the mission
/// is then not valid: Mission mode and arming in it are refused).
pub(super) fn warn_fence_violation(v: &mut CoreVehicle, out: &mut Vec<Outbound>) {
    if let Some(k) = v.mission_fence_violation() {
        warn(out, &format!("Geofence violation for waypoint {}", k + 1));
    }
}

fn name(t: u8) -> &'static str {
    if t == TYPE_FENCE {
        "Geofence"
    } else {
        "Rally"
    }
}

impl MissionLink {
    /// The stored items of `mission_type` (empty for unknown types), as uploaded.
    pub fn list(&self, mission_type: u8) -> &[RawItem] {
        match mission_type {
            TYPE_MISSION => &self.stored,
            TYPE_FENCE => &self.geo.fence,
            TYPE_RALLY => &self.geo.rally,
            _ => &[],
        }
    }

    /// The opaque id (CRC-32 of the items) of the list of `mission_type`.
    pub fn list_id(&self, mission_type: u8) -> u32 {
        crc_of(self.list(mission_type))
    }

    /// Fence and rally messages (by their mission_type); false for anything else.
    pub(super) fn geo_handle(
        &mut self,
        from: &Partner,
        msg: &MavMessage,
        ctx: &mut LinkCtx,
        out: &mut Vec<Outbound>,
    ) -> bool {
        match msg {
            MavMessage::MISSION_COUNT(c) if is_geo(c.mission_type as u8) => {
                self.geo_count(from, c.count, c.mission_type as u8, ctx, out)
            }
            MavMessage::MISSION_ITEM_INT(i) if is_geo(i.mission_type as u8) => {
                let t = (i.seq, i.mission_type as u8);
                self.geo_item(from, t, RawItem::from_item_int(i), ctx, out)
            }
            MavMessage::MISSION_ITEM(i) if is_geo(i.mission_type as u8) => {
                let t = (i.seq, i.mission_type as u8);
                self.geo_item(from, t, RawItem::from_item(i), ctx, out)
            }
            MavMessage::MISSION_ACK(a) if is_geo(a.mission_type as u8) => {
                self.geo_client_ack(from, a, out)
            }
            MavMessage::MISSION_CLEAR_ALL(c) if is_geo(c.mission_type as u8) => {
                let t = c.mission_type as u8;
                if self.geo_clear(t, ctx.vehicle) {
                    ack_accepted(out, from, t, 0);
                } else {
                    warn(out, "Clear refused: upload active");
                    ack_error(out, from, t, ItemError::Error);
                }
            }
            _ => return false,
        }
        true
    }

    /// Clear the fence or rally list (`TYPE_FENCE`, `TYPE_RALLY`); false while its upload runs.
    pub(super) fn geo_clear(&mut self, mission_type: u8, v: &mut CoreVehicle) -> bool {
        if self
            .geo
            .upload
            .as_ref()
            .is_some_and(|u| u.mission_type == mission_type)
        {
            return false;
        }
        if mission_type == TYPE_FENCE {
            self.geo.fence.clear();
            // An empty fence / rally list: neither core refuses it.
            let _ = v.set_geofence(firmware::geofence::Geofence::new());
        } else {
            self.geo.rally.clear();
            let _ = v.set_rally(RallyPoints::new());
        }
        self.geo.last = None;
        true
    }

    fn geo_count(
        &mut self,
        from: &Partner,
        count: u16,
        mission_type: u8,
        ctx: &mut LinkCtx,
        out: &mut Vec<Outbound>,
    ) {
        if let Some(up) = &self.geo.upload {
            if !up.partner.same_client(from) {
                warn(out, "Fence/rally upload denied: another upload active");
                ack(
                    out,
                    from,
                    mission_type,
                    MavMissionResult::MAV_MISSION_DENIED,
                    0,
                );
                return;
            }
            // The same client starts again.
            self.geo.upload = None;
        }
        let capacity = if mission_type == TYPE_FENCE {
            FENCE_CAPACITY
        } else {
            RALLY_CAPACITY
        };
        if usize::from(count) > capacity {
            self.geo.uploads_failed += 1;
            let what = name(mission_type);
            warn(
                out,
                &format!("{what} refused: {count} items, max {capacity}"),
            );
            ack_error(out, from, mission_type, ItemError::NoSpace);
            return;
        }
        if count == 0 {
            self.geo_clear(mission_type, ctx.vehicle);
            self.geo.uploads_accepted += 1;
            ack_accepted(out, from, mission_type, 0);
            return;
        }
        let building = if mission_type == TYPE_FENCE {
            Building::Fence(Box::default())
        } else {
            Building::Rally(RallyPoints::new())
        };
        self.geo.upload = Some(GeoUpload {
            partner: *from,
            mission_type,
            count,
            next: 0,
            items: Vec::with_capacity(usize::from(count)),
            building,
            last_sent_s: ctx.now_s,
            retries: 0,
        });
        request(out, from, mission_type, 0, true);
    }

    fn geo_fail(&mut self, seq: u16, e: ItemError, out: &mut Vec<Outbound>, why: &str) {
        if let Some(up) = self.geo.upload.take() {
            self.geo.uploads_failed += 1;
            let what = name(up.mission_type);
            warn(out, &format!("{what} item {seq} refused: {why}"));
            ack_error(out, &up.partner, up.mission_type, e);
        }
    }

    fn geo_item(
        &mut self,
        from: &Partner,
        (seq, mission_type): (u16, u8),
        (raw, xy): (RawItem, Xy),
        ctx: &mut LinkCtx,
        out: &mut Vec<Outbound>,
    ) {
        let Some(up) = self.geo.upload.as_mut() else {
            // The last item again: our final ACK was lost.
            if let Some((p, t, count, id)) = self.geo.last {
                if p.same_client(from) && t == mission_type && seq.checked_add(1) == Some(count) {
                    ack_accepted(out, from, t, id);
                    return;
                }
            }
            ack_error(out, from, mission_type, ItemError::Error);
            return;
        };
        if !up.partner.same_client(from) {
            ack_error(out, from, mission_type, ItemError::Error);
            return;
        }
        if mission_type != up.mission_type {
            self.geo_fail(seq, ItemError::Error, out, "wrong mission type");
            return;
        }
        if seq != up.next {
            if seq < up.next {
                up.last_sent_s = ctx.now_s;
                request(out, &up.partner, up.mission_type, up.next, true);
            }
            return;
        }
        let origin = &ctx.extra.origin;
        let with_reason = |e: ItemError| (e, e.reason());
        let pushed = match &mut up.building {
            Building::Fence(b) => fence_item(&raw, xy, origin)
                .map_err(with_reason)
                .and_then(|it| b.push(&it).map_err(|e| (e.item_error(), e.reason()))),
            Building::Rally(r) => push_rally(r, &raw, xy, origin).map_err(with_reason),
        };
        if let Err((e, why)) = pushed {
            self.geo_fail(seq, e, out, why);
            return;
        }
        up.items.push(raw);
        up.next += 1;
        up.retries = 0;
        up.last_sent_s = ctx.now_s;
        if up.next < up.count {
            request(out, &up.partner, up.mission_type, up.next, true);
            return;
        }
        let Some(up) = self.geo.upload.take() else {
            return;
        };
        let id = crc_of(&up.items);
        // The f32 core may refuse what the f64 builder accepted (a polygon only just simple,
        // rounded): the upload then fails as a refused fence does and nothing changes.
        let stored = match up.building {
            Building::Fence(b) => b
                .finish(id)
                .and_then(|fence| ctx.vehicle.set_geofence(fence))
                .map_err(|e| (e.item_error(), e.reason())),
            Building::Rally(r) => ctx
                .vehicle
                .set_rally(r.with_opaque_id(id))
                .map_err(|_| (ItemError::InvalidParam(5), "rally point out of range")),
        };
        if let Err((e, why)) = stored {
            self.geo.uploads_failed += 1;
            warn(out, &format!("{} refused: {why}", name(up.mission_type)));
            ack_error(out, &up.partner, up.mission_type, e);
            return;
        }
        if up.mission_type == TYPE_FENCE {
            self.geo.fence = up.items;
            warn_fence_violation(ctx.vehicle, out);
        } else {
            self.geo.rally = up.items;
        }
        self.geo.last = Some((up.partner, up.mission_type, up.count, id));
        self.geo.uploads_accepted += 1;
        ack_accepted(out, &up.partner, up.mission_type, id);
    }

    /// An undecodable item (unknown command or frame number) of the fence/rally upload of `from`:
    /// the upload ends UNSUPPORTED / UNSUPPORTED_FRAME; true when it was one.
    pub(super) fn geo_undecoded(
        &mut self,
        from: &Partner,
        it: &UndecodedItem,
        out: &mut Vec<Outbound>,
    ) -> bool {
        let ours = self.geo.upload.as_ref().is_some_and(|u| {
            u.partner.same_client(from) && u.mission_type == it.mission_type && u.next == it.seq
        });
        if ours {
            let e = if ::mavlink::dialects::common::MavFrame::from_u8(it.frame).is_some() {
                ItemError::Unsupported
            } else {
                ItemError::UnsupportedFrame
            };
            self.geo_fail(it.seq, e, out, e.reason());
        }
        ours
    }

    /// The client's MISSION_ACK of a fence/rally type: cancels its upload (a download needs no
    /// state).
    fn geo_client_ack(&mut self, from: &Partner, a: &MISSION_ACK_DATA, out: &mut Vec<Outbound>) {
        let t = a.mission_type as u8;
        let cancel = self
            .geo
            .upload
            .as_ref()
            .is_some_and(|u| u.partner.same_client(from) && u.mission_type == t);
        if cancel {
            self.geo.upload = None;
            self.geo.uploads_failed += 1;
            warn(out, &format!("{} upload cancelled: unchanged", name(t)));
        }
    }

    /// Repeat an unanswered request after RETRY_S; give up (OPERATION_CANCELLED, nothing
    /// changed) after MAX_RETRIES.
    pub(super) fn geo_tick(&mut self, now_s: f64, out: &mut Vec<Outbound>) {
        let Some(up) = self.geo.upload.as_mut() else {
            return;
        };
        if now_s - up.last_sent_s < RETRY_S {
            return;
        }
        if up.retries < MAX_RETRIES {
            up.retries += 1;
            up.last_sent_s = now_s;
            request(out, &up.partner, up.mission_type, up.next, true);
            return;
        }
        if let Some(up) = self.geo.upload.take() {
            self.geo.uploads_failed += 1;
            warn(
                out,
                &format!("{} upload timed out: unchanged", name(up.mission_type)),
            );
            let cancelled = crate::mavlink::px4::mav_mission_result(ItemError::Cancelled);
            ack(out, &up.partner, up.mission_type, cancelled, 0);
        }
    }
}
