//! What a running navd leaves open to others: the shared-memory segments and the iceoryx2
//! runtime files it creates are not writable by other users (iceoryx2 0.10 creates them for
//! their owner only), and it holds no network socket (only Unix sockets: iceoryx2's events).

mod daemon_common;

use std::collections::HashSet;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use daemon_common::{Navd, settings, unique_prefix};
use navd::ipc::SolutionClient;

/// Every file under `dir` (recursively), with its mode.
fn files(dir: &Path, out: &mut Vec<(PathBuf, u32)>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        let Ok(m) = std::fs::symlink_metadata(&p) else {
            continue;
        };
        out.push((p.clone(), m.permissions().mode()));
        if m.is_dir() {
            files(&p, out);
        }
    }
}

fn snapshot() -> Vec<(PathBuf, u32)> {
    let mut v = Vec::new();
    files(Path::new("/dev/shm"), &mut v);
    files(Path::new("/tmp/iceoryx2"), &mut v);
    v
}

/// Socket inodes listed in a /proc/net table: the tenth field of the IPv4/IPv6 tables
/// (`sl local rem st tx:rx tr:when retrnsmt uid timeout inode`), the seventh of `unix`.
fn inodes(table: &str) -> HashSet<u64> {
    let col = if table == "unix" { 6 } else { 9 };
    let Ok(text) = std::fs::read_to_string(format!("/proc/net/{table}")) else {
        return HashSet::new();
    };
    text.lines()
        .skip(1)
        .filter_map(|l| l.split_whitespace().nth(col)?.parse().ok())
        .collect()
}

/// The socket inodes process `pid` holds.
fn sockets_of(pid: u32) -> HashSet<u64> {
    let mut sockets = HashSet::new();
    for fd in std::fs::read_dir(format!("/proc/{pid}/fd"))
        .unwrap()
        .flatten()
    {
        if let Ok(target) = std::fs::read_link(fd.path()) {
            let t = target.to_string_lossy().into_owned();
            if let Some(n) = t.strip_prefix("socket:[").and_then(|r| r.strip_suffix(']')) {
                sockets.insert(n.parse::<u64>().unwrap());
            }
        }
    }
    sockets
}

#[test]
fn navds_segments_are_not_writable_by_others_and_it_holds_no_network_socket() {
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("security");
    let before: HashSet<PathBuf> = snapshot().into_iter().map(|(p, _)| p).collect();
    let mut navd = Navd::start(
        dir.path(),
        &format!("[ipc]\nprefix = \"{prefix}\"\n[daemon]\nimu_silence_periods = 20\n"),
        &[],
    );
    // Running and publishing (its services and segments exist).
    let mut sol = SolutionClient::new(&settings(&prefix)).unwrap();
    let start = Instant::now();
    while sol.next(Duration::from_millis(100)).unwrap().is_none() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "{}",
            navd.log_text()
        );
    }
    let uid = unsafe { libc::getuid() };
    let created: Vec<(PathBuf, u32)> = snapshot()
        .into_iter()
        .filter(|(p, _)| !before.contains(p))
        .collect();
    assert!(!created.is_empty(), "navd created no iceoryx2 file");
    for (p, mode) in &created {
        assert_eq!(
            mode & 0o002,
            0,
            "{} is world-writable ({mode:o})",
            p.display()
        );
        if let Ok(m) = std::fs::symlink_metadata(p)
            && !m.is_dir()
        {
            assert_eq!(
                mode & 0o007,
                0,
                "{} is open to others ({mode:o})",
                p.display()
            );
            assert_eq!(m.uid(), uid, "{} owned by {}", p.display(), m.uid());
        }
    }
    // Its open sockets: none in the IPv4/IPv6 TCP, UDP or raw tables. (The tables are read
    // right: this test's own TCP listener is found in them.)
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let mine = sockets_of(std::process::id());
    let tcp = inodes("tcp");
    assert!(
        mine.iter().any(|s| tcp.contains(s)),
        "the test's listener is not in /proc/net/tcp"
    );
    drop(listener);
    let sockets = sockets_of(navd.child.id());
    assert!(
        !sockets.is_empty(),
        "iceoryx2's event sockets should be there"
    );
    for table in ["tcp", "tcp6", "udp", "udp6", "raw", "raw6"] {
        let net = inodes(table);
        let open: Vec<_> = sockets.intersection(&net).collect();
        assert!(open.is_empty(), "navd holds {table} sockets {open:?}");
    }
    let unix = inodes("unix");
    for table in ["tcp", "tcp6", "udp", "udp6", "raw", "raw6"] {
        let net = inodes(table);
        let open: Vec<_> = sockets.intersection(&net).collect();
        assert!(open.is_empty(), "navd holds {table} sockets {open:?}");
    }
    let other: Vec<_> = sockets.iter().filter(|s| !unix.contains(s)).collect();
    assert!(other.is_empty(), "sockets {other:?} are not Unix sockets");
    navd.signal(libc::SIGTERM);
    assert!(navd.wait(Duration::from_secs(3)).unwrap().success());
}
