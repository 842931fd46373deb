//! The FILE_TRANSFER_PROTOCOL payload as the MAVLink FTP spec (mavlink.io, services/ftp) and PX4
//! lay it out: a 12-byte header then up to 239 data bytes, little endian. Opcodes, NAK error
//! codes, and the decode / encode of one payload. Pure values, no I/O; never panics on any bytes.

/// Bytes of the FILE_TRANSFER_PROTOCOL `payload` field.
pub const PAYLOAD_LEN: usize = 251;
/// Bytes of the header before the data.
pub const HEADER_LEN: usize = 12;
/// Most data bytes one payload carries (`kMaxDataLength` in PX4).
pub const MAX_DATA_LEN: usize = PAYLOAD_LEN - HEADER_LEN;

/// Request and response opcodes (spec table "OpCodes").
#[allow(missing_docs)]
pub mod op {
    pub const NONE: u8 = 0;
    pub const TERMINATE_SESSION: u8 = 1;
    pub const RESET_SESSIONS: u8 = 2;
    pub const LIST_DIRECTORY: u8 = 3;
    pub const OPEN_FILE_RO: u8 = 4;
    pub const READ_FILE: u8 = 5;
    pub const CREATE_FILE: u8 = 6;
    pub const WRITE_FILE: u8 = 7;
    pub const REMOVE_FILE: u8 = 8;
    pub const CREATE_DIRECTORY: u8 = 9;
    pub const REMOVE_DIRECTORY: u8 = 10;
    pub const OPEN_FILE_WO: u8 = 11;
    pub const TRUNCATE_FILE: u8 = 12;
    pub const RENAME: u8 = 13;
    pub const CALC_FILE_CRC32: u8 = 14;
    pub const BURST_READ_FILE: u8 = 15;
    /// Response: success.
    pub const ACK: u8 = 128;
    /// Response: failure (data\[0\] is an [`super::Nak`] code).
    pub const NAK: u8 = 129;
}

/// A NAK: the spec's error code, with the POSIX errno for [`Nak::FailErrno`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Nak {
    /// 1: unknown failure.
    Fail,
    /// 2: a file-system call failed; the errno travels in data\[1\].
    FailErrno(u8),
    /// 3: the size field is larger than [`MAX_DATA_LEN`] (or the data is not what the opcode needs).
    InvalidDataSize,
    /// 4: no session with that id is open.
    InvalidSession,
    /// 5: every session is in use.
    NoSessionsAvailable,
    /// 6: offset past the end of the file or directory listing.
    Eof,
    /// 7: unknown opcode.
    UnknownCommand,
    /// 8: the file or directory exists already.
    FileExists,
    /// 9: the file or directory is protected.
    FileProtected,
    /// 10: no such file or directory.
    FileNotFound,
}

/// POSIX errno values the server reports in [`Nak::FailErrno`] (Linux numbering, as PX4 SITL).
pub mod errno {
    /// Bad file descriptor: the session is open for the other direction.
    pub const EBADF: u8 = 9;
    /// Permission denied: the path leaves the root (`..`, a symlink out) or names the root.
    pub const EACCES: u8 = 13;
    /// Not a directory.
    pub const ENOTDIR: u8 = 20;
    /// Is a directory.
    pub const EISDIR: u8 = 21;
    /// Invalid argument: a path that is not UTF-8, a rename without a second path.
    pub const EINVAL: u8 = 22;
    /// File too large: an offset past 4 GiB.
    pub const EFBIG: u8 = 27;
    /// No space left: the write would pass the disk quota.
    pub const ENOSPC: u8 = 28;
    /// I/O error (an error without an errno).
    pub const EIO: u8 = 5;
}

impl Nak {
    /// The NAK for an I/O error: its errno, mapped as PX4 maps them (EEXIST -> FileExists,
    /// ENOENT -> FileNotFound).
    pub fn from_io(e: &std::io::Error) -> Self {
        match e.kind() {
            std::io::ErrorKind::NotFound => Nak::FileNotFound,
            std::io::ErrorKind::AlreadyExists => Nak::FileExists,
            _ => Nak::FailErrno(
                e.raw_os_error()
                    .and_then(|n| u8::try_from(n).ok())
                    .unwrap_or(errno::EIO),
            ),
        }
    }

    /// The data bytes of this NAK (code, then errno for FailErrno).
    pub fn data(self) -> ([u8; 2], u8) {
        let code = match self {
            Nak::Fail => 1,
            Nak::FailErrno(e) => return ([2, e], 2),
            Nak::InvalidDataSize => 3,
            Nak::InvalidSession => 4,
            Nak::NoSessionsAvailable => 5,
            Nak::Eof => 6,
            Nak::UnknownCommand => 7,
            Nak::FileExists => 8,
            Nak::FileProtected => 9,
            Nak::FileNotFound => 10,
        };
        ([code, 0], 1)
    }
}

