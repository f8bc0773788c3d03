//! The solution CSV (`navd-replay --out-format solution`, `navd-echo --csv`): whole files and
//! single rows. A file that reads must write back to text that reads to the same solutions bit
//! for bit (NaN payloads aside), and so must every row that parses on its own.
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::formats::solution::{
    SOLUTION_COLUMNS, parse_row, push_row, read_solutions_from, same_bits,
};

fuzz_target!(|data: &[u8]| {
    if let Ok(sols) = read_solutions_from(std::io::Cursor::new(data), navd_fuzz::FILE) {
        let mut text = SOLUTION_COLUMNS.join(",").into_bytes();
        text.push(b'\n');
        for s in &sols {
            push_row(&mut text, s);
        }
        let back = read_solutions_from(std::io::Cursor::new(&text), navd_fuzz::FILE)
            .expect("written solutions read back");
        assert_eq!(back.len(), sols.len());
        for (a, b) in sols.iter().zip(&back) {
            assert!(same_bits(a, b), "{a:?}\n{b:?}");
        }
    }
    if let Some(text) = navd_fuzz::text(data) {
        for line in text.lines() {
            if let Ok(s) = parse_row(line) {
                let mut row = Vec::new();
                push_row(&mut row, &s);
                let row = String::from_utf8(row).expect("rows are ASCII");
                let back = parse_row(row.trim_end()).expect("a written row parses");
                assert!(same_bits(&s, &back), "{s:?}\n{back:?}");
            }
        }
    }
});
