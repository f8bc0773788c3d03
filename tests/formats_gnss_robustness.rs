//! GNSS reader robustness: arbitrary input never panics, every fix returned is valid, every
//! error names the file, a strict reader stops at its first error.

use navd::formats::{GnssFormat, GnssFormatChoice, GnssReadOptions, GnssReader, NmeaOptions};
use navd::measurements::Aid;
use proptest::prelude::*;

const HEADERS: [&str; 4] = [
    "t_s,t_arrival_s,lat_deg,lon_deg,h_m,sigma_n_m,sigma_e_m,sigma_d_m,vn_mps,ve_mps,vd_mps,\
     sigma_vn_mps,sigma_ve_mps,sigma_vd_mps",
    "%  GPST  latitude(deg) longitude(deg)  height(m)   Q  ns   sdn(m)   sde(m)   sdu(m)  \
     sdne(m)  sdeu(m)  sdun(m) age(s)  ratio    vn(m/s)    ve(m/s)    vu(m/s)  sdvn sdve sdvu \
     sdvne sdveu sdvun",
    "%  UTC  x-ecef(m) y-ecef(m) z-ecef(m) Q ns sdx(m) sdy(m) sdz(m) sdxy(m) sdyz(m) sdzx(m) \
     age(s) ratio vx(m/s) vy(m/s) vz(m/s) sdvx sdvy sdvz sdvxy sdvyz sdvzx",
    "%  GPST  latitude(d'\") longitude(d'\") height(m) Q ns sdn(m) sde(m) sdu(m)",
];

fn token() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|x| x.to_string()),
        "-?[0-9]{0,5}\\.?[0-9]{0,4}(e-?[0-9]{1,3})?",
        "[0-9]{4}/[0-9]{2}/[0-9]{2}",
        "[0-9]{2}:[0-9]{2}:[0-9]{2}\\.[0-9]{0,3}",
        "[0-9]{6}\\.[0-9]{2}",
        "[0-9]{4}\\.[0-9]{3,5}",
        prop_oneof![
            Just("N"),
            Just("S"),
            Just("E"),
            Just("W"),
            Just("A"),
            Just("V"),
            Just("M")
        ]
        .prop_map(str::to_owned),
        Just("nan".to_owned()),
        Just("inf".to_owned()),
        Just(String::new()),
        "[ -~]{0,6}",
        "\\PC{0,3}",
    ]
}

/// NMEA-like sentences with a correct checksum, so that they reach the sentence parsers.
fn nmea_line() -> impl Strategy<Value = String> {
    let kind = prop_oneof![
        Just("GPGGA"),
        Just("GNRMC"),
        Just("GPGST"),
        Just("GPVTG"),
        Just("GLGSV"),
        Just("PUBX"),
    ];
    (
        kind,
        proptest::collection::vec(token(), 0..16),
        any::<bool>(),
    )
        .prop_map(|(k, fields, good_checksum)| {
            let body = std::iter::once(k.to_owned())
                .chain(fields)
                .collect::<Vec<_>>()
                .join(",");
            let cs = body.bytes().fold(0u8, |a, b| a ^ b);
            let cs = if good_checksum {
                cs
            } else {
                cs.wrapping_add(1)
            };
            format!("${body}*{cs:02X}")
        })
}

fn plain_line() -> impl Strategy<Value = String> {
    let sep = prop_oneof![
        Just(","),
        Just(" "),
        Just("\t"),
        Just("  "),
        Just("#"),
        Just("%")
    ];
    proptest::collection::vec((token(), sep), 0..26).prop_map(|v| {
        v.into_iter()
            .map(|(t, s)| format!("{t}{s}"))
            .collect::<String>()
    })
}