/// One decoded payload. `data` always holds [`MAX_DATA_LEN`] bytes; `size` says how many count.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Payload {
    /// Sequence number (the reply carries the request's + 1).
    pub seq: u16,
    /// Session id.
    pub session: u8,
    /// Opcode ([`op`]).
    pub opcode: u8,
    /// Bytes of `data` in use, 0..=255 as received (more than [`MAX_DATA_LEN`] is an error).
    pub size: u8,
    /// In a response: the opcode it answers.
    pub req_opcode: u8,
    /// In a burst response: 1 on the last message of the burst.
    pub burst_complete: u8,
    /// File offset or directory entry index.
    pub offset: u32,
    /// Data bytes.
    pub data: [u8; MAX_DATA_LEN],
}

impl Payload {
    /// Decode the 251 payload bytes (never fails: every byte pattern is a payload).
    pub fn decode(raw: &[u8; PAYLOAD_LEN]) -> Self {
        let (head, rest) = raw.split_at(HEADER_LEN);
        let mut h = [0u8; HEADER_LEN];
        h.copy_from_slice(head);
        let mut data = [0u8; MAX_DATA_LEN];
        data.copy_from_slice(rest);
        let [s0, s1, session, opcode, size, req_opcode, burst_complete, _pad, o0, o1, o2, o3] = h;
        Self {
            seq: u16::from_le_bytes([s0, s1]),
            session,
            opcode,
            size,
            req_opcode,
            burst_complete,
            offset: u32::from_le_bytes([o0, o1, o2, o3]),
            data,
        }
    }

    /// The 251 payload bytes.
    pub fn encode(&self) -> [u8; PAYLOAD_LEN] {
        let mut raw = [0u8; PAYLOAD_LEN];
        let [s0, s1] = self.seq.to_le_bytes();
        let [o0, o1, o2, o3] = self.offset.to_le_bytes();
        let head = [
            s0,
            s1,
            self.session,
            self.opcode,
            self.size,
            self.req_opcode,
            self.burst_complete,
            0,
            o0,
            o1,
            o2,
            o3,
        ];
        let (h, d) = raw.split_at_mut(HEADER_LEN);
        h.copy_from_slice(&head);
        d.copy_from_slice(&self.data);
        raw
    }

    /// The data bytes in use (`size` clamped to [`MAX_DATA_LEN`]).
    pub fn bytes(&self) -> &[u8] {
        let n = usize::from(self.size).min(MAX_DATA_LEN);
        self.data.get(..n).unwrap_or(&[])
    }

    /// The reply to this request: seq + 1, same session and offset, `req_opcode` = its opcode,
    /// ACK with no data yet.
    pub fn ack(&self) -> Self {
        Self {
            seq: self.seq.wrapping_add(1),
            session: self.session,
            opcode: op::ACK,
            size: 0,
            req_opcode: self.opcode,
            burst_complete: 0,
            offset: self.offset,
            data: [0; MAX_DATA_LEN],
        }
    }

    /// The NAK reply to this request.
    pub fn nak(&self, nak: Nak) -> Self {
        let mut r = self.ack();
        r.opcode = op::NAK;
        let (bytes, n) = nak.data();
        r.set_data(bytes.get(..usize::from(n)).unwrap_or(&[]));
        r
    }

    /// Put `bytes` (at most [`MAX_DATA_LEN`]) in the data and set `size`.
    pub fn set_data(&mut self, bytes: &[u8]) {
        let n = bytes.len().min(MAX_DATA_LEN);
        self.data = [0; MAX_DATA_LEN];
        if let (Some(dst), Some(src)) = (self.data.get_mut(..n), bytes.get(..n)) {
            dst.copy_from_slice(src);
        }
        self.size = n as u8;
    }

    /// A 4-byte little-endian value as the data (file sizes, CRCs, byte counts).
    pub fn set_u32(&mut self, v: u32) {
        self.set_data(&v.to_le_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_round_trips_and_is_little_endian() {
        let mut raw = [0u8; PAYLOAD_LEN];
        raw[..12].copy_from_slice(&[0x34, 0x12, 0, 5, 3, 0, 0, 0, 0x78, 0x56, 0x34, 0x12]);
        raw[12..15].copy_from_slice(b"abc");
        let p = Payload::decode(&raw);
        assert_eq!(
            (p.seq, p.opcode, p.size, p.offset),
            (0x1234, 5, 3, 0x1234_5678)
        );
        assert_eq!(p.bytes(), b"abc");
        assert_eq!(p.encode(), raw);
    }

    #[test]
    fn nak_carries_code_and_errno() {
        let p = Payload::decode(&[0u8; PAYLOAD_LEN]);
        let n = p.nak(Nak::FailErrno(errno::EACCES));
        assert_eq!((n.opcode, n.size, n.seq), (op::NAK, 2, 1));
        assert_eq!(n.bytes(), &[2, 13]);
        let n = p.nak(Nak::InvalidSession);
        assert_eq!(n.bytes(), &[4]);
    }

    #[test]
    fn oversize_size_field_is_clamped_when_read() {
        let mut raw = [0u8; PAYLOAD_LEN];
        raw[4] = 255;
        assert_eq!(Payload::decode(&raw).bytes().len(), MAX_DATA_LEN);
    }
}
