//! MAVLink FTP and log download fed any sequence of FILE_TRANSFER_PROTOCOL and LOG_* frames (any
//! opcode, size, offset, session, path), with ticks in between (bursts, CRC jobs, LOG_DATA
//! streams). The root is a fresh directory per input, with a 1 MiB quota; beside it a canary
//! directory that must stay empty, and the sandbox must hold nothing but the two: no input may
//! make the server touch a file outside its root.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

fn sandbox() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("octolink-fuzz-ftp-{}", std::process::id()));
        std::fs::create_dir_all(d.join("canary")).expect("sandbox");
        d
    })
}

fuzz_target!(|data: &[u8]| {
    let top = sandbox();
    let root = top.join("root");
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(root.join("log")).expect("root");
    std::fs::write(root.join("log/a.ulg"), [0x55u8; 1000]).expect("seed log");
    octolink_fuzz::Rig::with_data_dir(&root, 1 << 20).run(data, octolink_fuzz::FILE_IDS);
    let mut names: Vec<_> = std::fs::read_dir(top)
        .expect("sandbox")
        .map(|e| e.expect("entry").file_name())
        .collect();
    names.sort();
    assert_eq!(names, ["canary", "root"], "something was created beside the root");
    assert_eq!(std::fs::read_dir(top.join("canary")).expect("canary").count(), 0);
});