/// Valid rows of every format (and the header-defined RTKLIB layouts above).
const TEMPLATES: [(&str, char); 9] = [
    ("1,1.1,30,114,20,1,1,2,0,0,0,0.1,0.1,0.1", ','),
    ("1 30 114 20 1 1 2", ' '),
    ("1 30 114 20 1 1 2 0.5 -1 0 0.1 0.1 0.1", ' '),
    (
        "2018/08/02 08:34:47.000 30.5 114.3 22.0 1 8 1 1 2 0 0 0 0.0 0.0 1 2 3 0.1 0.1 0.1 0 0 0",
        ' ',
    ),
    (
        "2012 376505.0 6378137.0 0 0 1 9 1 2 3 0 0 0 0 1 1 2 3 0.1 0.2 0.3 0 0 0",
        ' ',
    ),
    (
        "2018/08/02 08:34:47.000 -0 31 41.0 114 21 21.5 20.0 1 9 0.01 0.01 0.02",
        ' ',
    ),
    (
        "GPGGA,083447.00,4807.038,N,01131.324,E,1,08,0.9,545.4,M,46.9,M,,",
        ',',
    ),
    (
        "GNRMC,083447.00,A,4807.038,N,01131.324,E,10.0,90.0,020818,,,A",
        ',',
    ),
    ("GPGST,083447.00,1.2,0.9,0.6,30.0,0.8,0.7,1.5", ','),
];

/// A template row with up to two fields replaced by arbitrary tokens; NMEA bodies get their
/// checksum (usually the right one).
fn mutated_line() -> impl Strategy<Value = String> {
    (
        0..TEMPLATES.len(),
        proptest::collection::vec((any::<usize>(), token()), 0..3),
        any::<u8>(),
    )
        .prop_map(|(i, edits, checksum_bias)| {
            let (row, sep) = TEMPLATES[i];
            let mut fields: Vec<String> = row.split(sep).map(str::to_owned).collect();
            for (at, t) in edits {
                let n = fields.len();
                fields[at % n] = t;
            }
            let body = fields.join(&sep.to_string());
            if row.starts_with('G') {
                let cs = body.bytes().fold(0u8, |a, b| a ^ b);
                let cs = if checksum_bias < 230 {
                    cs
                } else {
                    checksum_bias
                };
                format!("${body}*{cs:02X}")
            } else {
                body
            }
        })
}

fn line() -> impl Strategy<Value = String> {
    prop_oneof![2 => plain_line(), 1 => nmea_line(), 4 => mutated_line()]
}

fn file() -> impl Strategy<Value = Vec<u8>> {
    (
        prop_oneof![Just(None), (0usize..HEADERS.len()).prop_map(Some)],
        proptest::collection::vec(line(), 0..14),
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
    #![proptest_config(ProptestConfig::with_cases(3000))]
    #[test]
    fn gnss_readers_never_panic(bytes in file(), lenient in any::<bool>(), date in any::<bool>()) {
        let choices = [
            GnssFormatChoice::Auto,
            GnssFormatChoice::Format(GnssFormat::Csv),
            GnssFormatChoice::Format(GnssFormat::KfGins),
            GnssFormatChoice::Format(GnssFormat::Rtklib),
            GnssFormatChoice::Format(GnssFormat::Nmea),
        ];
        for format in choices {
            let o = GnssReadOptions {
                format,
                lenient,
                nmea: NmeaOptions {
                    date: date.then(|| navd::formats::gnss::NaiveDate::from_ymd_opt(2020, 2, 29).unwrap()),
                    ..NmeaOptions::default()
                },
                ..GnssReadOptions::default()
            };
            let Ok(mut r) = GnssReader::new(&bytes[..], "fuzz", &o) else {
                continue;
            };
            let mut errors = 0;
            let mut fixes = 0;
            for item in r.by_ref() {
                match item {
                    Ok(rec) => {
                        fixes += 1;
                        prop_assert!(rec.fix.is_valid(), "{:?}", rec.fix);
                        prop_assert!(Aid::Gnss(rec.fix).is_valid());
                        prop_assert!(rec.line >= 1);
                    }
                    Err(e) => {
                        errors += 1;
                        prop_assert!(e.to_string().starts_with("fuzz"), "{e}");
                    }
                }
            }
            prop_assert!(errors <= 1);
            prop_assert_eq!(r.stats().fixes, fixes);
            if lenient {
                prop_assert!(r.skipped().first().len() as u64 <= r.skipped().count());
            } else {
                prop_assert_eq!(r.skipped().count(), 0);
            }
        }
    }
}
