//! A file written on a thread of its own: the caller queues byte chunks in a bounded channel and
//! never waits on the disk ([`FileWriter::write`] drops and counts a chunk when the queue is full);
//! the thread writes them through a `BufWriter`, flushes when idle (at most
//! [`FLUSH_EVERY`] between flushes), and fsyncs on close. Used by the tlog and the ULog writers.
//! May use the standard library and [`super::atomic`].

use super::atomic::create_dir;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Chunks the queue holds at most (a chunk is one record: a frame, a ULog message).
pub const QUEUE_CHUNKS: usize = 16_384;
/// Longest time written bytes wait in the buffer before a flush.
pub const FLUSH_EVERY: Duration = Duration::from_millis(200);
/// Size of the write buffer, bytes.
const BUFFER_BYTES: usize = 64 * 1024;

/// Files to keep in a directory when a new one is opened.
#[derive(Clone, Debug)]
pub struct Prune {
    /// The directory.
    pub dir: PathBuf,
    /// File name ending of the files counted (e.g. ".tlog").
    pub suffix: &'static str,
    /// How many of them to keep, the newest by name (the new file included).
    pub keep: usize,
}

enum Cmd {
    Open(PathBuf, Option<Prune>),
    Data(Vec<u8>),
    Close,
    Sync(SyncSender<()>),
}

/// Counters of one writer.
#[derive(Debug, Default)]
pub struct WriterStats {
    /// Bytes written to files.
    pub bytes: AtomicU64,
    /// Chunks dropped because the queue was full.
    pub dropped: AtomicU64,
    /// Files that could not be opened or written.
    pub errors: AtomicU64,
}

/// The caller's side of a background file writer.
pub struct FileWriter {
    tx: Option<SyncSender<Cmd>>,
    thread: Option<std::thread::JoinHandle<()>>,
    /// Counters.
    pub stats: Arc<WriterStats>,
}

impl FileWriter {
    /// Start the thread (`name` for the thread name).
    pub fn spawn(name: &str) -> std::io::Result<Self> {
        let (tx, rx) = sync_channel(QUEUE_CHUNKS);
        let stats = Arc::new(WriterStats::default());
        let s = stats.clone();
        let thread = std::thread::Builder::new()
            .name(name.to_string())
            .spawn(move || run(&rx, &s))?;
        Ok(Self {
            tx: Some(tx),
            thread: Some(thread),
            stats,
        })
    }

    /// Close the current file (if any) and open `path` (created mode 0600, directory 0700);
    /// `prune` removes the oldest files beyond a count. Waits for room in the queue.
    pub fn open(&self, path: PathBuf, prune: Option<Prune>) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(Cmd::Open(path, prune));
        }
    }

    /// Queue `chunk`; dropped (and counted) when the queue is full. Never blocks.
    pub fn write(&self, chunk: Vec<u8>) {
        let Some(tx) = &self.tx else { return };
        if let Err(TrySendError::Full(_)) = tx.try_send(Cmd::Data(chunk)) {
            self.stats.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Queue `chunk`, waiting for room (headers that must not be lost).
    pub fn write_blocking(&self, chunk: Vec<u8>) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(Cmd::Data(chunk));
        }
    }

    /// Flush and fsync what was queued before, waiting at most `timeout` for it.
    pub fn sync(&self, timeout: Duration) {
        let Some(tx) = &self.tx else { return };
        let (done_tx, done_rx) = sync_channel(1);
        if tx.send(Cmd::Sync(done_tx)).is_ok() {
            let _ = done_rx.recv_timeout(timeout);
        }
    }

    /// Close the current file (flush, fsync).
    pub fn close(&self) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(Cmd::Close);
        }
    }
}

impl Drop for FileWriter {
    /// Close the file and wait for the thread: everything queued is on disk afterwards.
    fn drop(&mut self) {
        self.close();
        self.tx = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Remove the oldest files of `p.dir` ending in `p.suffix` beyond `p.keep` (by name).
pub fn prune_now(p: &Prune) {
    let Ok(entries) = fs::read_dir(&p.dir) else {
        return;
    };
    let mut names: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|x| {
            x.file_name()
                .is_some_and(|n| n.to_string_lossy().ends_with(p.suffix))
        })
        .collect();
    names.sort();
    let excess = names.len().saturating_sub(p.keep);
    for old in names.iter().take(excess) {
        let _ = fs::remove_file(old);
    }
}

fn close(file: &mut Option<BufWriter<File>>, stats: &WriterStats) {
    if let Some(mut f) = file.take() {
        let ok = f.flush().is_ok() && f.get_ref().sync_all().is_ok();
        if !ok {
            stats.errors.fetch_add(1, Ordering::Relaxed);
        }
    }
}

fn run(rx: &Receiver<Cmd>, stats: &WriterStats) {
    let mut file: Option<BufWriter<File>> = None;
    let mut flushed = Instant::now();
    loop {
        let cmd = match rx.recv_timeout(FLUSH_EVERY) {
            Ok(c) => c,
            Err(RecvTimeoutError::Timeout) => {
                if let Some(f) = file.as_mut() {
                    let _ = f.flush();
                }
                continue;
            }
            Err(RecvTimeoutError::Disconnected) => break,
        };
        match cmd {
            Cmd::Open(path, pr) => {
                close(&mut file, stats);
                if let Some(dir) = path.parent() {
                    let _ = create_dir(dir, 0o700);
                }
                if let Some(p) = &pr {
                    // Room for the new file among `keep`.
                    prune_now(&Prune {
                        keep: p.keep.saturating_sub(1),
                        ..p.clone()
                    });
                }
                match fs::OpenOptions::new()
                    .write(true)
                    .create(true)
                    .truncate(true)
                    .mode(0o600)
                    .open(&path)
                {
                    Ok(f) => file = Some(BufWriter::with_capacity(BUFFER_BYTES, f)),
                    Err(e) => {
                        stats.errors.fetch_add(1, Ordering::Relaxed);
                        eprintln!("octolink: warning: cannot open {}: {e}", path.display());
                    }
                }
            }
            Cmd::Data(d) => {
                if let Some(f) = file.as_mut() {
                    if f.write_all(&d).is_ok() {
                        stats.bytes.fetch_add(d.len() as u64, Ordering::Relaxed);
                    } else {
                        stats.errors.fetch_add(1, Ordering::Relaxed);
                    }
                    // A busy queue never times out: flush on time as well.
                    if flushed.elapsed() >= FLUSH_EVERY {
                        let _ = f.flush();
                        flushed = Instant::now();
                    }
                }
            }
            Cmd::Close => close(&mut file, stats),
            Cmd::Sync(done) => {
                if let Some(f) = file.as_mut() {
                    let _ = f.flush();
                    let _ = f.get_ref().sync_all();
                }
                let _ = done.send(());
            }
        }
    }
    close(&mut file, stats);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_in_order_and_prunes() {
        let dir = tempfile::tempdir().unwrap();
        {
            let w = FileWriter::spawn("t").unwrap();
            for k in 0..5 {
                w.open(
                    dir.path().join(format!("{k}.tlog")),
                    Some(Prune {
                        dir: dir.path().to_path_buf(),
                        suffix: ".tlog",
                        keep: 3,
                    }),
                );
                w.write_blocking(vec![k as u8; 3]);
                w.write(vec![9]);
            }
        }
        let mut names: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        assert_eq!(names, ["2.tlog", "3.tlog", "4.tlog"]);
        assert_eq!(fs::read(dir.path().join("4.tlog")).unwrap(), [4, 4, 4, 9]);
    }
}
