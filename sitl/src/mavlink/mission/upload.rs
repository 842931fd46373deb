//! Mission upload: MISSION_COUNT -> MISSION_REQUEST_INT per item -> MISSION_ITEM(_INT) ->
//! MISSION_ACK; retries, cancellation by the client, timeouts (fence and rally: `fence`).
//!
//! Each item is converted ([`super::convert`]) and validated by `firmware::mission` as it arrives;
//! the new mission replaces the old one only after the last item and the whole-mission checks.
//! May use the mission module's state and helpers, the context, px4 encodings and `firmware`.

use super::convert::{to_input, RawItem, Xy};
use super::{
    ack, ack_accepted, ack_error, request, warn, LastUpload, MissionLink, Partner, Upload,
    FLOAT_CLIENTS, MAX_RETRIES, RETRY_S, STALL_PENALTY_S, TYPE_MISSION,
};
use crate::mavlink::context::LinkCtx;
use crate::mavlink::px4;
use crate::mavlink::wire::{Inbound, Outbound, UndecodedItem};
use ::mavlink::dialects::common::{MavFrame, MavMissionResult, MISSION_ACK_DATA};
use firmware::mission::{ItemError, MissionItem, MISSION_CAPACITY};
use num_traits::FromPrimitive;

impl MissionLink {
    /// Remember whether `from` uploads float (MISSION_ITEM) or INT (MISSION_ITEM_INT) items.
    pub(super) fn note_float(&mut self, from: &Partner, float: bool) {
        self.float_clients.retain(|p| !p.same_client(from));
        if float {
            if self.float_clients.len() >= FLOAT_CLIENTS {
                self.float_clients.remove(0);
            }
            self.float_clients.push(*from);
        }
    }

    /// MISSION_COUNT: start (or restart) an upload, clear with 0, refuse fence/rally items.
    pub(super) fn count(
        &mut self,
        from: &Partner,
        count: u16,
        mission_type: u8,
        ctx: &mut LinkCtx,
        out: &mut Vec<Outbound>,
    ) {
        match mission_type {
            // Fence and rally COUNTs never get here (`fence`).
            TYPE_MISSION => {}
            _ => {
                ack_error(out, from, mission_type, ItemError::Unsupported);
                return;
            }
        }
        let denied = MavMissionResult::MAV_MISSION_DENIED;
        // The retry budget a restart keeps (a COUNT is one more try until an item arrives).
        let mut retries = 0;
        if let Some(up) = &self.upload {
            if !up.partner.same_client(from) {
                warn(out, "Mission upload denied: another upload active");
                ack(out, from, mission_type, denied, 0);
                return;
            }
            if up.stalled && up.retries >= MAX_RETRIES {
                self.expire_upload(ctx.now_s, out);
                return;
            }
            // The same client starts again (its first COUNT or our first request got lost).
            retries = if up.stalled { up.retries + 1 } else { 0 };
            self.upload = None;
        }
        if let Some((p, t)) = self.stalled {
            if ctx.now_s - t < STALL_PENALTY_S && p.same_address(from) {
                warn(out, "Mission upload denied: last one stalled");
                ack(out, from, mission_type, denied, 0);
                return;
            }
        }
        if self.download.is_some_and(|(p, _)| p.same_client(from)) {
            self.download = None;
        }
        if usize::from(count) > MISSION_CAPACITY {
            self.uploads_failed += 1;
            warn(out, "Mission refused: too many items (max 128)");
            ack_error(out, from, mission_type, ItemError::NoSpace);
            return;
        }
        if count == 0 {
            self.stored.clear();
            ctx.vehicle.mission_mut().clear();
            self.last_upload = None;
            self.uploads_accepted += 1;
            ack_accepted(out, from, mission_type, 0);
            return;
        }
        self.upload = Some(Upload {
            partner: *from,
            count,
            next: 0,
            items: Vec::with_capacity(usize::from(count)),
            plan: Box::default(),
            last_sent_s: ctx.now_s,
            retries,
            stalled: true,
            int: !self.float_clients.contains(from),
        });
        let int = !self.float_clients.contains(from);
        request(out, from, TYPE_MISSION, 0, int);
    }

    pub(super) fn fail_upload(&mut self, seq: u16, e: ItemError, out: &mut Vec<Outbound>) {
        if let Some(up) = self.upload.take() {
            self.uploads_failed += 1;
            warn(out, &format!("Mission item {seq} refused: {}", e.reason()));
            ack_error(out, &up.partner, TYPE_MISSION, e);
        }
    }

