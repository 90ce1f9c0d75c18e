//! The speed over ground of a GNSS receiver, from its NMEA 0183 output (a serial line of
//! `$…*hh` sentences): `RMC` (speed in knots, with a valid/void status) or `VTG` (km/h, with a
//! mode), from any talker (`GP`, `GN`, `GL`, `GA`, `BD`, …).
//!
//! A receiver usually sends both for every fix, with the same speed; [`SpeedSentences`] keeps
//! to the first of the two kinds it sees, so that a fix counts once. The speed is unsigned: a
//! vehicle reversing reads as going forward.
//!
//! Bytes are framed into lines by [`NmeaLines`], which drops what cannot be a sentence (a line
//! over [`MAX_SENTENCE_BYTES`], bytes that are not ASCII) and resynchronises at the next line.

/// Longest line taken for a sentence, bytes (NMEA's limit is 82; receivers exceed it a little).
pub const MAX_SENTENCE_BYTES: usize = 120;

/// m/s per knot.
const M_S_PER_KNOT: f64 = 1852.0 / 3600.0;

/// Why a line is not a usable sentence.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NmeaError {
    /// No `$…*hh` frame.
    #[error("not an NMEA sentence (expected `$…*hh`): `{0}`")]
    NotASentence(String),
    /// The checksum does not match (a corrupted line).
    #[error("checksum mismatch in `{line}`: computed {computed:02X}")]
    Checksum {
        /// The line.
        line: String,
        /// The XOR of the bytes between `$` and `*`.
        computed: u8,
    },
    /// A speed field that is not a number.
    #[error("`{kind}` speed field `{text}` is not a number")]
    BadSpeed {
        /// `RMC` or `VTG`.
        kind: &'static str,
        /// The field.
        text: String,
    },
}

/// The two sentence kinds that carry the speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpeedSentence {
    /// Recommended minimum data: status `A` (valid) or `V` (void), speed in knots (field 7).
    Rmc,
    /// Track and ground speed: knots (field 5), km/h (field 7), mode (field 9; `N`: not valid).
    Vtg,
}

/// What one sentence says of the speed: `Ok(None)` for another kind of sentence or a fix the
/// receiver marks invalid.
pub fn parse_speed(line: &str) -> Result<Option<(SpeedSentence, f64)>, NmeaError> {
    let line = line.trim_end_matches(['\r', '\n']);
    let not = || NmeaError::NotASentence(line.chars().take(MAX_SENTENCE_BYTES).collect());
    let body = line.strip_prefix('$').ok_or_else(not)?;
    let (body, sum) = body.rsplit_once('*').ok_or_else(not)?;
    let given = u8::from_str_radix(sum.get(..2).ok_or_else(not)?, 16).map_err(|_| not())?;
    let computed = checksum(body);
    if computed != given {
        return Err(NmeaError::Checksum {
            line: line.to_string(),
            computed,
        });
    }
    let fields: Vec<&str> = body.split(',').collect();
    let kind = match fields.first().and_then(|a| a.get(2..)) {
        Some("RMC") => SpeedSentence::Rmc,
        Some("VTG") => SpeedSentence::Vtg,
        _ => return Ok(None),
    };
    let field = |i: usize| fields.get(i).copied().unwrap_or("");
    let number = |kind: &'static str, text: &str| -> Result<f64, NmeaError> {
        text.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 0.0)
            .ok_or(NmeaError::BadSpeed {
                kind,
                text: text.to_string(),
            })
    };
    match kind {
        SpeedSentence::Rmc => {
            if field(2) != "A" || field(7).is_empty() {
                return Ok(None);
            }
            Ok(Some((kind, number("RMC", field(7))? * M_S_PER_KNOT)))
        }
        SpeedSentence::Vtg => {
            if field(9).starts_with('N') {
                return Ok(None);
            }
            if !field(7).is_empty() {
                Ok(Some((kind, number("VTG", field(7))? / 3.6)))
            } else if !field(5).is_empty() {
                Ok(Some((kind, number("VTG", field(5))? * M_S_PER_KNOT)))
            } else {
                Ok(None)
            }
        }
    }
}

