//! Scenario files: any text through `Scenario::from_toml_str` (parse and validate), and a valid
//! one back through `to_toml_string`.
#![no_main]
use libfuzzer_sys::fuzz_target;
use sitl::headless::scenario::Scenario;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // Airframe paths would read files: keep the fuzzer to presets and inline values.
    if text.contains('/') || text.contains('\\') || text.contains(".toml") {
        return;
    }
    if let Ok(s) = Scenario::from_toml_str(text) {
        let again = Scenario::from_toml_str(&s.to_toml_string());
        assert!(again.is_ok(), "round trip failed: {again:?}");
    }
});
