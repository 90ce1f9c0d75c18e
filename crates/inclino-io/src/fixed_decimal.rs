//! Fast fixed-point decimal formatting for output columns whose precision is known
//! (a unit quaternion to 1e-10, an angle in degrees to 1e-8): an integer conversion and a
//! two-digits-at-a-time table instead of a shortest-round-trip search. Trailing zeros are
//! dropped (`0.25`, `1`), negative zero prints as `0`, and anything the fixed form cannot hold
//! (not finite, or |v| ≥ 1e9) falls back to the shortest round-trip form.

/// Two decimal digits of 0..=99.
const PAIRS: &[u8; 200] = b"0001020304050607080910111213141516171819\
2021222324252627282930313233343536373839\
4041424344454647484950515253545556575859\
6061626364656667686970717273747576777879\
8081828384858687888990919293949596979899";

const POW10: [u64; 11] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
    1_000_000_000,
    10_000_000_000,
];

/// Largest number of decimals [`push_fixed`] takes.
pub const MAX_DECIMALS: usize = 10;

/// Append the digits of `n` (no leading zeros; `0` for zero).
#[inline]
fn push_u64(out: &mut Vec<u8>, mut n: u64) {
    let mut buf = [0u8; 20];
    let mut i = buf.len();
    while n >= 100 {
        let d = (n % 100) as usize * 2;
        n /= 100;
        i -= 2;
        buf[i..i + 2].copy_from_slice(&PAIRS[d..d + 2]);
    }
    if n >= 10 {
        let d = n as usize * 2;
        i -= 2;
        buf[i..i + 2].copy_from_slice(&PAIRS[d..d + 2]);
    } else {
        i -= 1;
        buf[i] = b'0' + n as u8;
    }
    out.extend_from_slice(&buf[i..]);
}

/// Append `v` rounded to `D` (≤ [`MAX_DECIMALS`]) decimal places. (`D` is a constant so that
/// the divisions by `10^D` compile to multiplications.)
#[inline]
pub fn push_fixed<const D: usize>(out: &mut Vec<u8>, v: f64, fallback: &mut ryu::Buffer) {
    let decimals = if D > MAX_DECIMALS { MAX_DECIMALS } else { D };
    let a = v.abs();
    if a.is_nan() || a >= 1e9 {
        out.extend_from_slice(fallback.format(v).as_bytes());
        return;
    }
    let scale = POW10[decimals];
    // a·10^d < 1e19 < 2^64; the product's rounding error is far below the half unit.
    let n = (a * scale as f64 + 0.5) as u64;
    if n == 0 {
        out.push(b'0');
        return;
    }
    if v < 0.0 {
        out.push(b'-');
    }
    push_u64(out, n / scale);
    if decimals == 0 {
        return;
    }
    // The fraction as exactly `decimals` digits (two at a time from the right), then the
    // trailing zeros (and a bare point) dropped.
    let mut frac = n % scale;
    out.push(b'.');
    let start = out.len();
    out.resize(start + decimals, b'0');
    let digits = &mut out[start..];
    let mut i = decimals;
    while i >= 2 {
        let d = (frac % 100) as usize * 2;
        frac /= 100;
        digits[i - 2..i].copy_from_slice(&PAIRS[d..d + 2]);
        i -= 2;
    }
    if i == 1 {
        digits[0] = b'0' + frac as u8;
    }
    while out.last() == Some(&b'0') {
        out.pop();
    }
    if out.last() == Some(&b'.') {
        out.pop();
    }
}