/// Bytes from a serial line cut into candidate sentences.
#[derive(Debug, Default)]
pub struct NmeaLines {
    line: Vec<u8>,
    /// The current line went over the limit: drop it up to its end.
    skipping: bool,
    /// Lines dropped (too long, not ASCII).
    pub dropped: u64,
}

impl NmeaLines {
    /// Feed bytes; `each` gets every complete line that may be a sentence.
    pub fn feed(&mut self, bytes: &[u8], mut each: impl FnMut(&str)) {
        for &b in bytes {
            if b == b'\n' {
                if !self.skipping && !self.line.is_empty() {
                    match std::str::from_utf8(&self.line) {
                        Ok(s) if s.is_ascii() => each(s),
                        _ => self.dropped += 1,
                    }
                }
                self.line.clear();
                self.skipping = false;
            } else if !self.skipping {
                if self.line.len() >= MAX_SENTENCE_BYTES {
                    self.line.clear();
                    self.skipping = true;
                    self.dropped += 1;
                } else {
                    self.line.push(b);
                }
            }
        }
    }
}

/// Speed fixes from a stream of sentences, each fix once: the first speed sentence kind seen
/// (`RMC` or `VTG`) is the one used.
#[derive(Debug, Default)]
pub struct SpeedSentences {
    kind: Option<SpeedSentence>,
    /// Lines that were not sentences, or failed their checksum or a field.
    pub rejected: u64,
    /// The last rejection, for a message.
    pub last_error: Option<NmeaError>,
}

impl SpeedSentences {
    /// The speed (m/s) this line gives, if it is a valid fix of the kind in use.
    pub fn speed(&mut self, line: &str) -> Option<f64> {
        match parse_speed(line) {
            Ok(Some((kind, v))) => {
                let used = *self.kind.get_or_insert(kind);
                (used == kind).then_some(v)
            }
            Ok(None) => None,
            Err(e) => {
                self.rejected += 1;
                self.last_error = Some(e);
                None
            }
        }
    }
}

/// The NMEA 0183 checksum of a sentence's body (the bytes between `$` and `*`).
pub fn checksum(body: &str) -> u8 {
    body.bytes().fold(0u8, |x, b| x ^ b)
}

/// Pitch and roll as an NMEA 0183 transducer sentence, `$IIXDR,A,<pitch>,D,PTCH,A,<roll>,D,ROLL*hh`
/// (type `A` angle, unit `D` degrees; the names OpenCPN's dashboard and Signal K read as
/// attitude): pitch positive nose up, roll positive right side down, degrees with one decimal,
/// ending in CR LF. A non-finite angle leaves its value field empty (NMEA's "no data").
pub fn xdr_attitude(pitch_deg: f64, roll_deg: f64) -> String {
    let field = |v: f64| {
        if v.is_finite() {
            format!("{v:.1}")
        } else {
            String::new()
        }
    };
    let body = format!(
        "IIXDR,A,{},D,PTCH,A,{},D,ROLL",
        field(pitch_deg),
        field(roll_deg)
    );
    format!("${body}*{:02X}\r\n", checksum(&body))
}

#[cfg(test)]
mod tests {

    #[test]
    fn the_attitude_sentence_parses_back_with_its_checksum() {
        let s = xdr_attitude(-3.26, 12.04);
        assert_eq!(
            s,
            "$IIXDR,A,-3.3,D,PTCH,A,12.0,D,ROLL*hh\r\n".replace(
                "hh",
                &format!("{:02X}", checksum("IIXDR,A,-3.3,D,PTCH,A,12.0,D,ROLL"))
            )
        );
        let line = s.trim_end();
        let (body, sum) = line[1..].rsplit_once('*').unwrap();
        assert_eq!(u8::from_str_radix(sum, 16).unwrap(), checksum(body));
        let f: Vec<&str> = body.split(',').collect();
        assert_eq!(
            (f[0], f[1], f[3], f[4], f[5], f[7], f[8]),
            ("IIXDR", "A", "D", "PTCH", "A", "D", "ROLL")
        );
        assert_eq!(
            (f[2].parse::<f64>().unwrap(), f[6].parse::<f64>().unwrap()),
            (-3.3, 12.0)
        );
        // An unknown angle is an empty field, still a valid sentence.
        assert!(xdr_attitude(f64::NAN, 1.0).starts_with("$IIXDR,A,,D,PTCH,A,1.0,D,ROLL*"));
        // Every sentence fits NMEA's 82 characters.
        assert!(xdr_attitude(-179.95, -179.95).len() <= 82);
    }
    use super::*;
    use proptest::prelude::*;

