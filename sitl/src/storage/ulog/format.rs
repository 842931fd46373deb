//! ULog message encoding (ULog file format, version 1): every message is `msg_size: u16`
//! (payload bytes), `msg_type: u8`, payload; all integers little-endian. May use the standard
//! library only.

/// File magic: "ULog" then 0x01 0x12 0x35.
pub const MAGIC: [u8; 7] = [0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35];
/// File format version written.
pub const VERSION: u8 = 1;

/// ULog message types written here.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MsgType {
    /// 'B' flag bits.
    FlagBits = b'B' as isize,
    /// 'F' format definition.
    Format = b'F' as isize,
    /// 'I' information.
    Info = b'I' as isize,
    /// 'P' parameter.
    Parameter = b'P' as isize,
    /// 'A' add_logged (subscription).
    AddLogged = b'A' as isize,
    /// 'D' data.
    Data = b'D' as isize,
    /// 'L' logged string.
    Logging = b'L' as isize,
    /// 'O' dropout.
    Dropout = b'O' as isize,
}

/// One message: header and `payload` (truncated at 65535 bytes, the u16 size limit).
pub fn msg(ty: MsgType, payload: &[u8]) -> Vec<u8> {
    let payload = payload
        .get(..payload.len().min(u16::MAX as usize))
        .unwrap_or(&[]);
    let mut b = Vec::with_capacity(3 + payload.len());
    b.extend_from_slice(&(payload.len() as u16).to_le_bytes());
    b.push(ty as u8);
    b.extend_from_slice(payload);
    b
}

/// The 16-byte file header with start timestamp `start_us` (µs).
pub fn file_header(start_us: u64) -> Vec<u8> {
    let mut b = MAGIC.to_vec();
    b.push(VERSION);
    b.extend_from_slice(&start_us.to_le_bytes());
    b
}

/// Flag bits: no compatible or incompatible flags, no appended data (40-byte payload).
pub fn flag_bits() -> Vec<u8> {
    msg(MsgType::FlagBits, &[0u8; 40])
}

/// An 'I' (or 'P') style key/value payload: key length, key "type name", value bytes.
fn key_value(ty: MsgType, key: &str, value: &[u8]) -> Vec<u8> {
    let key = key.get(..key.len().min(255)).unwrap_or("");
    let mut p = Vec::with_capacity(1 + key.len() + value.len());
    p.push(key.len() as u8);
    p.extend_from_slice(key.as_bytes());
    p.extend_from_slice(value);
    msg(ty, &p)
}

/// Information `name` = `value` as `char[len] name`.
pub fn info_string(name: &str, value: &str) -> Vec<u8> {
    key_value(
        MsgType::Info,
        &format!("char[{}] {name}", value.len()),
        value.as_bytes(),
    )
}

/// Parameter `name` = `value`: `int32_t name` when `is_int`, else `float name`.
pub fn parameter(name: &str, is_int: bool, value: f64) -> Vec<u8> {
    if is_int {
        key_value(
            MsgType::Parameter,
            &format!("int32_t {name}"),
            &(value as i32).to_le_bytes(),
        )
    } else {
        key_value(
            MsgType::Parameter,
            &format!("float {name}"),
            &(value as f32).to_le_bytes(),
        )
    }
}

/// add_logged: subscription `msg_id` to instance `multi_id` of topic `name`.
pub fn add_logged(multi_id: u8, msg_id: u16, name: &str) -> Vec<u8> {
    let mut p = vec![multi_id];
    p.extend_from_slice(&msg_id.to_le_bytes());
    p.extend_from_slice(name.as_bytes());
    msg(MsgType::AddLogged, &p)
}

/// Data of subscription `msg_id`: the topic's fields as bytes.
pub fn data(msg_id: u16, fields: &[u8]) -> Vec<u8> {
    let mut p = Vec::with_capacity(2 + fields.len());
    p.extend_from_slice(&msg_id.to_le_bytes());
    p.extend_from_slice(fields);
    msg(MsgType::Data, &p)
}

/// Logged string at syslog level `level` (0-7, written as the ASCII digit, as PX4 does) and
/// `timestamp_us`.
pub fn logging(level: u8, timestamp_us: u64, text: &str) -> Vec<u8> {
    let mut p = vec![b'0' + level.min(7)];
    p.extend_from_slice(&timestamp_us.to_le_bytes());
    p.extend_from_slice(text.as_bytes());
    msg(MsgType::Logging, &p)
}

/// Dropout of `duration_ms`.
pub fn dropout(duration_ms: u16) -> Vec<u8> {
    msg(MsgType::Dropout, &duration_ms.to_le_bytes())
}
