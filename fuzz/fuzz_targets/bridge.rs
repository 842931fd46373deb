//! The bridge fed CRC-valid frames of every message id of the common dialect, in any order.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    octolink_fuzz::Rig::new().run(data, octolink_fuzz::all_ids());
});
