//! Navigation-solution files (`navd-eval --truth/--nav`): nav CSV (the truth.csv columns) and
//! KF-GINS nav text, with the format given and detected, strict and lenient. Values are
//! refused unless finite.
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::formats::{NavFormat, NavReader};

fuzz_target!(|data: &[u8]| {
    let lines = navd_fuzz::line_count(data);
    for (format, lenient) in [
        (None, false),
        (Some(NavFormat::Csv), true),
        (Some(NavFormat::KfGins), true),
    ] {
        let Ok(r) = NavReader::new(std::io::Cursor::new(data), navd_fuzz::FILE, format) else {
            continue;
        };
        let mut r = r.with_lenient(lenient);
        for rec in r.by_ref().flatten() {
            assert!(rec.line >= 1 && rec.line <= lines);
            let v = rec.row.values();
            assert!(v.iter().all(|x| x.is_finite()), "{v:?}");
        }
        assert!(r.skipped().count() <= lines);
    }
});
