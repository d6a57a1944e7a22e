//! The probe's validation passes ([`Equirect::non_finite`], [`Equirect::sanitize`],
//! [`Equirect::clamp_negatives`]), in the storage's own type and side by side.

use super::{Equirect, ProbeTexels};
use half::f16;
use rayon::prelude::*;

impl Equirect {
    /// Texels with a NaN or infinite channel: their count and the first one's index
    /// (RGBE holds only finite values).
    #[must_use]
    pub fn non_finite(&self) -> (u64, Option<usize>) {
        match &self.texels {
            ProbeTexels::Rgbe(_) => (0, None),
            ProbeTexels::Half(v) => count_non_finite(v, f16::to_f32),
            ProbeTexels::F32(v) => count_non_finite(v, |c| c),
        }
    }

    /// Replaces non-finite channel values in place: NaN and -Inf by 0, +Inf by the
    /// largest finite channel value of the probe (0 if none is positive). Returns how
    /// many channel values it replaced. Done in the storage's type, with the same
    /// result as on f32 texels (RGBE holds no non-finite value).
    pub fn sanitize(&mut self) -> u64 {
        match &mut self.texels {
            ProbeTexels::Rgbe(_) => 0,
            ProbeTexels::Half(v) => replace_non_finite(v, f16::to_f32, f16::from_f32),
            ProbeTexels::F32(v) => replace_non_finite(v, |c| c, |c| c),
        }
    }

    /// Sets channel values below 0 to 0 in place and returns how many (RGBE holds no
    /// negative value).
    pub fn clamp_negatives(&mut self) -> u64 {
        match &mut self.texels {
            ProbeTexels::Rgbe(_) => 0,
            ProbeTexels::Half(v) => clamp_below_zero(v, f16::to_f32, f16::from_f32),
            ProbeTexels::F32(v) => clamp_below_zero(v, |c| c, |c| c),
        }
    }
}

/// Replaces the non-finite channels of `texels` (NaN and -Inf by 0, +Inf by the largest
/// finite channel value, at least 0) and returns how many, in the storage's own type:
/// every f16 value is exact in f32, so the result equals the f32 path's.
fn replace_non_finite<T: Copy>(
    texels: &mut [[T; 3]],
    get: impl Fn(T) -> f32,
    put: impl Fn(f32) -> T,
) -> u64 {
    let max_finite = texels
        .iter()
        .flatten()
        .map(|&c| get(c))
        .filter(|c| c.is_finite())
        .fold(0.0f32, f32::max);
    let mut n = 0;
    for c in texels.iter_mut().flatten() {
        let v = get(*c);
        if !v.is_finite() {
            n += 1;
            *c = put(if v == f32::INFINITY { max_finite } else { 0.0 });
        }
    }
    n
}

/// Texels of a pass side by side (a count and a first index are the same for any
/// thread count).
const PASS_TEXELS: usize = 1 << 16;

/// The texels with a non-finite channel: how many, and the first one's index.
fn count_non_finite<T: Copy + Sync>(
    texels: &[[T; 3]],
    get: impl Fn(T) -> f32 + Sync,
) -> (u64, Option<usize>) {
    texels
        .par_chunks(PASS_TEXELS)
        .enumerate()
        .map(|(k, chunk)| {
            let bad = |t: &[T; 3]| t.iter().any(|&c| !get(c).is_finite());
            let first = chunk.iter().position(bad).map(|i| k * PASS_TEXELS + i);
            (chunk.iter().filter(|t| bad(t)).count() as u64, first)
        })
        .reduce(|| (0, None), |a, b| (a.0 + b.0, a.1.or(b.1)))
}

/// Sets the channels of `texels` below 0 to 0 (-0 stays) and returns how many.
fn clamp_below_zero<T: Copy + Send>(
    texels: &mut [[T; 3]],
    get: impl Fn(T) -> f32 + Sync,
    put: impl Fn(f32) -> T + Sync,
) -> u64 {
    texels
        .par_chunks_mut(PASS_TEXELS)
        .map(|chunk| {
            let mut n = 0;
            for c in chunk.iter_mut().flatten() {
                if get(*c) < 0.0 {
                    n += 1;
                    *c = put(0.0);
                }
            }
            n
        })
        .sum()
}