/// Append `v` as a decimal that reads back to the same double: the fixed form with up to 9
/// decimals when that is exact (the time stamps of every instrument and simulation, which were
/// decimals themselves), else the shortest round-trip form. Below 4·10⁶ (46 days in seconds) a
/// double's spacing is finer than 10⁻⁹, so the exact fixed form is also the shortest.
#[inline]
pub fn push_round_trip(out: &mut Vec<u8>, v: f64, fallback: &mut ryu::Buffer) {
    let a = v.abs();
    if a < 4e6 && v != 0.0 {
        // Exactly what `push_fixed::<9>` prints, read back (`n / 10⁹`, one correct rounding).
        let n = (a * 1e9 + 0.5) as u64;
        if n as f64 / 1e9 == a {
            push_fixed::<9>(out, v, fallback);
            return;
        }
    }
    out.extend_from_slice(fallback.format(v).as_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn fmt(v: f64, d: usize) -> String {
        let mut out = Vec::new();
        let f = &mut ryu::Buffer::new();
        match d {
            0 => push_fixed::<0>(&mut out, v, f),
            1 => push_fixed::<1>(&mut out, v, f),
            2 => push_fixed::<2>(&mut out, v, f),
            3 => push_fixed::<3>(&mut out, v, f),
            4 => push_fixed::<4>(&mut out, v, f),
            5 => push_fixed::<5>(&mut out, v, f),
            6 => push_fixed::<6>(&mut out, v, f),
            7 => push_fixed::<7>(&mut out, v, f),
            8 => push_fixed::<8>(&mut out, v, f),
            9 => push_fixed::<9>(&mut out, v, f),
            _ => push_fixed::<10>(&mut out, v, f),
        }
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn known_values() {
        assert_eq!(fmt(0.0, 10), "0");
        assert_eq!(fmt(-0.0, 10), "0");
        assert_eq!(fmt(1.0, 10), "1");
        assert_eq!(fmt(0.25, 10), "0.25");
        assert_eq!(fmt(-0.0001234, 6), "-0.000123");
        assert_eq!(fmt(0.9999999999999, 10), "1");
        assert_eq!(fmt(-12.5, 8), "-12.5");
        assert_eq!(fmt(179.99999999, 8), "179.99999999");
        assert_eq!(fmt(1.0e-11, 10), "0");
        assert_eq!(fmt(f64::NAN, 8), "NaN");
        assert_eq!(fmt(2.5e12, 8), "2500000000000.0");
        assert_eq!(fmt(100.05, 1), "100.1");
    }

    fn round_trip(v: f64) -> String {
        let mut out = Vec::new();
        push_round_trip(&mut out, v, &mut ryu::Buffer::new());
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn time_stamps_print_short_and_exact() {
        assert_eq!(round_trip(0.0035), "0.0035");
        assert_eq!(round_trip(12.0), "12");
        assert_eq!(round_trip(0.1 + 0.2), "0.30000000000000004");
        assert_eq!(round_trip(0.0), "0.0");
        assert_eq!(round_trip(-1.25), "-1.25");
        assert_eq!(round_trip(1e-12), "1e-12");
        assert_eq!(round_trip(5e9), "5000000000.0");
    }

    proptest! {
        /// Whatever the value, it reads back exactly; where the shortest round-trip form has no
        /// exponent, it is that form (without a bare `.0`) below 4·10⁶.
        #[test]
        fn time_stamps_read_back_exactly(v in -1.0e7f64..1.0e7, decimals in 0i32..10) {
            for x in [v, (v * 10f64.powi(decimals)).round() / 10f64.powi(decimals)] {
                let s = round_trip(x);
                let back: f64 = s.parse().unwrap();
                prop_assert_eq!(back.to_bits(), x.to_bits(), "{} → {}", x, s);
                let shortest = ryu::Buffer::new().format(x).to_string();
                if x != 0.0 && x.abs() < 4e6 && !shortest.contains('e') {
                    let shortest = shortest.strip_suffix(".0").unwrap_or(&shortest);
                    prop_assert_eq!(s.as_str(), shortest, "{}", x);
                }
            }
        }

        #[test]
        fn reads_back_within_half_a_unit(v in -1.0e6f64..1.0e6, d in 0usize..=10) {
            let s = fmt(v, d);
            let back: f64 = s.parse().unwrap();
            let unit = 10f64.powi(-(d as i32));
            // Half a unit of the last place, plus the product's rounding at this magnitude.
            prop_assert!((back - v).abs() <= 0.5 * unit + v.abs() * 1e-15 + 1e-300, "{v} → {s}");
        }
    }
}
