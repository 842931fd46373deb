//! Any bytes as one UDP datagram through the transport's decoder.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (frames, errors) = sitl::mavlink::transport::decode_datagram(data);
    // Every frame needs at least 8 bytes (MAVLink 1 header + CRC) of the datagram.
    assert!(frames.len() * 8 <= data.len());
    assert!(errors as usize <= data.len() + 1);
});
