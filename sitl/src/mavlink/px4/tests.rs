//! Pins every PX4 encoding to the values PX4 puts on the wire.

use super::*;

#[test]
fn custom_mode_layout_is_main_in_bits_16_to_23_sub_in_24_to_31() {
    // PX4's px4_custom_mode union: reserved u16, main_mode u8, sub_mode u8 (little endian).
    let expected: [(FlightMode, u32); 10] = [
        (FlightMode::Manual, 0x0001_0000),
        (FlightMode::AltCtl, 0x0002_0000),
        (FlightMode::PosCtl, 0x0003_0000),
        (FlightMode::Takeoff, 0x0204_0000),
        (FlightMode::Hold, 0x0304_0000),
        (FlightMode::Mission, 0x0404_0000),
        (FlightMode::Rtl, 0x0504_0000),
        (FlightMode::Land, 0x0604_0000),
        (FlightMode::Offboard, 0x0006_0000),
        (FlightMode::Stabilized, 0x0007_0000),
    ];
    for (mode, cm) in expected {
        assert_eq!(custom_mode(mode), cm, "{mode:?}");
        assert_eq!(mode_from_custom_mode(cm), Some(mode), "{mode:?}");
        // The low 16 bits are ignored on the way in.
        assert_eq!(mode_from_custom_mode(cm | 0xBEEF), Some(mode));
    }
}

#[test]
fn main_sub_decoding_follows_px4() {
    // AUTO with sub 0 is Mission; sub modes are ignored outside AUTO.
    assert_eq!(mode_from_main_sub(4, 0), Some(FlightMode::Mission));
    assert_eq!(mode_from_main_sub(3, 9), Some(FlightMode::PosCtl));
    // ACRO (5), AUTO.READY (4/1), AUTO.PRECLAND (4/9): not Octolink's. AUTO.FOLLOW_TARGET (4/8)
    // is Follow Me; POSCTL/ORBIT (3/1) decodes as Position (Orbit is entered with DO_ORBIT only).
    assert_eq!(mode_from_main_sub(5, 0), None);
    assert_eq!(mode_from_main_sub(4, 1), None);
    assert_eq!(mode_from_main_sub(4, 8), Some(FlightMode::FollowTarget));
    assert_eq!(mode_from_main_sub(3, 1), Some(FlightMode::PosCtl));
    assert_eq!(mode_from_main_sub(4, 9), None);
    assert_eq!(mode_from_main_sub(0, 0), None);
    for m in FlightMode::ALL
        .into_iter()
        .filter(|m| *m != FlightMode::Orbit)
    {
        let (main, sub) = main_sub(m);
        assert_eq!(mode_from_main_sub(main, sub), Some(m));
    }
    assert_eq!(main_sub(FlightMode::Orbit), (3, 1));
}

#[test]
fn mav_state_values() {
    assert_eq!(mav_state(SystemStatus::Standby) as u8, 3);
    assert_eq!(mav_state(SystemStatus::Active) as u8, 4);
    assert_eq!(mav_state(SystemStatus::Critical) as u8, 5);
}

#[test]
fn landed_state_values() {
    assert_eq!(mav_landed_state(LandedState::OnGround) as u8, 1);
    assert_eq!(mav_landed_state(LandedState::InAir) as u8, 2);
    assert_eq!(mav_landed_state(LandedState::Takeoff) as u8, 3);
    assert_eq!(mav_landed_state(LandedState::Landing) as u8, 4);
}

#[test]
fn mission_result_values() {
    let cases = [
        (ItemError::Error, 1),
        (ItemError::UnsupportedFrame, 2),
        (ItemError::Unsupported, 3),
        (ItemError::NoSpace, 4),
        (ItemError::InvalidParam(1), 6),
        (ItemError::InvalidParam(4), 9),
        (ItemError::InvalidParam(5), 10),
        (ItemError::InvalidParam(6), 11),
        (ItemError::InvalidParam(7), 12),
        // Out-of-range parameter numbers clamp to PARAM1 / PARAM7.
        (ItemError::InvalidParam(0), 6),
        (ItemError::InvalidParam(9), 12),
        (ItemError::InvalidSequence, 13),
        (ItemError::Cancelled, 15),
    ];
    for (e, code) in cases {
        assert_eq!(mav_mission_result(e) as u8, code, "{e:?}");
    }
}

#[test]
fn mission_state_values() {
    let cases = [
        (MissionState::NoMission, 1),
        (MissionState::NotStarted, 2),
        (MissionState::Active, 3),
        (MissionState::Paused, 4),
        (MissionState::Complete, 5),
    ];
    for (s, v) in cases {
        assert_eq!(mav_mission_state(s) as u8, v, "{s:?}");
    }
}

#[test]
fn severity_values_are_syslog_order() {
    let cases = [
        (Severity::Emergency, 0),
        (Severity::Alert, 1),
        (Severity::Critical, 2),
        (Severity::Error, 3),
        (Severity::Warning, 4),
        (Severity::Notice, 5),
        (Severity::Info, 6),
    ];
    for (s, v) in cases {
        assert_eq!(mav_severity(s) as u8, v, "{s:?}");
    }
}
