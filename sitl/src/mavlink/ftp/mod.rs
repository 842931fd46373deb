//! MAVLink FTP server (FILE_TRANSFER_PROTOCOL, the mavlink.io FTP spec, as PX4's `MavlinkFTP`):
//! list, read, burst read, write, create / remove directory, remove file, truncate, rename,
//! CRC32, rooted at the vehicle's data directory.
//!
//! - [`codec`]: the payload header, opcodes and NAK codes;
//! - [`jail`]: client paths -> paths under the root (`..`, symlinks out refused);
//! - [`ops`]: the operations on disk, each bounded; the chunked CRC32.
//!
//! Sessions as PX4: one open file per link (endpoint), session id 0; opening a second one is
//! NoSessionsAvailable. A request whose sequence number is one below the last reply's is a
//! retransmission and gets that reply again (PX4 keeps small replies only). A burst streams the
//! file a few packets per tick ([`BURST_PACKETS_PER_TICK`], within the link's room) up to
//! [`BURST_MAX_BYTES`] per burst; the CRC32 of a file is read [`ops::CRC_BYTES_PER_TICK`] per
//! tick, so no request blocks the loop. Writes are limited by a quota on the whole data directory
//! ([`QUOTA_BYTES`] by default). Decisions: `docs/ftp.md`. May use the wire types and `mavlink`.

pub mod codec;
pub mod jail;
pub mod ops;

use crate::mavlink::wire::{Dest, Inbound, Outbound};
use ::mavlink::dialects::common::{MavMessage, FILE_TRANSFER_PROTOCOL_DATA};
use codec::{op, Nak, Payload, MAX_DATA_LEN};
use jail::Jail;
use ops::{CrcJob, Session};
use std::collections::BTreeMap;
use std::path::Path;

/// Disk quota of the data directory for FTP writes, bytes (64 MiB).
pub const QUOTA_BYTES: u64 = 64 * 1024 * 1024;
/// Burst packets sent per tick per link at most.
pub const BURST_PACKETS_PER_TICK: usize = 8;
/// Bytes after which a burst ends with `burst_complete` (PX4's empirical 35 000 bytes); the
/// client asks for the next one.
pub const BURST_MAX_BYTES: u64 = 35_000;
/// Most links (endpoints) the server keeps state for.
pub const MAX_LINKS: usize = 8;

/// Where a reply goes: the requester's peer and its ids.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct ReplyTo {
    dest: Dest,
    system: u8,
    component: u8,
}

#[derive(Debug)]
struct Burst {
    offset: u64,
    seq: u16,
    sent: u64,
    to: ReplyTo,
}

/// FTP state of one link.
#[derive(Debug, Default)]
struct Link {
    session: Option<Session>,
    burst: Option<Burst>,
    crc: Option<(CrcJob, ReplyTo)>,
    last_reply: Option<Payload>,
}

/// Counters of the server.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FtpStats {
    /// Requests handled.
    pub requests: u64,
    /// NAKs sent.
    pub naks: u64,
    /// Replies resent for a retransmitted request.
    pub resent: u64,
}

/// The FTP server of one vehicle.
#[derive(Debug)]
pub struct FtpServer {
    jail: Option<Jail>,
    /// Quota of the whole data directory for writes, bytes.
    pub quota_bytes: u64,
    links: BTreeMap<usize, Link>,
    /// Counters.
    pub stats: FtpStats,
}

impl Default for FtpServer {
    fn default() -> Self {
        Self::disabled()
    }
}

impl FtpServer {
    /// No root: every request gets NAK Fail, and AUTOPILOT_VERSION does not claim FTP.
    pub fn disabled() -> Self {
        Self {
            jail: None,
            quota_bytes: QUOTA_BYTES,
            links: BTreeMap::new(),
            stats: FtpStats::default(),
        }
    }