    /// `$body*hh` with the right checksum.
    fn sentence(body: &str) -> String {
        let sum = body.bytes().fold(0u8, |x, b| x ^ b);
        format!("${body}*{sum:02X}\r\n")
    }

    #[test]
    fn rmc_and_vtg_give_the_speed_in_m_s() {
        let rmc = sentence("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W");
        let (kind, v) = parse_speed(&rmc).unwrap().unwrap();
        assert_eq!(kind, SpeedSentence::Rmc);
        assert!((v - 22.4 * 1852.0 / 3600.0).abs() < 1e-12);
        let vtg = sentence("GNVTG,054.7,T,034.4,M,005.5,N,010.2,K,A");
        let (kind, v) = parse_speed(&vtg).unwrap().unwrap();
        assert_eq!(kind, SpeedSentence::Vtg);
        assert!((v - 10.2 / 3.6).abs() < 1e-12);
        // Knots where km/h is missing.
        let vtg = sentence("GPVTG,054.7,T,,M,005.5,N,,K,A");
        assert!((parse_speed(&vtg).unwrap().unwrap().1 - 5.5 * 1852.0 / 3600.0).abs() < 1e-12);
    }

    #[test]
    fn void_fixes_other_sentences_and_bad_lines_give_no_speed() {
        let void = sentence("GPRMC,123519,V,,,,,,,230394,,");
        assert_eq!(parse_speed(&void), Ok(None));
        let no_fix = sentence("GPVTG,,T,,M,,N,,K,N");
        assert_eq!(parse_speed(&no_fix), Ok(None));
        let gga = sentence("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");
        assert_eq!(parse_speed(&gga), Ok(None));
        let mut bad = sentence("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W");
        bad = bad.replace("022.4", "023.4");
        assert!(matches!(parse_speed(&bad), Err(NmeaError::Checksum { .. })));
        assert!(matches!(
            parse_speed("GPRMC,1,A"),
            Err(NmeaError::NotASentence(_))
        ));
        let letters = sentence("GPRMC,1,A,,,,,fast,,,,");
        assert!(matches!(
            parse_speed(&letters),
            Err(NmeaError::BadSpeed { kind: "RMC", .. })
        ));
    }

    #[test]
    fn each_fix_counts_once_and_garbage_between_lines_is_dropped() {
        let rmc = sentence("GPRMC,1,A,,,,,010.0,,,,");
        let vtg = sentence("GPVTG,,T,,M,010.0,N,018.5,K,A");
        let mut stream = Vec::new();
        stream.extend_from_slice(&[0xff, 0x00, 0x13, b'\n']);
        stream.extend(std::iter::repeat_n(b'x', 300));
        stream.push(b'\n');
        for _ in 0..3 {
            stream.extend_from_slice(rmc.as_bytes());
            stream.extend_from_slice(vtg.as_bytes());
        }
        let (mut lines, mut speeds, mut got) =
            (NmeaLines::default(), SpeedSentences::default(), Vec::new());
        // Fed in awkward pieces, as a serial port delivers them.
        for piece in stream.chunks(7) {
            lines.feed(piece, |l| got.extend(speeds.speed(l)));
        }
        assert_eq!(got.len(), 3, "{got:?}");
        assert!(got
            .iter()
            .all(|v| (v - 10.0 * 1852.0 / 3600.0).abs() < 1e-12));
        assert_eq!(lines.dropped, 2);
        assert_eq!(speeds.rejected, 0);
    }

    proptest! {
        #[test]
        fn garbage_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
            let (mut lines, mut speeds) = (NmeaLines::default(), SpeedSentences::default());
            lines.feed(&bytes, |l| {
                let _ = speeds.speed(l);
            });
        }

        #[test]
        fn any_text_never_panics(text in "\\PC{0,120}") {
            let _ = parse_speed(&text);
        }
    }
}
