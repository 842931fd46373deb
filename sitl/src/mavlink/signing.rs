//! MAVLink 2 message signing of one vehicle's links (mavlink.io "Message Signing", PX4
//! `MavlinkSignControl`): the secret key, the accept / drop verdict on every inbound frame, the
//! signature on every outbound frame, SETUP_SIGNING, and the drop counters. The SHA-256 and the
//! per-stream replay rule are the `mavlink` crate's ([`SigningData`]); the key and last timestamp
//! are kept on disk by [`store`]. Contract and decisions: `docs/security-signing.md`.
//!
//! Without a key every frame is accepted (signed or not, signature unchecked), as PX4 does with
//! signing off. With a key: outgoing frames are signed; an inbound frame passes only if its
//! signature is valid and its timestamp is newer than the last one of its (link id, system id,
//! component id) stream, or if it is unsigned and its message is on [`ACCEPTED_UNSIGNED`].
//! May use the `mavlink` crate and [`crate::mavlink::wire`].

pub mod store;

use crate::mavlink::wire::InMsg;
use ::mavlink::consts::v2::IFLAG_SIGNED;
use ::mavlink::dialects::common::{MavMessage, SETUP_SIGNING_DATA};
use ::mavlink::{
    MAVLinkMessageRaw, MAVLinkV2MessageRaw, MavHeader, Message, SigningConfig, SigningData,
};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use store::{KeyStore, Record};

/// Length of a signing key, bytes.
pub const KEY_LEN: usize = 32;

/// Messages accepted unsigned while a key is active: PX4's list (`mavlink_sign_control.cpp`):
/// RADIO_STATUS (109, injected by radios that cannot sign), ADSB_VEHICLE (246) and COLLISION
/// (247) (traffic from receivers that cannot sign).
pub const ACCEPTED_UNSIGNED: [u32; 3] = [109, 246, 247];

/// Link id the vehicle puts in its signatures (one link id for all endpoints, as one PX4 instance).
pub const OUR_LINK_ID: u8 = 0;

/// How often the last timestamp is written to the data dir at most (and at exit).
pub const PERSIST_EVERY: Duration = Duration::from_secs(10);

/// Drop and accept counters of the signing check (all endpoints of one vehicle).
#[derive(Debug, Default)]
pub struct SigningStats {
    /// Unsigned frames (MAVLink 1 or 2) dropped because a key is active.
    pub unsigned_dropped: AtomicU64,
    /// Signed frames dropped because the signature does not match the key.
    pub bad_signature: AtomicU64,
    /// Signed frames with a valid signature dropped as replayed (timestamp not newer than the
    /// stream's last, or a new stream more than 60 s behind the local timestamp).
    pub replayed: AtomicU64,
    /// Unsigned frames let through by [`ACCEPTED_UNSIGNED`].
    pub unsigned_accepted: AtomicU64,
    /// Keys installed by SETUP_SIGNING.
    pub keys_installed: AtomicU64,
}

impl SigningStats {
    /// (unsigned_dropped, bad_signature, replayed, unsigned_accepted, keys_installed).
    pub fn snapshot(&self) -> [u64; 5] {
        [
            self.unsigned_dropped.load(Ordering::Relaxed),
            self.bad_signature.load(Ordering::Relaxed),
            self.replayed.load(Ordering::Relaxed),
            self.unsigned_accepted.load(Ordering::Relaxed),
            self.keys_installed.load(Ordering::Relaxed),
        ]
    }
}

struct Active {
    key: [u8; KEY_LEN],
    data: SigningData,
}

struct Inner {
    active: Option<Active>,
    store: Option<KeyStore>,
    /// Highest timestamp sent or accepted, 10 us since 2015-01-01.
    last_timestamp: u64,
    last_persist: Instant,
}

/// The signing state of one vehicle's links, shared by its receive and send tasks.
pub struct LinkSigning {
    inner: Mutex<Inner>,
    /// Counters.
    pub stats: SigningStats,
}

fn signing_data(key: [u8; KEY_LEN], timestamp: u64) -> SigningData {
    let data = SigningData::from_config(SigningConfig::new(key, OUR_LINK_ID, true, false));
    seed_timestamp(&data, &key, timestamp);
    data
}

