//! The fast path of number parsing for logs: a plain decimal `-?D+(.D+)?`.
//!
//! Logs written by instruments and by `inclino simulate` hold fixed-point decimals such as
//! `-0.001065`. Such a number is `m / 10^k` with an integer mantissa `m`; when `m ≤ 2^53` and
//! `k ≤ 22` both are exact doubles and one IEEE division rounds the quotient correctly, so the
//! result is bit for bit the correctly rounded value any exact parser gives (Clinger's fast
//! path). Everything else (exponents, a `+`, spaces, `NaN`, more digits) is left to the general
//! parser: [`parse_plain`] then answers `None`.

/// Powers of ten that are exact doubles.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Parse a plain decimal at the start of `bytes`: its value and the number of bytes it took,
/// or `None` when the text there is not a plain decimal the fast path can round exactly.
/// The caller checks what follows (a separator, or the end).
#[inline]
pub fn parse_plain(bytes: &[u8]) -> Option<(f64, usize)> {
    let negative = bytes.first() == Some(&b'-');
    let (mut i, mut mantissa) = (usize::from(negative), 0u64);
    let digits = push_digits(bytes, &mut i, &mut mantissa);
    if digits == 0 {
        return None;
    }
    let mut fraction_digits = 0usize;
    if bytes.get(i) == Some(&b'.') {
        i += 1;
        fraction_digits = push_digits(bytes, &mut i, &mut mantissa);
        if fraction_digits == 0 {
            return None;
        }
    }
    // 19 digits cannot overflow a u64; beyond 2^53 the mantissa is not an exact double.
    if digits + fraction_digits > 19 || mantissa > 1 << 53 {
        return None;
    }
    let magnitude = mantissa as f64 / *POW10.get(fraction_digits)?;
    Some((if negative { -magnitude } else { magnitude }, i))
}

/// Append the decimal digits from `bytes[*i..]` to `mantissa` (wrapping: the caller bounds the
/// count), advancing `*i` past them; the number of digits.
#[inline(always)]
fn push_digits(bytes: &[u8], i: &mut usize, mantissa: &mut u64) -> usize {
    let start = *i;
    while let Some(&b) = bytes.get(*i) {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(d));
        *i += 1;
    }
    *i - start
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn plain_decimals_and_what_they_leave_to_the_general_parser() {
        assert_eq!(parse_plain(b"-0.001065,"), Some((-0.001065, 9)));
        assert_eq!(parse_plain(b"9.81"), Some((9.81, 4)));
        assert_eq!(parse_plain(b"12"), Some((12.0, 2)));
        let (zero, _) = parse_plain(b"-0.000").unwrap();
        assert!(zero == 0.0 && zero.is_sign_negative());
        for other in [
            &b""[..],
            b"-",
            b".5",
            b"1.",
            b"+1",
            b" 1",
            b"NaN",
            b"x1",
            b"12345678901234567890",
            b"9007199254740993",
        ] {
            assert_eq!(
                parse_plain(other),
                None,
                "{}",
                String::from_utf8_lossy(other)
            );
        }
        // What follows is the caller's to judge.
        assert_eq!(parse_plain(b"1e3"), Some((1.0, 1)));
    }

    proptest! {
        /// Bit for bit what the general parser gives, for every plain decimal the fast path takes.
        #[test]
        fn agrees_with_the_general_parser(
            negative in any::<bool>(),
            int in 0u64..10_000_000,
            frac in 0u64..10_000_000_000,
            width in 0usize..12,
        ) {
            let text = if width == 0 {
                format!("{}{int}", if negative { "-" } else { "" })
            } else {
                let frac = frac % 10u64.pow(width.min(10) as u32);
                format!("{}{int}.{frac:0w$}", if negative { "-" } else { "" }, w = width)
            };
            let exact: f64 = text.parse().unwrap();
            if let Some((v, used)) = parse_plain(text.as_bytes()) {
                prop_assert_eq!(used, text.len());
                prop_assert_eq!(v.to_bits(), exact.to_bits(), "{}", text);
            }
        }

        /// Any value printed by Rust's shortest round-trip formatting is read back exactly.
        #[test]
        fn reads_back_printed_doubles(x in -1e6f64..1e6) {
            let text = format!("{x}");
            if let Some((v, _)) = parse_plain(text.as_bytes()) {
                prop_assert_eq!(v.to_bits(), x.to_bits(), "{}", text);
            }
        }
    }
}
