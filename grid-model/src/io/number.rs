//! Fast decimal-to-`f64` conversion for case files: the exact fast path (Clinger's) for
//! numbers of up to 19 significant digits and a decimal exponent within ±22, which covers
//! nearly every number in MATPOWER and RAW tables; anything else goes to `str::parse`. Both
//! give the correctly rounded value, so results are identical to `s.parse::<f64>()`.

/// Powers of ten that are exact in `f64`.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `s.parse::<f64>().ok()`, faster for plain decimals such as `-24.93`, `345` or `1e-3`.
pub(crate) fn parse_f64(s: &str) -> Option<f64> {
    fast(s.as_bytes()).or_else(|| s.parse().ok())
}

/// The fast path alone: `Some` (finite, and equal to `s.parse::<f64>()`) for plain decimals,
/// `None` for anything it does not cover, valid or not.
pub(crate) fn fast_f64(s: &str) -> Option<f64> {
    fast(s.as_bytes())
}

/// The fast path, or `None` when it does not apply (the caller then parses slowly).
fn fast(b: &[u8]) -> Option<f64> {
    fast_prefix(b).and_then(|(v, n)| (n == b.len()).then_some(v))
}

/// Appends the decimal digits of `b` from `i` on to `mant` (wrapping; the caller bounds
/// the count); returns the index after the last digit.
#[inline(always)]
fn digits_into(b: &[u8], mut i: usize, mant: &mut u64) -> usize {
    while let Some(&c) = b.get(i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *mant = mant.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    i
}

/// The fast path on the longest prefix of `b` that reads as a number: `(value, bytes
/// read)`, where the value is what [`fast_f64`] gives for exactly those bytes. `None`
/// when the fast path does not apply to that prefix.
#[inline]
pub(crate) fn fast_prefix(b: &[u8]) -> Option<(f64, usize)> {
    match short_prefix(b) {
        Some(read) => read,
        None => digit_by_digit(b),
    }
}

/// Eight bytes from `b[i..]` (the caller checks the length), first byte lowest.
#[inline(always)]
fn word(b: &[u8], i: usize) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&b[i..i + 8]);
    u64::from_le_bytes(w)
}

/// How many of the eight bytes of `w`, from the first, are ASCII digits, and `w` less
/// `'0'` in every byte (the digits' values; the bytes past the first non-digit are
/// garbage).
#[inline(always)]
fn digit_run(w: u64) -> (usize, u64) {
    let d = w.wrapping_sub(0x3030_3030_3030_3030);
    // A byte is not a digit when its d is ≥ 0x80 (below '0'), or ≥ 10 (then d + 0x76
    // reaches 0x80). A digit neither borrows nor carries into the next byte.
    let non_digit = (d | d.wrapping_add(0x7676_7676_7676_7676)) & 0x8080_8080_8080_8080;
    ((non_digit.trailing_zeros() / 8) as usize, d)
}

/// The value of the first `n` (1..=7) digits whose values are the bytes of `d`.
#[inline(always)]
fn digits_value(d: u64, n: usize) -> u64 {
    // Shifted to the top bytes, the digits are the last of eight with leading zeros.
    let v = d << (64 - 8 * n);
    let v = (v & 0x0F0F_0F0F_0F0F_0F0F).wrapping_mul(2561) >> 8;
    let v = (v & 0x00FF_00FF_00FF_00FF).wrapping_mul(6_553_601) >> 16;
    (v & 0x0000_FFFF_0000_FFFF).wrapping_mul(42_949_672_960_001) >> 32
}

/// [`fast_prefix`] eight bytes at a time for the usual short numbers (a sign, up to seven
/// digits, a point and up to seven more, no exponent): `Some` with its result, or `None`
/// to leave the number to [`digit_by_digit`].
#[inline(always)]
fn short_prefix(b: &[u8]) -> Option<Option<(f64, usize)>> {
    if b.len() < 17 {
        return None;
    }
    let neg = b[0] == b'-';
    let i = usize::from(neg || b[0] == b'+');
    let (n_int, d) = digit_run(word(b, i));
    if n_int == 8 {
        return None;
    }
    // Integers and decimals alternate in a table: the point, the digit counts and the
    // sign are taken by arithmetic, not branches (`max(1)`: `digits_value` needs a
    // digit; its value is then multiplied by whether there was one).
    let int = digits_value(d, n_int.max(1)) * u64::from(n_int > 0);
    let mut end = i + n_int;
    let point = usize::from(b[end] == b'.');
    let (n, d) = digit_run(word(b, end + 1));
    let n_frac = n * point;
    if n_frac == 8 {
        return None;
    }
    let frac = digits_value(d, n_frac.max(1)) * u64::from(n_frac > 0);
    let mant = int * POW10_INT[n_frac] + frac;
    end += point * (1 + n_frac);
    if matches!(b[end], b'e' | b'E') {
        return None;
    }
    if n_int + n_frac == 0 {
        return Some(None);
    }
    // At most 14 digits: exact in f64, as is the power of ten (a division by 1 is exact).
    let v = mant as f64 / POW10[n_frac];
    Some(Some((
        f64::from_bits(v.to_bits() | u64::from(neg) << 63),
        end,
    )))
}

/// 10ⁿ for the digit counts of [`short_prefix`].
const POW10_INT: [u64; 8] = [1, 10, 100, 1000, 10_000, 100_000, 1_000_000, 10_000_000];

