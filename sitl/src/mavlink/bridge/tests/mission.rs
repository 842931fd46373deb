//! A mission round trip through the bridge: upload two items, download them, clear.

use super::Rig;
use crate::mavlink::wire::{InMsg, OutMsg, Outbound};
use ::mavlink::dialects::common::{
    MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType, MISSION_ACK_DATA,
    MISSION_CLEAR_ALL_DATA, MISSION_COUNT_DATA, MISSION_ITEM_INT_DATA, MISSION_REQUEST_INT_DATA,
    MISSION_REQUEST_LIST_DATA,
};

fn msgs(out: Vec<Outbound>) -> Vec<MavMessage> {
    out.into_iter()
        .filter_map(|o| match o.msg {
            OutMsg::Msg(m) => Some(m),
            OutMsg::Ack { .. } => None,
        })
        .collect()
}

pub(super) fn item(seq: u16, command: MavCmd, x: i32, y: i32, z: f32) -> InMsg {
    InMsg::Msg(MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        seq,
        command,
        x,
        y,
        z,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        target_system: 1,
        target_component: 1,
        autocontinue: 1,
        ..Default::default()
    }))
}

#[test]
fn upload_then_download_returns_the_items_and_the_same_opaque_id() {
    let mut r = Rig::new();
    r.step();
    let o = r.bridge.origin;
    let (lat, lon) = (
        (o.lat_deg * 1e7).round() as i32,
        (o.lon_deg * 1e7).round() as i32,
    );
    let out = msgs(
        r.send(InMsg::Msg(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: 2,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        }))),
    );
    assert!(matches!(&out[..], [MavMessage::MISSION_REQUEST_INT(q)] if q.seq == 0));
    let out = msgs(r.send(item(0, MavCmd::MAV_CMD_NAV_TAKEOFF, 0, 0, 5.0)));
    assert!(matches!(&out[..], [MavMessage::MISSION_REQUEST_INT(q)] if q.seq == 1));
    let out = msgs(r.send(item(1, MavCmd::MAV_CMD_NAV_WAYPOINT, lat + 899, lon, 5.0)));
    let opaque_id = match &out[..] {
        [MavMessage::MISSION_ACK(a)] => {
            assert_eq!(a.mavtype, MavMissionResult::MAV_MISSION_ACCEPTED);
            assert_eq!((a.target_system, a.target_component), (255, 190));
            assert_ne!(a.opaque_id, 0);
            a.opaque_id
        }
        other => panic!("{other:?}"),
    };
    assert_eq!(r.vehicle.mission().len(), 2);
    assert_eq!(r.bridge.mission.uploads_accepted, 1);
    // Download.
    let out = msgs(r.send(InMsg::Msg(MavMessage::MISSION_REQUEST_LIST(
        MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        },
    ))));
    assert!(
        matches!(&out[..], [MavMessage::MISSION_COUNT(c)] if c.count == 2 && c.opaque_id == opaque_id)
    );
    let out = msgs(r.send(InMsg::Msg(MavMessage::MISSION_REQUEST_INT(
        MISSION_REQUEST_INT_DATA {
            seq: 1,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        },
    ))));
    match &out[..] {
        [MavMessage::MISSION_ITEM_INT(i)] => {
            assert_eq!((i.seq, i.command), (1, MavCmd::MAV_CMD_NAV_WAYPOINT));
            assert_eq!((i.x, i.y, i.z), (lat + 899, lon, 5.0));
            assert_eq!(i.frame, MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT);
        }
        other => panic!("{other:?}"),
    }
    // Beyond the list: INVALID_SEQUENCE.
    let out = msgs(r.send(InMsg::Msg(MavMessage::MISSION_REQUEST_INT(
        MISSION_REQUEST_INT_DATA {
            seq: 2,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        },
    ))));
    assert!(matches!(&out[..], [MavMessage::MISSION_ACK(a)]
        if a.mavtype == MavMissionResult::MAV_MISSION_INVALID_SEQUENCE));
    r.send(InMsg::Msg(MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: 1,
        target_component: 1,
        ..Default::default()
    })));
    // Clear.
    let out = msgs(r.send(InMsg::Msg(MavMessage::MISSION_CLEAR_ALL(
        MISSION_CLEAR_ALL_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        },
    ))));
    assert!(matches!(&out[..], [MavMessage::MISSION_ACK(a)]
        if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED));
    assert!(r.vehicle.mission().is_empty());
}

#[test]
fn a_bad_item_refuses_the_upload_with_its_code_and_keeps_the_old_mission() {
    let mut r = Rig::new();
    r.step();
    r.send(InMsg::Msg(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: 1,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    })));
    // A waypoint without a position: INVALID_PARAM5_X, plus a STATUSTEXT.
    let out = msgs(r.send(item(0, MavCmd::MAV_CMD_NAV_WAYPOINT, 0, 0, 5.0)));
    assert!(out.iter().any(|m| matches!(m, MavMessage::MISSION_ACK(a)
        if a.mavtype == MavMissionResult::MAV_MISSION_INVALID_PARAM5_X)));
    assert!(out.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(_))));
    assert!(r.vehicle.mission().is_empty());
    assert_eq!(r.bridge.mission.uploads_failed, 1);
}