    /// One item of an upload: `(seq, mission_type)` and the item in stored form with its
    /// horizontal part as received.
    pub(super) fn item(
        &mut self,
        from: &Partner,
        (seq, mission_type): (u16, u8),
        (raw, xy): (RawItem, Xy),
        ctx: &mut LinkCtx,
        out: &mut Vec<Outbound>,
    ) {
        let Some(up) = self.upload.as_mut() else {
            // No upload: the last item again means our final ACK was lost.
            if let Some(last) = self.last_upload {
                if last.partner.same_client(from) && seq.checked_add(1) == Some(last.count) {
                    ack_accepted(out, from, TYPE_MISSION, last.opaque_id);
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
        if mission_type != TYPE_MISSION {
            self.fail_upload(seq, ItemError::Error, out);
            return;
        }
        if seq != up.next {
            if seq < up.next {
                // A repeat: the client did not see our request for `next`.
                let next = up.next;
                up.last_sent_s = ctx.now_s;
                request(out, &up.partner, TYPE_MISSION, next, up.int);
            }
            // Ahead of sequence: ignored; the retry timer asks for the right one again.
            return;
        }
        let parsed =
            to_input(&raw, xy, &ctx.extra.origin).and_then(|input| MissionItem::parse(&input));
        let item = match parsed {
            // The count is known: a jump outside the mission is refused at its own item.
            Ok(MissionItem::Jump { target, .. }) if target >= up.count || target == seq => {
                self.fail_upload(seq, ItemError::InvalidParam(1), out);
                return;
            }
            Ok(i) => i,
            Err(e) => {
                self.fail_upload(seq, e, out);
                return;
            }
        };
        if let Err(e) = up.plan.push(item, raw.autocontinue != 0) {
            self.fail_upload(seq, e, out);
            return;
        }
        // Request the rest the way the client answers (PX4's _int_mode).
        up.int = matches!(xy, Xy::Int(..));
        up.items.push(raw);
        up.next += 1;
        up.retries = 0;
        up.stalled = false;
        up.last_sent_s = ctx.now_s;
        if up.next < up.count {
            let next = up.next;
            request(out, &up.partner, TYPE_MISSION, next, up.int);
            return;
        }
        // Complete: whole-mission checks, then swap.
        if let Err((k, e)) = up.plan.validate() {
            self.fail_upload(k, e, out);
            return;
        }
        let Some(up) = self.upload.take() else { return };
        let previous = core::mem::replace(&mut self.stored, up.items);
        let opaque_id = self.opaque_id();
        let v = &mut *ctx.vehicle;
        if let Err(e) = v.mission_mut().replace(&up.plan, opaque_id) {
            // Only the f32 core can refuse (in practice never: same capacity); nothing changes.
            self.stored = previous;
            self.uploads_failed += 1;
            warn(out, &format!("Mission refused: {}", e.reason()));
            ack_error(out, &up.partner, TYPE_MISSION, e);
            return;
        }
        super::fence::warn_fence_violation(v, out);
        if let Some(k) = self
            .stored
            .iter()
            .position(|i| i.current != 0)
            .filter(|k| *k > 0)
        {
            let _ = v.mission_mut().set_current(k as u16, false);
        }
        self.last_upload = Some(LastUpload {
            partner: up.partner,
            count: up.count,
            opaque_id,
        });
        self.uploads_accepted += 1;
        ack_accepted(out, &up.partner, TYPE_MISSION, opaque_id);
    }

    /// A MISSION_ITEM(_INT) that could not be decoded (unknown command or frame id).
    pub fn undecoded_item(&mut self, inb: &Inbound, it: &UndecodedItem, out: &mut Vec<Outbound>) {
        let from = Partner::of(inb);
        if self.geo_undecoded(&from, it, out) {
            return;
        }
        let Some(up) = self.upload.as_ref() else {
            return;
        };
        if !up.partner.same_client(&from) || it.mission_type != TYPE_MISSION || it.seq != up.next {
            return;
        }
        let known_frame = MavFrame::from_u8(it.frame).is_some();
        let e = if known_frame {
            ItemError::Unsupported
        } else {
            ItemError::UnsupportedFrame
        };
        self.fail_upload(it.seq, e, out);
    }

    /// The client's MISSION_ACK: ends a download, or cancels its upload.
    pub(super) fn client_ack(
        &mut self,
        from: &Partner,
        a: &MISSION_ACK_DATA,
        out: &mut Vec<Outbound>,
    ) {
        if let Some((p, _)) = self.download {
            if p.same_client(from) {
                // Download finished (or the client gave up): either way, done.
                self.download = None;
                return;
            }
        }
        if let Some(up) = self.upload.as_mut() {
            let unsupported = MavMissionResult::MAV_MISSION_UNSUPPORTED;
            if up.partner.same_client(from) && a.mavtype == unsupported {
                // PX4: the client does not support this request kind; ask with the other.
                up.int = !up.int;
                let (p, n, int) = (up.partner, up.next, up.int);
                request(out, &p, TYPE_MISSION, n, int);
                return;
            }
        }
        let cancel = self
            .upload
            .as_ref()
            .is_some_and(|u| u.partner.same_client(from) && a.mission_type as u8 == TYPE_MISSION);
        if cancel {
            self.upload = None;
            self.uploads_failed += 1;
            warn(out, "Mission upload cancelled: mission unchanged");
        }
    }

    /// Repeat an unanswered request after [`RETRY_S`]; give up after [`MAX_RETRIES`].
    pub(super) fn upload_timeouts(&mut self, now_s: f64, out: &mut Vec<Outbound>) {
        let mut give_up = false;
        if let Some(up) = self.upload.as_mut() {
            if now_s - up.last_sent_s >= RETRY_S {
                if up.retries < MAX_RETRIES {
                    up.retries += 1;
                    up.last_sent_s = now_s;
                    if up.stalled {
                        // No item yet: maybe the client speaks only the other kind.
                        up.int = !up.int;
                    }
                    let (p, n) = (up.partner, up.next);
                    request(out, &p, TYPE_MISSION, n, up.int);
                } else {
                    give_up = true;
                }
            }
        }
        if give_up {
            self.expire_upload(now_s, out);
        }
    }

    /// Give the upload up (retry budget spent): OPERATION_CANCELLED to its partner, the mission
    /// unchanged; a partner that never sent an item is remembered as stalled.
    fn expire_upload(&mut self, now_s: f64, out: &mut Vec<Outbound>) {
        if let Some(up) = self.upload.take() {
            self.uploads_failed += 1;
            if up.stalled {
                self.stalled = Some((up.partner, now_s));
            }
            warn(out, "Mission upload timed out: mission unchanged");
            let cancelled = px4::mav_mission_result(ItemError::Cancelled);
            ack(out, &up.partner, TYPE_MISSION, cancelled, 0);
        }
    }
}