/// Raise the crate's local timestamp to `timestamp` (it starts at the wall clock and offers no
/// setter): verify one frame we sign ourselves on a stream nobody uses (link 255, system 0,
/// component 0). The spec: the start timestamp is the larger of the clock and the stored one.
fn seed_timestamp(data: &SigningData, key: &[u8; KEY_LEN], timestamp: u64) {
    if timestamp == 0 {
        return;
    }
    let mut raw = MAVLinkV2MessageRaw::new();
    let header = MavHeader {
        system_id: 0,
        component_id: 0,
        sequence: 0,
    };
    let hb = MavMessage::HEARTBEAT(Default::default());
    raw.serialize_message_for_signing(header, &hb);
    *raw.signature_link_id_mut() = 255;
    let ts = timestamp.to_le_bytes();
    raw.signature_timestamp_bytes_mut()
        .copy_from_slice(&ts[..6]);
    let mut sig = [0u8; 6];
    raw.calculate_signature(key, &mut sig);
    raw.signature_value_mut().copy_from_slice(&sig);
    let _ = data.verify_signature(&raw);
}

impl LinkSigning {
    /// No key, no data dir: every frame accepted, nothing signed.
    pub fn disabled() -> Self {
        Self::new(None, None)
    }

    /// The signing state at start: `cli_key` (from `--signing-key`) if given, else the key stored
    /// in `data_dir` (if any); the start timestamp is the stored one (the crate keeps the larger
    /// of it and the clock). A corrupt stored record is reported and renamed aside, never used.
    pub fn new(cli_key: Option<[u8; KEY_LEN]>, data_dir: Option<PathBuf>) -> Self {
        let store = data_dir.map(KeyStore::new);
        let stored = store.as_ref().and_then(KeyStore::load);
        let timestamp = stored.map_or(0, |r| r.timestamp);
        let key = cli_key.or_else(|| stored.and_then(|r| (!r.is_blank()).then_some(r.key)));
        // The stored timestamp was used already: start one past it.
        let start = if timestamp == 0 {
            0
        } else {
            timestamp.saturating_add(1)
        };
        let active = key.map(|key| Active {
            key,
            data: signing_data(key, start),
        });
        Self {
            inner: Mutex::new(Inner {
                active,
                store,
                last_timestamp: timestamp,
                last_persist: Instant::now(),
            }),
            stats: SigningStats::default(),
        }
    }

    /// Whether a key is active.
    pub fn is_active(&self) -> bool {
        self.inner.lock().is_ok_and(|g| g.active.is_some())
    }

    /// The verdict on one inbound frame: true = pass it on. Counts every drop.
    pub fn accept(&self, raw: &MAVLinkMessageRaw) -> bool {
        let Ok(mut g) = self.inner.lock() else {
            return false;
        };
        let Some(active) = &g.active else {
            return true;
        };
        let signed = match raw {
            MAVLinkMessageRaw::V1(_) => None,
            MAVLinkMessageRaw::V2(m) => {
                (m.incompatibility_flags() & IFLAG_SIGNED != 0).then_some(m)
            }
        };
        let Some(m) = signed else {
            let counter = if ACCEPTED_UNSIGNED.contains(&raw.message_id()) {
                &self.stats.unsigned_accepted
            } else {
                &self.stats.unsigned_dropped
            };
            counter.fetch_add(1, Ordering::Relaxed);
            return ACCEPTED_UNSIGNED.contains(&raw.message_id());
        };
        if active.data.verify_signature(m) {
            let ts = m.signature_timestamp();
            g.last_timestamp = g.last_timestamp.max(ts);
            g.persist_if_due();
            return true;
        }
        // Tell a replay (valid signature, old timestamp) from a wrong key, for the counters.
        let mut sig = [0u8; 6];
        m.calculate_signature(&active.key, &mut sig);
        let counter = if sig == m.signature_value() {
            &self.stats.replayed
        } else {
            &self.stats.bad_signature
        };
        counter.fetch_add(1, Ordering::Relaxed);
        false
    }

    /// Sign one encoded MAVLink 2 frame (`frame` as built by the transport) if a key is active;
    /// anything else (no key, not a MAVLink 2 frame) is returned unchanged.
    pub fn sign(&self, frame: Vec<u8>) -> Vec<u8> {
        let Ok(mut g) = self.inner.lock() else {
            return frame;
        };
        let Some(active) = &g.active else {
            return frame;
        };
        let Some(signed) = sign_frame(&active.data, &frame) else {
            return frame;
        };
        let ts = signed.1;
        g.last_timestamp = g.last_timestamp.max(ts);
        g.persist_if_due();
        signed.0
    }

