//! The aided replay's filtered CSV (`navd-eval --nav`): header, rows of state, sigmas,
//! correlations, sensor estimates and status. Rows that read must write back (fixed decimals)
//! to a file that reads, and writing what that file reads gives the same text again (the
//! written form is a fixed point).
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::formats::{FilteredReader, FilteredRow, FilteredWriter};

fn write(rows: &[FilteredRow]) -> Vec<u8> {
    let mut w = FilteredWriter::new(Vec::new(), "back");
    for row in rows {
        w.write_row(row).expect("writes to memory");
    }
    w.into_inner().expect("flushes to memory")
}

fn read(text: &[u8]) -> Vec<FilteredRow> {
    FilteredReader::new(std::io::Cursor::new(text), "back")
        .expect("a written header reads")
        .map(|r| r.expect("a written row reads").row)
        .collect()
}

fuzz_target!(|data: &[u8]| {
    let Ok(r) = FilteredReader::new(std::io::Cursor::new(data), navd_fuzz::FILE) else {
        return;
    };
    let rows: Vec<_> = r.map_while(Result::ok).map(|rec| rec.row).collect();
    let text = write(&rows);
    let back = read(&text);
    assert_eq!(back.len(), rows.len());
    let again = write(&back);
    assert!(
        text == again,
        "{}\n{}",
        String::from_utf8_lossy(&text),
        String::from_utf8_lossy(&again)
    );
});
