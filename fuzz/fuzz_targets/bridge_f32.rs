//! The `bridge` target with the f32 controller core behind the bridge (`octolink sitl --core
//! f32`): every conversion of `sitl::physics::core::CoreVehicle` fed what the fuzzer sends.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    octolink_fuzz::Rig::with_core(octolink_fuzz::Scalar::F32).run(data, octolink_fuzz::all_ids());
});
