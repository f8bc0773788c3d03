//! Framing of one NMEA 0183 line: `$`, the checksum over the bytes between `$` and `*`, the
//! address field; and the `f32` fields of the `nmea` crate as `f64`.

use crate::formats::error::LineError;

/// The `f64` of the shortest decimal of `x`.
pub(super) fn decimal(x: f32) -> f64 {
    let mut b = ryu::Buffer::new();
    b.format(x).parse().unwrap_or(f64::from(x))
}

/// A framed and checksummed sentence: the text to parse, or another type to ignore.
pub(super) enum Sentence<'a> {
    /// A GGA, RMC, GST or VTG sentence, to parse.
    Read(&'a str),
    /// Any other type (counted as ignored).
    Other,
}

const READ_TYPES: [&[u8; 3]; 4] = [b"GGA", b"RMC", b"GST", b"VTG"];

pub(super) fn nmea_err(msg: impl Into<String>) -> LineError {
    LineError::Nmea(msg.into())
}

fn hex(b: u8) -> Option<u8> {
    (b as char).to_digit(16).map(|d| d as u8)
}

/// Checks the framing and checksum of one line.
pub(super) fn frame(line: &[u8]) -> Result<Sentence<'_>, LineError> {
    let s = line.trim_ascii();
    if !s.is_ascii() {
        return Err(nmea_err("non-ASCII bytes in the sentence"));
    }
    if !matches!(s.first(), Some(b'$' | b'!')) {
        return Err(nmea_err("not a sentence: does not start with `$`"));
    }
    let Some(star) = s.iter().position(|&b| b == b'*') else {
        return Err(nmea_err("no `*hh` checksum"));
    };
    let (Some(h), Some(l), 3) = (
        s.get(star + 1).copied().and_then(hex),
        s.get(star + 2).copied().and_then(hex),
        s.len() - star,
    ) else {
        return Err(nmea_err(
            "the sentence must end with `*` and two hex digits",
        ));
    };
    let found = (h << 4) | l;
    let computed = s[1..star].iter().fold(0u8, |c, b| c ^ b);
    if computed != found {
        return Err(LineError::Checksum { computed, found });
    }
    let address = s[1..star].split(|&b| b == b',').next().unwrap_or(&[]);
    let wanted = address.len() == 5
        && s[0] == b'$'
        && address[0] != b'P'
        && READ_TYPES.iter().any(|t| &address[2..] == *t);
    if !wanted {
        return Ok(Sentence::Other);
    }
    // ASCII was checked, so this is valid UTF-8.
    let text = std::str::from_utf8(s).map_err(|_| nmea_err("not UTF-8"))?;
    Ok(Sentence::Read(text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_fields_keep_their_decimal() {
        assert_eq!(decimal(545.4), 545.4);
        assert_eq!(decimal(-20.5), -20.5);
        assert_eq!(decimal(0.9), 0.9);
        // The plain widening does not.
        assert_ne!(f64::from(545.4f32), 545.4);
    }

    #[test]
    fn framing() {
        // XOR of "GPTXT,x": computed here by hand from the ASCII codes.
        let body = b"GPTXT,x";
        let cs = body.iter().fold(0u8, |a, b| a ^ b);
        let line = format!("$GPTXT,x*{cs:02x}  ");
        assert!(matches!(frame(line.as_bytes()), Ok(Sentence::Other)));
        let gga = format!("$GPGGA,x*{:02X}", b"GPGGA,x".iter().fold(0u8, |a, b| a ^ b));
        assert!(matches!(frame(gga.as_bytes()), Ok(Sentence::Read(_))));
        assert!(matches!(
            frame(b"$GPTXT,x*0"),
            Err(LineError::Nmea(m)) if m.contains("two hex digits")
        ));
        assert!(matches!(
            frame(b"$GPTXT,x*ZZ"),
            Err(LineError::Nmea(m)) if m.contains("two hex digits")
        ));
    }
}
