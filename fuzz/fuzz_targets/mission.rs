//! The mission protocol state machine fed any sequence of MISSION_* frames (and COMMAND_LONG),
//! with time steps, flight-software steps and the protocol's timers in between.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    octolink_fuzz::Rig::new().run(data, octolink_fuzz::MISSION_IDS);
});
