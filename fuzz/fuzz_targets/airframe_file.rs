//! Airframe files: any text parsed as an `AirframeFile` and checked by `to_airframe`.
#![no_main]
use libfuzzer_sys::fuzz_target;
use sitl::headless::scenario::AirframeFile;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(file) = toml::from_str::<AirframeFile>(text) {
        let _ = file.to_airframe();
    }
});
