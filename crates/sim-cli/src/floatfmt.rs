//! `{:e}` of an f64, byte for byte as `format!("{:e}", x)` writes it, without the formatting
//! machinery: the shortest round-trip digits come from `zmij` (Schubfach, the same shortest and
//! closest digits as the standard library's Grisu/Dragon path) and are laid out as `d.ddde±n`.
//! `trace.csv` writes every value this way (the standard path cost as much as the Test 2
//! simulation itself; `docs/PERFORMANCE.md`).

/// Appends `format!("{x:e}")` to `out`.
pub fn push_lower_exp(out: &mut String, x: f64) {
    // Two shortest candidates can be equally close only when the exact binary value has a short
    // terminating decimal expansion, i.e. for |x| ≳ 10¹⁴ (m·2^e with e ≥ −3); there the standard
    // library rounds the tie up and Schubfach to even, so such values (and non-finite ones, and
    // subnormals) take the standard path. Trace values are far inside [1e-300, 1e10).
    let a = x.abs();
    if !x.is_finite() || (x != 0.0 && !(1e-300..1e10).contains(&a)) {
        out.push_str(&format!("{x:e}"));
        return;
    }
    if x == 0.0 {
        out.push_str(if x.is_sign_negative() { "-0e0" } else { "0e0" });
        return;
    }
    let mut buf = zmij::Buffer::new();
    let s = buf.format_finite(x).as_bytes();
    let (neg, s) = if s[0] == b'-' { (true, &s[1..]) } else { (false, s) };
    let (mant, exp10) = match s.iter().position(|&c| c == b'e' || c == b'E') {
        Some(i) => (&s[..i], parse_exp(&s[i + 1..])),
        None => (s, 0),
    };
    // Digits without the point; `point` = digits before the point.
    let mut digits = [0u8; 40];
    let mut n = 0;
    let mut point = None;
    for &c in mant {
        if c == b'.' {
            point = Some(n);
        } else {
            digits[n] = c;
            n += 1;
        }
    }
    let point = point.unwrap_or(n) as i32;
    let lead = digits[..n].iter().take_while(|&&c| c == b'0').count();
    let mut end = n;
    while end > lead + 1 && digits[end - 1] == b'0' {
        end -= 1;
    }
    let d = &digits[lead..end];
    let e = exp10 + point - 1 - lead as i32;
    // Lay out "-d.ddde-nnn" in a stack buffer and append it once.
    let mut o = [0u8; 48];
    let mut k = 0;
    if neg {
        o[k] = b'-';
        k += 1;
    }
    o[k] = d[0];
    k += 1;
    if d.len() > 1 {
        o[k] = b'.';
        k += 1;
        o[k..k + d.len() - 1].copy_from_slice(&d[1..]);
        k += d.len() - 1;
    }
    o[k] = b'e';
    k += 1;
    if e < 0 {
        o[k] = b'-';
        k += 1;
    }
    let mut u = e.unsigned_abs();
    let mut rev = [0u8; 4];
    let mut r = 0;
    loop {
        rev[r] = b'0' + (u % 10) as u8;
        r += 1;
        u /= 10;
        if u == 0 {
            break;
        }
    }
    for j in (0..r).rev() {
        o[k] = rev[j];
        k += 1;
    }
    out.push_str(core::str::from_utf8(&o[..k]).unwrap_or("NaN"));
}

fn parse_exp(s: &[u8]) -> i32 {
    let (neg, s) = match s.first() {
        Some(b'-') => (true, &s[1..]),
        Some(b'+') => (false, &s[1..]),
        _ => (false, s),
    };
    let v = s.iter().fold(0i32, |a, &c| a * 10 + (c - b'0') as i32);
    if neg { -v } else { v }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(x: f64) {
        let mut s = String::new();
        push_lower_exp(&mut s, x);
        assert_eq!(s, format!("{x:e}"), "{:#x}", x.to_bits());
    }

    #[test]
    fn equals_the_standard_lower_exp_on_edge_cases_and_a_million_random_values() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            10.0,
            100.0,
            0.1,
            1e-7,
            123456.0,
            1e21,
            1e22,
            1e23,
            5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            2.5,
            0.3,
            20e-6,
            399.98737,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            check(x);
        }
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        for i in 0..3_000_000u64 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            // Raw bit patterns, every exponent of the fast path, and values of a trace's magnitudes.
            let x = if i % 3 == 0 {
                f64::from_bits(s)
            } else if i % 3 == 1 {
                // Every binary exponent of the fast path's range [2^-1022, 2^33].
                let e = 1 + (s >> 52) % 0x420;
                f64::from_bits((s & 0x800f_ffff_ffff_ffff) | (e << 52))
            } else {
                ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((s % 13) as i32 - 6)
            };
            check(x);
        }
    }
}
