//! `{:e}` of an f64, byte for byte as `format!("{:e}", x)` writes it, appended to a byte buffer
//! (no UTF-8 checks) without the formatting machinery: the shortest round-trip digits come from
//! `zmij` (Schubfach, the same shortest and closest digits as the standard library's Grisu/Dragon
//! path) and are laid out as `d.ddde±n`.
//! `trace.csv` writes every value this way (the standard path cost as much as the Test 2
//! simulation itself; `docs/PERFORMANCE.md`).

/// Appends the bytes of `format!("{x:e}")` to `out`.
pub fn push_lower_exp(out: &mut Vec<u8>, x: f64) {
    // Two shortest candidates can be equally close only when the exact binary value has a short
    // terminating decimal expansion, i.e. for |x| ≳ 10¹⁴ (m·2^e with e ≥ −3); there the standard
    // library rounds the tie up and Schubfach to even, so such values (and non-finite ones, and
    // subnormals) take the standard path. Trace values are far inside [1e-300, 1e10).
    let a = x.abs();
    if !x.is_finite() || (x != 0.0 && !(1e-300..1e10).contains(&a)) {
        use std::io::Write;
        // Writing into a `Vec` cannot fail.
        let _ = write!(out, "{x:e}");
        return;
    }
    if x == 0.0 {
        out.extend_from_slice(if x.is_sign_negative() { b"-0e0" } else { b"0e0" });
        return;
    }
    let mut buf = zmij::Buffer::new();
    let s = buf.format_finite(x).as_bytes();
    // "-d.ddde-nnn" is laid out in a stack buffer and appended once.
    let mut o = [0u8; 48];
    let mut k = 0;
    let s = match s.split_first() {
        Some((b'-', rest)) => {
            o[0] = b'-';
            k = 1;
            rest
        }
        _ => s,
    };
    // zmij writes `d[.ddd]e±n` outside its fixed range, and inside it `iii.fff` (`0.000ddd`
    // below 1, `ddd00.0` for whole numbers); the significant digits are the leading digit, the
    // rest (`r1` then `r2`, trailing zeros dropped) and the decimal exponent `e`.
    // The exponent, when there is one, is the last 3 to 5 bytes (`e+7`, `e-300`).
    let tail = s.len().saturating_sub(5);
    let e_at = s[tail..].iter().position(|&c| c == b'e').map(|j| tail + j);
    let (lead, r1, r2, e): (u8, &[u8], &[u8], i32) = match e_at {
        Some(i) => {
            let m = &s[..i];
            (m[0], m.get(2..).unwrap_or(&[]), &[], parse_exp(&s[i + 1..]))
        }
        None => {
            let p = s.iter().position(|&c| c == b'.').unwrap_or(s.len());
            let (int, frac) = (&s[..p], s.get(p + 1..).unwrap_or(&[]));
            if int == b"0" {
                let z = frac.iter().take_while(|&&c| c == b'0').count();
                (frac[z], &frac[z + 1..], &[], -(z as i32) - 1)
            } else if frac.iter().all(|&c| c == b'0') {
                let end = int.iter().rposition(|&c| c != b'0').map_or(1, |j| j + 1);
                (int[0], &int[1..end], &[], p as i32 - 1)
            } else {
                (int[0], &int[1..], frac, p as i32 - 1)
            }
        }
    };
    o[k] = lead;
    k += 1;
    if !r1.is_empty() || !r2.is_empty() {
        o[k] = b'.';
        k += 1;
        o[k..k + r1.len()].copy_from_slice(r1);
        k += r1.len();
        o[k..k + r2.len()].copy_from_slice(r2);
        k += r2.len();
    }
    o[k] = b'e';
    k += 1;
    if e < 0 {
        o[k] = b'-';
        k += 1;
    }
    let u = e.unsigned_abs();
    if u >= 100 {
        o[k] = b'0' + (u / 100) as u8;
        k += 1;
    }
    if u >= 10 {
        o[k] = b'0' + (u / 10 % 10) as u8;
        k += 1;
    }
    o[k] = b'0' + (u % 10) as u8;
    k += 1;
    out.extend_from_slice(&o[..k]);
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
        let mut s = Vec::new();
        push_lower_exp(&mut s, x);
        assert_eq!(String::from_utf8_lossy(&s), format!("{x:e}"), "{:#x}", x.to_bits());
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