    /// A server rooted at `root` (created if missing); disabled, with a warning, if it cannot be.
    pub fn rooted(root: &Path) -> Self {
        let mut s = Self::disabled();
        match Jail::new(root) {
            Ok(j) => s.jail = Some(j),
            Err(e) => tracing::warn!("FTP disabled: data dir {}: {e}", root.display()),
        }
        s
    }

    /// Whether the server has a root (the FTP capability bit is set only then).
    pub fn available(&self) -> bool {
        self.jail.is_some()
    }

    /// The canonical root, if any.
    pub fn root(&self) -> Option<&Path> {
        self.jail.as_ref().map(Jail::root)
    }

    /// Handle one FILE_TRANSFER_PROTOCOL from `inb`; replies go to `out`.
    pub fn handle(
        &mut self,
        inb: &Inbound,
        f: &FILE_TRANSFER_PROTOCOL_DATA,
        out: &mut Vec<Outbound>,
    ) {
        // PX4 answers requests for its system (the transport dropped others) and component or 0.
        if f.target_component != 0
            && f.target_component != crate::mavlink::wire::AUTOPILOT_COMPONENT_ID
        {
            return;
        }
        let to = ReplyTo {
            dest: inb.reply_dest(),
            system: inb.sender_system(),
            component: inb.header.component_id,
        };
        let req = Payload::decode(&f.payload);
        self.stats.requests += 1;
        if !self.links.contains_key(&inb.endpoint) && self.links.len() >= MAX_LINKS {
            return;
        }
        let link = self.links.entry(inb.endpoint).or_default();
        if usize::from(req.size) > MAX_DATA_LEN {
            link.last_reply = None;
            self.stats.naks += 1;
            send(out, to, &req.nak(Nak::InvalidDataSize));
            return;
        }
        if let Some(last) = &link.last_reply {
            if req.seq.wrapping_add(1) == last.seq && req.opcode == last.req_opcode {
                self.stats.resent += 1;
                send(out, to, last);
                return;
            }
        }
        link.last_reply = None;
        let result = match &self.jail {
            Some(jail) => dispatch(jail, self.quota_bytes, link, &req, to),
            None => Err(Nak::Fail),
        };
        let reply = match result {
            Ok(Some(r)) => r,
            Ok(None) => return,
            Err(n) => {
                self.stats.naks += 1;
                req.nak(n)
            }
        };
        if usize::from(reply.size) <= 4 {
            link.last_reply = Some(reply.clone());
        }
        send(out, to, &reply);
    }

    /// One tick: advance CRC jobs and send burst packets, at most `room` messages in all
    /// (decremented by what was queued).
    pub fn tick(&mut self, room: &mut usize, out: &mut Vec<Outbound>) {
        for link in self.links.values_mut() {
            if *room == 0 {
                return;
            }
            if let Some((job, to)) = &mut link.crc {
                if let Some(result) = job.step() {
                    let to = *to;
                    let reply = result.unwrap_or_else(|n| job.req.nak(n));
                    link.last_reply = Some(reply.clone());
                    link.crc = None;
                    send(out, to, &reply);
                    *room -= 1;
                }
            }
            let mut n = 0;
            while n < BURST_PACKETS_PER_TICK && *room > 0 {
                let (Some(b), Some(s)) = (link.burst.as_mut(), link.session.as_mut()) else {
                    link.burst = None;
                    break;
                };
                let (packet, done) = burst_packet(s, b);
                send(out, b.to, &packet);
                *room -= 1;
                n += 1;
                if done {
                    link.burst = None;
                }
            }
        }
    }
}

