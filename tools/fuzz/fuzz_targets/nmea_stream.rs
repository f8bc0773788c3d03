//! The live NMEA parser (`NmeaStream`), fed line by line as the daemon's reader thread does:
//! bytes split at `\n`, each line stamped with a rising receipt time; a line holding only the
//! byte 0x1d stands for a quiet gap (the reader closes the open epoch).
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::formats::gnss::GnssReadOptions;
use navd::formats::gnss::fix::check;
use navd::formats::gnss::nmea::stream::{NmeaStream, StreamEvent};

fuzz_target!(|data: &[u8]| {
    let mut s = NmeaStream::new(&GnssReadOptions::default());
    let mut rx = 1000.0;
    let mut pushed = 0u64;
    let drain = |s: &mut NmeaStream, pushed: u64| {
        while let Some(ev) = s.next_event() {
            match ev {
                StreamEvent::Fix(f) => {
                    assert!(
                        f.line >= 1 && f.line <= pushed,
                        "line {} of {pushed}",
                        f.line
                    );
                    assert!(f.receipt.first_s <= f.receipt.last_s, "{:?}", f.receipt);
                    let fix = f.to_fix(f.receipt.first_s, f.receipt.last_s);
                    // The daemon checks each fix and counts the bad ones; the check must not
                    // panic, and a checked fix is valid for the filter.
                    if check(&fix).is_ok() {
                        assert!(fix.is_valid());
                    }
                    if let Some(g) = f.gps {
                        assert!(g.sow.is_finite(), "{g:?}");
                    }
                }
                StreamEvent::Bad { line, .. } => assert!(line >= 1 && line <= pushed),
            }
        }
    };
    for line in data.split_inclusive(|&b| b == b'\n') {
        if line.strip_suffix(b"\n").unwrap_or(line) == [0x1d] {
            s.close_epoch();
        } else {
            s.push_line(line, rx);
            pushed += 1;
            assert_eq!(s.lines(), pushed);
        }
        rx += 0.01;
        drain(&mut s, pushed);
    }
    s.finish();
    drain(&mut s, pushed);
    assert!(!s.has_open_epoch());
});
