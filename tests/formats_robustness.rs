//! Reader robustness: arbitrary input never panics; every outcome is samples or an error.

use navd::formats::{ImuFormatChoice, ImuReader, NavReader, NonFinitePolicy};
use proptest::prelude::*;

const HEADERS: [&str; 3] = [
    "t_s,gyro_x_rps,gyro_y_rps,gyro_z_rps,accel_x_mps2,accel_y_mps2,accel_z_mps2",
    "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps",
    "t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg",
];

/// Lines that look almost right: numbers, separators, junk, in random mixtures.
fn line() -> impl Strategy<Value = String> {
    let token = prop_oneof![
        any::<f64>().prop_map(|x| x.to_string()),
        "-?[0-9]{0,4}\\.?[0-9]{0,4}(e-?[0-9]{1,3})?",
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just(String::new()),
        "[ -~]{0,6}",
        "\\PC{0,3}",
    ];
    let sep = prop_oneof![Just(","), Just(" "), Just("\t"), Just(" , "), Just("#")];
    proptest::collection::vec((token, sep), 0..14).prop_map(|v| {
        v.into_iter()
            .map(|(t, s)| format!("{t}{s}"))
            .collect::<String>()
    })
}

fn file() -> impl Strategy<Value = Vec<u8>> {
    (
        prop_oneof![Just(None), (0usize..3).prop_map(Some)],
        proptest::collection::vec(line(), 0..12),
        proptest::collection::vec(any::<u8>(), 0..8),
    )
        .prop_map(|(h, lines, junk)| {
            let mut s = String::new();
            if let Some(i) = h {
                s.push_str(HEADERS[i]);
                s.push('\n');
            }
            for l in lines {
                s.push_str(&l);
                s.push_str(if l.len() % 3 == 0 { "\r\n" } else { "\n" });
            }
            let mut b = s.into_bytes();
            b.extend(junk);
            b
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    #[test]
    fn imu_readers_never_panic(bytes in file()) {
        for choice in [ImuFormatChoice::Auto, ImuFormatChoice::Csv, ImuFormatChoice::KfGins] {
            for policy in [NonFinitePolicy::Error, NonFinitePolicy::Pass] {
                if let Ok(r) = ImuReader::new(&bytes[..], "fuzz", choice, policy) {
                    let mut errors = 0;
                    for item in r {
                        match item {
                            Ok(rec) => {
                                if policy == NonFinitePolicy::Error {
                                    prop_assert!(rec.sample.t.is_finite());
                                }
                            }
                            Err(e) => {
                                errors += 1;
                                prop_assert!(e.to_string().starts_with("fuzz"));
                            }
                        }
                    }
                    prop_assert!(errors <= 1);
                }
            }
        }
    }

    #[test]
    fn nav_reader_never_panics(bytes in file()) {
        for format in [None, Some(navd::formats::NavFormat::Csv), Some(navd::formats::NavFormat::KfGins)] {
            if let Ok(r) = NavReader::new(&bytes[..], "fuzz", format) {
                for item in r {
                    if let Err(e) = item {
                        prop_assert!(e.to_string().starts_with("fuzz"));
                    }
                }
            }
        }
    }
}

/// Number-like tokens: formatted floats in several styles, and near-misses.
fn number_token() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|x| x.to_string()),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        any::<f64>().prop_map(|x| format!("{x:E}")),
        (any::<f64>(), 0usize..20).prop_map(|(x, d)| format!("{x:.d$}")),
        "[+-]?[0-9]{0,25}(\\.[0-9]{0,25})?([eE][+-]?[0-9]{0,4})?",
        "[+-]?(nan|NaN|inf|Inf|INF|infinity|Infinity|iNfInItY)",
        "[+-]?[0-9.eE+-]{0,8}",
        "[ -~]{0,10}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]
    #[test]
    fn fast_parser_agrees_with_the_standard_library(tok in number_token()) {
        use navd::formats::text::{parse_f64, parse_f64_std};
        let a = parse_f64(tok.as_bytes());
        let b = parse_f64_std(tok.as_bytes());
        match (a, b) {
            (Some(x), Some(y)) => prop_assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()), "{tok}: {x} vs {y}"),
            (None, None) => {}
            _ => prop_assert!(false, "{tok}: fast {a:?}, std {b:?}"),
        }
    }

    #[test]
    fn fixed_formatting_agrees_with_the_standard_library_away_from_ties(
        x in prop_oneof![-1e6..1e6f64, -1.0..1.0f64, -200.0..200.0f64],
        d in 0usize..=12,
    ) {
        let mut v = Vec::new();
        navd::formats::fixed::push_fixed(&mut v, x, d);
        let ours = String::from_utf8(v).unwrap();
        let std = format!("{x:.d$}");
        let scaled = x.abs() * 10f64.powi(d as i32);
        // The scaling x * 10^d rounds by up to half an ulp of the product: within that of a
        // decimal tie, the two may round differently (both are within the documented bound).
        let near_tie = (scaled - scaled.floor() - 0.5).abs() < scaled * 2.3e-16 + 1e-9;
        let neg_zero = std.starts_with('-') && std.bytes().all(|c| matches!(c, b'-' | b'0' | b'.'));
        if !near_tie && !neg_zero {
            prop_assert_eq!(&ours, &std);
        }
    }
}
