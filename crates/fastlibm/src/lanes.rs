//! The lane driver shared by the array functions: evaluate a branch-free per-lane formula over
//! fixed-size blocks (one SIMD register each) so that LLVM vectorises it, then redo with libm the
//! few lanes the formula does not reproduce.

/// `fast(x[i])` for every lane, in blocks of `W` lanes (the last partial block padded with `pad`,
/// an input in the fast range); then every lane with `in_range(x[i])` false is replaced by
/// `slow(x[i])`. A lane outside the range computes garbage in the first pass (float operations
/// cannot fault) and is overwritten. Always inlined, so the closures disappear.
#[inline(always)]
pub(crate) fn blocks<T: Copy + Default, const N: usize, const W: usize>(
    x: [T; N],
    pad: T,
    in_range: impl Fn(T) -> bool,
    fast: impl Fn(T) -> T,
    slow: impl Fn(T) -> T,
) -> [T; N] {
    let mut out = [T::default(); N];
    let mut any_slow = false;
    let mut xs = x.chunks_exact(W);
    let mut os = out.chunks_exact_mut(W);
    for (ob, xb) in os.by_ref().zip(xs.by_ref()) {
        for (o, &xi) in ob.iter_mut().zip(xb) {
            any_slow |= !in_range(xi);
            *o = fast(xi);
        }
    }
    let (xr, or) = (xs.remainder(), os.into_remainder());
    if !xr.is_empty() {
        let mut b = [pad; W];
        b[..xr.len()].copy_from_slice(xr);
        for v in b.iter_mut() {
            any_slow |= !in_range(*v);
            *v = fast(*v);
        }
        or.copy_from_slice(&b[..xr.len()]);
    }
    if any_slow {
        for (o, &xi) in out.iter_mut().zip(&x) {
            if !in_range(xi) {
                *o = slow(xi);
            }
        }
    }
    out
}