    /// SETUP_SIGNING: install its key and initial timestamp (a blank key, all zeros with
    /// timestamp 0, turns signing off), and store them in the data dir. Only frames that passed
    /// [`LinkSigning::accept`] get here, so with a key active only a correctly signed
    /// SETUP_SIGNING can change it; without one, the first SETUP_SIGNING sets it (PX4's rule).
    /// Returns whether `msg` was a SETUP_SIGNING for `system_id` (or broadcast).
    pub fn observe(&self, msg: &InMsg, system_id: u8) -> bool {
        let InMsg::Msg(MavMessage::SETUP_SIGNING(s)) = msg else {
            return false;
        };
        if s.target_system != system_id && s.target_system != 0 {
            return false;
        }
        self.install(s);
        true
    }

    fn install(&self, s: &SETUP_SIGNING_DATA) {
        let Ok(mut g) = self.inner.lock() else {
            return;
        };
        let record = Record {
            key: s.secret_key,
            timestamp: s.initial_timestamp,
        };
        if record.is_blank() && g.active.is_none() {
            // Nothing to turn off; and a stranger's flood of these must not cost a disk write each.
            return;
        }
        g.active = (!record.is_blank()).then(|| Active {
            key: s.secret_key,
            data: signing_data(s.secret_key, s.initial_timestamp),
        });
        g.last_timestamp = g.last_timestamp.max(s.initial_timestamp);
        if let Some(store) = &g.store {
            if let Err(e) = store.save(&record) {
                eprintln!("octolink: error: storing the signing key: {e}");
            }
        }
        g.last_persist = Instant::now();
        self.stats.keys_installed.fetch_add(1, Ordering::Relaxed);
        tracing::info!(
            "SETUP_SIGNING: signing {}",
            if g.active.is_some() { "on" } else { "off" }
        );
    }

    /// Write the active key and the last timestamp to the data dir now (at exit).
    pub fn persist(&self) {
        if let Ok(mut g) = self.inner.lock() {
            g.persist();
        }
    }
}

impl Inner {
    fn persist_if_due(&mut self) {
        if self.last_persist.elapsed() >= PERSIST_EVERY {
            self.persist();
        }
    }

    fn persist(&mut self) {
        self.last_persist = Instant::now();
        let (Some(active), Some(store)) = (&self.active, &self.store) else {
            return;
        };
        let record = Record {
            key: active.key,
            timestamp: self.last_timestamp,
        };
        if let Err(e) = store.save(&record) {
            eprintln!("octolink: error: storing the signing timestamp: {e}");
        }
    }
}

/// Sign the MAVLink 2 frame `frame` with `data`: set the signed flag, recompute the CRC, append
/// link id, timestamp and signature. Returns the signed frame and its timestamp, or `None` if
/// `frame` is not a whole MAVLink 2 frame of a known message.
pub fn sign_frame(data: &SigningData, frame: &[u8]) -> Option<(Vec<u8>, u64)> {
    const HEADER: usize = 10; // STX + 9 header bytes
    let (&stx, _) = frame.split_first()?;
    let (&len, &incompat) = (frame.get(1)?, frame.get(2)?);
    let len = usize::from(len);
    if stx != ::mavlink::MAV_STX_V2 || incompat != 0 || frame.len() != HEADER + len + 2 {
        return None;
    }
    let id = u32::from_le_bytes([*frame.get(7)?, *frame.get(8)?, *frame.get(9)?, 0]);
    let extra = MavMessage::extra_crc(id);
    let mut buf = [0u8; ::mavlink::consts::MAX_FRAME_SIZE];
    buf.get_mut(..frame.len())?.copy_from_slice(frame);
    *buf.get_mut(2)? = IFLAG_SIGNED;
    let crc = ::mavlink::calculate_crc(buf.get(1..HEADER + len)?, extra);
    buf.get_mut(HEADER + len..HEADER + len + 2)?
        .copy_from_slice(&crc.to_le_bytes());
    let mut raw = MAVLinkV2MessageRaw::from_bytes_unparsed(buf);
    data.sign_message(&mut raw);
    Some((raw.raw_bytes().to_vec(), raw.signature_timestamp()))
}

#[cfg(test)]
mod tests;