/// The next packet of burst `b` on session `s`, and whether the burst is over.
fn burst_packet(s: &mut Session, b: &mut Burst) -> (Payload, bool) {
    let mut p = Payload::decode(&[0; codec::PAYLOAD_LEN]);
    p.seq = b.seq;
    p.req_opcode = op::BURST_READ_FILE;
    p.opcode = op::ACK;
    p.offset = u32::try_from(b.offset).unwrap_or(u32::MAX);
    b.seq = b.seq.wrapping_add(1);
    match ops::read_at(s, b.offset, MAX_DATA_LEN, &mut p) {
        Ok(()) => {
            let n = u64::from(p.size);
            b.offset += n;
            b.sent += n;
            let done = b.offset >= s.size || b.sent >= BURST_MAX_BYTES;
            p.burst_complete = u8::from(done);
            (p, done)
        }
        Err(nak) => {
            let mut e = p.clone();
            e.opcode = op::NAK;
            let (bytes, len) = nak.data();
            e.set_data(bytes.get(..usize::from(len)).unwrap_or(&[]));
            e.burst_complete = 1;
            (e, true)
        }
    }
}

/// The reply to `req` (`None`: it comes later, from [`FtpServer::tick`]).
fn dispatch(
    jail: &Jail,
    quota_bytes: u64,
    link: &mut Link,
    req: &Payload,
    to: ReplyTo,
) -> Result<Option<Payload>, Nak> {
    let session_ok = |link: &Link| req.session == 0 && link.session.is_some();
    let reply = match req.opcode {
        op::NONE => req.ack(),
        op::TERMINATE_SESSION => {
            if !session_ok(link) {
                return Err(Nak::InvalidSession);
            }
            link.session = None;
            link.burst = None;
            req.ack()
        }
        op::RESET_SESSIONS => {
            link.session = None;
            link.burst = None;
            link.crc = None;
            req.ack()
        }
        op::LIST_DIRECTORY => ops::list(jail, req)?,
        op::OPEN_FILE_RO | op::CREATE_FILE | op::OPEN_FILE_WO => {
            if link.session.is_some() {
                return Err(Nak::NoSessionsAvailable);
            }
            let (s, r) = match req.opcode {
                op::OPEN_FILE_RO => ops::open_read(jail, req)?,
                op => ops::open_write(jail, req, op == op::CREATE_FILE, quota_bytes)?,
            };
            link.session = Some(s);
            r
        }
        op::READ_FILE => {
            let s = link.session.as_mut().filter(|_| req.session == 0);
            let s = s.ok_or(Nak::InvalidSession)?;
            let mut r = req.ack();
            let want = if req.size == 0 {
                MAX_DATA_LEN
            } else {
                usize::from(req.size)
            };
            ops::read_at(s, u64::from(req.offset), want, &mut r)?;
            r
        }
        op::BURST_READ_FILE => {
            let s = link.session.as_ref().filter(|_| req.session == 0);
            let s = s.ok_or(Nak::InvalidSession)?;
            if s.write {
                return Err(Nak::FailErrno(codec::errno::EBADF));
            }
            link.burst = Some(Burst {
                offset: u64::from(req.offset),
                seq: req.seq.wrapping_add(1),
                sent: 0,
                to,
            });
            return Ok(None);
        }
        op::WRITE_FILE => {
            let s = link.session.as_mut().filter(|_| req.session == 0);
            ops::write(s.ok_or(Nak::InvalidSession)?, req)?
        }
        op::REMOVE_FILE => ops::remove_file(jail, req)?,
        op::CREATE_DIRECTORY => ops::create_dir(jail, req, quota_bytes)?,
        op::REMOVE_DIRECTORY => ops::remove_dir(jail, req)?,
        op::TRUNCATE_FILE => ops::truncate(jail, req, quota_bytes)?,
        op::RENAME => ops::rename(jail, req, quota_bytes)?,
        op::CALC_FILE_CRC32 => {
            link.crc = Some((CrcJob::start(jail, req)?, to));
            return Ok(None);
        }
        _ => return Err(Nak::UnknownCommand),
    };
    Ok(Some(reply))
}

fn send(out: &mut Vec<Outbound>, to: ReplyTo, p: &Payload) {
    let msg = MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: to.system,
        target_component: to.component,
        payload: p.encode(),
    });
    out.push(Outbound::msg(to.dest, msg));
}

#[cfg(test)]
mod tests;
