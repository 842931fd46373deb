//! MAV_CMD_PREFLIGHT_STORAGE through the bridge, with a real parameter file in a temp dir.

use super::{acks, texts, Rig, ACCEPTED, DENIED, FAILED};
use crate::storage::params::{sitl_defaults, ParamStore};
use ::mavlink::dialects::common::MavCmd;
use firmware::commander::Request;
use firmware::params::ParamType;

const CMD: u16 = MavCmd::MAV_CMD_PREFLIGHT_STORAGE as u16;

fn storage(r: &mut Rig, p1: f32) -> u8 {
    let out = r.command(
        MavCmd::MAV_CMD_PREFLIGHT_STORAGE,
        [p1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        0,
    );
    let a = acks(&out);
    assert_eq!(a.len(), 1, "one ACK: {a:?}");
    assert_eq!(a[0].0, CMD);
    a[0].1
}

#[test]
fn load_reset_save_and_refusals() {
    let dir = tempfile::tempdir().unwrap();
    let store = ParamStore::new(dir.path().join("params"));
    let mut r = Rig::new();
    // No storage configured: FAILED, nothing changes.
    assert_eq!(storage(&mut r, 0.0), FAILED);
    r.bridge.param_store = Some(store.clone());

    let mut on_disk = sitl_defaults();
    on_disk.set("MIS_TAKEOFF_ALT", 9.0, ParamType::F32).unwrap();
    on_disk.set("MAV_SYS_ID", 7.0, ParamType::I32).unwrap();
    store.save(&on_disk).unwrap();
    r.vehicle
        .set_param("MPC_XY_CRUISE", 6.0, ParamType::F32)
        .unwrap();
    // Load: defaults, then the file; MAV_SYS_ID stays the instance's.
    assert_eq!(storage(&mut r, 0.0), ACCEPTED);
    let p = *r.vehicle.params();
    assert_eq!(p.get_by_name("MIS_TAKEOFF_ALT"), Some(9.0));
    assert_eq!(p.get_by_name("MPC_XY_CRUISE"), Some(5.0));
    assert_eq!(p.get_by_name("MAV_SYS_ID"), Some(1.0));
    // The SITL's defaults, not the firmware table's (the rig's vehicle started on those).
    assert_eq!(p.get_by_name("EKF2_EN"), Some(1.0));
    assert!(!r.bridge.save_requested);

    // Hostile param1: DENIED, no change, no save.
    for bad in [f32::NAN, f32::INFINITY, -1.5, 3.0, 1e9] {
        assert_eq!(storage(&mut r, bad), DENIED, "{bad}");
        assert_eq!(*r.vehicle.params(), p);
        assert!(!r.bridge.save_requested);
    }
    // Truncated as PX4's (int)param1: 1.7 is a save.
    assert_eq!(storage(&mut r, 1.7), ACCEPTED);
    assert!(std::mem::take(&mut r.bridge.save_requested));

    // Reset: the SITL's defaults (system id kept), saved by the loop.
    assert_eq!(storage(&mut r, 2.0), ACCEPTED);
    assert_eq!(*r.vehicle.params(), sitl_defaults());
    assert!(std::mem::take(&mut r.bridge.save_requested));

    // A corrupt file: FAILED, set aside, values unchanged.
    std::fs::write(store.path(), b"\x00\x01garbage").unwrap();
    r.vehicle
        .set_param("MPC_XY_CRUISE", 7.0, ParamType::F32)
        .unwrap();
    let out = r.command(MavCmd::MAV_CMD_PREFLIGHT_STORAGE, [0.0; 7], 0);
    assert_eq!(acks(&out), vec![(CMD, FAILED)]);
    assert!(texts(&out)
        .iter()
        .any(|(_, t)| t == "Error loading settings"));
    assert_eq!(r.vehicle.params().get_by_name("MPC_XY_CRUISE"), Some(7.0));
    assert!(!store.path().exists());

    // Armed: TEMPORARILY_REJECTED for every action.
    r.step();
    r.vehicle
        .request(r.now_s, Request::Arm { force: true }, &r.state, &r.sensors)
        .unwrap();
    for p1 in [0.0, 1.0, 2.0] {
        assert_eq!(
            storage(&mut r, p1),
            ::mavlink::dialects::common::MavResult::MAV_RESULT_TEMPORARILY_REJECTED as u8
        );
    }
    assert!(!r.bridge.save_requested);
}