/// [`fast_prefix`] one digit at a time, for any length and with an exponent.
fn digit_by_digit(b: &[u8]) -> Option<(f64, usize)> {
    let mut i = 0;
    let neg = match b.first()? {
        b'-' => {
            i += 1;
            true
        }
        b'+' => {
            i += 1;
            false
        }
        _ => false,
    };
    // Leading zeros are skipped, so every digit read after them is significant; the
    // digit loops carry no per-digit test but the digit's own.
    let int_start = i;
    while b.get(i) == Some(&b'0') {
        i += 1;
    }
    let mut mant: u64 = 0;
    let sig = i;
    i = digits_into(b, i, &mut mant);
    let mut digits = i - sig;
    let mut any = i > int_start;
    let mut frac = 0i32;
    if b.get(i) == Some(&b'.') {
        i += 1;
        let frac_start = i;
        if mant == 0 {
            while b.get(i) == Some(&b'0') {
                i += 1;
            }
        }
        let sig = i;
        i = digits_into(b, i, &mut mant);
        digits += i - sig;
        any |= i > frac_start;
        // Clamped far outside the ±22 of the fast path, so `exp - frac` cannot overflow.
        frac = (i - frac_start).min(1 << 20) as i32;
    }
    if !any || digits > 19 {
        return None;
    }
    let mut exp = 0i32;
    if let Some(&(b'e' | b'E')) = b.get(i) {
        i += 1;
        let eneg = match b.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let start = i;
        while let Some(&c) = b.get(i) {
            if !c.is_ascii_digit() || i - start >= 4 {
                break;
            }
            exp = exp * 10 + i32::from(c - b'0');
            i += 1;
        }
        if i == start {
            return None;
        }
        if eneg {
            exp = -exp;
        }
    }
    if mant > 1 << 53 {
        return None;
    }
    let e = exp - frac;
    let m = mant as f64;
    let v = match e {
        0 => m,
        1..=22 => m * POW10[e as usize],
        -22..=-1 => m / POW10[(-e) as usize],
        _ if mant == 0 => 0.0,
        _ => return None,
    };
    Some((if neg { -v } else { v }, i))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_std_bit_for_bit() {
        let fixed = [
            "0",
            "-0",
            "+0",
            "0.0",
            "-0.000",
            "1",
            "345",
            "-24.93",
            "0.0139",
            "1e-3",
            "1E+3",
            "1.5e300",
            "4.9e-324",
            "123456789012345678",
            "1234567890123456789012",
            "9007199254740993",
            "9007199254740992",
            ".5",
            "5.",
            "-.25",
            "1e22",
            "1e23",
            "1e-22",
            "1e-23",
            "0.1",
            "99999.99999",
            "1.7976931348623157e308",
            "2.2250738585072014e-308",
            "00012.5000",
        ];
        let mut all: Vec<String> = fixed.iter().map(|s| s.to_string()).collect();
        let mut x: u64 = 0x9E3779B97F4A7C15;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for _ in 0..100_000 {
            let r = next();
            let int = r % 100_000;
            let dec = next() % 10u64.pow((r >> 20) as u32 % 9);
            let width = (r >> 24) as usize % 9;
            let sign = if r & (1 << 40) != 0 { "-" } else { "" };
            all.push(format!("{sign}{int}.{dec:0width$}"));
            let e = (next() % 60) as i32 - 30;
            all.push(format!("{sign}{}e{e}", next() % 10_000_000));
            all.push(format!("{}", f64::from_bits(next() >> 2)));
        }
        for s in &all {
            let want: Option<f64> = s.parse().ok();
            let got = parse_f64(s);
            assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "{s}");
        }
        for s in &all {
            // The prefix form on the number followed by a separator gives the same.
            let t = format!("{s};1");
            let want = fast(s.as_bytes()).map(|v| (v.to_bits(), s.len()));
            let got = fast_prefix(t.as_bytes()).map(|(v, n)| (v.to_bits(), n));
            if want.is_some() {
                assert_eq!(got, want, "{s}");
            }
        }
        // Eight bytes at a time and digit by digit agree on every prefix, whatever follows.
        let tails = [
            "",
            ";1",
            "\t16\t0.1",
            " ...",
            "e5",
            "E-3",
            "...",
            ".5",
            "]",
            "\n",
            "x",
            "-",
            "0123456789",
            ".",
            "..",
        ];
        let mut strings: Vec<&str> = all.iter().map(String::as_str).collect();
        for &s in &EDGES {
            strings.push(s);
        }
        for s in strings {
            for tail in tails {
                let t = format!("{s}{tail}{}", " ".repeat(24));
                for from in 0..s.len().min(2) {
                    let b = &t.as_bytes()[from..];
                    let want = digit_by_digit(b).map(|(v, n)| (v.to_bits(), n));
                    let got = fast_prefix(b).map(|(v, n)| (v.to_bits(), n));
                    assert_eq!(got, want, "{:?}", &t[from..]);
                }
            }
        }
        for bad in [
            "", "-", "+", ".", "e5", "1e", "1e+", "1.2.3", "1,5", "0x10", "--1", "1 ",
        ] {
            assert_eq!(parse_f64(bad), bad.parse::<f64>().ok(), "{bad:?}");
        }
    }

    /// Numbers at the edges of the eight-byte path: 7 and 8 digits on either side of the
    /// point, signs, points without digits.
    const EDGES: [&str; 20] = [
        "1234567",
        "12345678",
        "-1234567",
        "+12345678",
        "1234567.1234567",
        "1234567.12345678",
        "12345678.1",
        "0.0000001",
        ".1234567",
        ".12345678",
        "-.5",
        "+.",
        "-",
        "+",
        "-0",
        "0.",
        "7.",
        "9999999.9999999",
        "0000000",
        "00000000",
    ];
}
