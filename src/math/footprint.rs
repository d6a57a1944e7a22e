//! The exact overlap of a cube texel's footprint with the equirect probe's texels,
//! its edges followed as the great-circle arcs they are ([`exact_overlaps`]).
//!
//! In (phi, z = cos theta) solid angle is area and a probe texel is a rectangle. A
//! great circle with unit normal m (m_y != 0) meets the meridian at phi where
//! A sin theta + m_y cos theta = 0, A = m . (cos phi, 0, sin phi) = R cos(phi - phi_m),
//! so it is the curve z(phi) = -sgn(m_y) A / sqrt(m_y^2 + A^2), whose integral is closed:
//! Integral z dphi = -sgn(m_y) asin(R sin(phi - phi_m)) (|m| = 1). By Green's theorem
//! the area of the footprint within a column and a row band [lo, hi] is minus the sum
//! over its edges of Integral (clamp(z, lo, hi) - lo) dphi, and clamp(z) - lo =
//! max(z - lo, 0) - max(z - hi, 0): each cell is the difference of one edge sum
//! S(y) = sum_e Integral max(z_e - y, 0) dphi at its two row boundaries, each piece
//! between the points where z_e = y (closed form too) integrated exactly. No chords: the
//! result is exact up to rounding, at the poles too, where phi degenerates: a corner at
//! a pole is the segment z = +-1 between its edges' azimuths, and a footprint around a
//! pole is closed by z = +-1 over the whole circle.

use glam::DVec3;
use std::f64::consts::PI;

/// One side of the footprint as a curve z(phi) over an azimuth interval.
#[derive(Clone, Copy, Debug)]
enum Side {
    /// A great-circle arc: z(phi) = -s R cos(phi - phi_m) / sqrt(m_y^2 + R^2 cos^2).
    Arc {
        s: f64,
        r: f64,
        my: f64,
        phi_m: f64,
        /// Azimuth at the start and at the end (unwrapped: the arc is continuous).
        from: f64,
        to: f64,
    },
    /// z = `z` from `from` to `to` (a pole).
    Flat { z: f64, from: f64, to: f64 },
}

impl Side {
    fn range(&self) -> (f64, f64) {
        let (a, b) = match *self {
            Side::Arc { from, to, .. } | Side::Flat { from, to, .. } => (from, to),
        };
        (a.min(b), a.max(b))
    }

    fn z(&self, phi: f64) -> f64 {
        match *self {
            Side::Arc {
                s, r, my, phi_m, ..
            } => {
                let a = r * (phi - phi_m).cos();
                -s * a / (my * my + a * a).sqrt()
            }
            Side::Flat { z, .. } => z,
        }
    }

    /// Integral of z(phi) dphi from `a` to `b`.
    fn integral(&self, a: f64, b: f64) -> f64 {
        match *self {
            Side::Arc { s, r, phi_m, .. } => {
                let f = |p: f64| (r * (p - phi_m).sin()).clamp(-1.0, 1.0).asin();
                -s * (f(b) - f(a))
            }
            Side::Flat { z, .. } => z * (b - a),
        }
    }

    /// The azimuths (any period) where z(phi) = y, sorted, within (lo, hi).
    fn crossings(&self, y: f64, lo: f64, hi: f64, out: &mut Vec<f64>) {
        let Side::Arc {
            s, r, my, phi_m, ..
        } = *self
        else {
            return;
        };
        // -s A / sqrt(m_y^2 + A^2) = y  <=>  A = -s y |m_y| / sqrt(1 - y^2).
        let rest = 1.0 - y * y;
        if rest <= 0.0 || r <= 0.0 {
            return;
        }
        let c = -s * y * my.abs() / (rest.sqrt() * r);
        if c.abs() > 1.0 {
            return;
        }
        let psi = c.acos();
        for base in [phi_m + psi, phi_m - psi] {
            // Every period copy within (lo, hi).
            let mut p = base + 2.0 * PI * ((lo - base) / (2.0 * PI)).ceil();
            while p < hi {
                if p > lo {
                    out.push(p);
                }
                p += 2.0 * PI;
            }
        }
    }

    /// An antiderivative of z(phi) (the integral of z from some fixed point).
    fn antiderivative(&self, p: f64) -> f64 {
        match *self {
            Side::Arc { s, r, phi_m, .. } => -s * (r * (p - phi_m).sin()).clamp(-1.0, 1.0).asin(),
            Side::Flat { z, .. } => z * p,
        }
    }

    /// +1 where the side runs towards larger phi, else -1.
    fn direction(&self) -> f64 {
        match *self {
            Side::Arc { from, to, .. } | Side::Flat { from, to, .. } => {
                if to >= from {
                    1.0
                } else {
                    -1.0
                }
            }
        }
    }
}

/// The (phi, z) of a direction (phi in (-pi, pi]).
fn phi_z(d: DVec3) -> (f64, f64) {
    (d.z.atan2(d.x), d.y / d.length())
}

/// Wraps an azimuth difference into (-pi, pi].
fn wrap(d: f64) -> f64 {
    let mut d = d % (2.0 * PI);
    if d > PI {
        d -= 2.0 * PI;
    } else if d <= -PI {
        d += 2.0 * PI;
    }
    d
}

/// The footprint of the spherical quadrilateral with corners `c` (unit, in order) as
/// sides in (phi, z), unwrapped from the first corner's azimuth.
fn sides(c: &[DVec3; 4]) -> Vec<Side> {
    // Within this of a pole a corner's azimuth is undefined: it takes its edges'.
    const POLE: f64 = 1e-12;
    let at_pole = |d: DVec3| d.x.hypot(d.z) <= POLE * d.length();
    let mut out = Vec::with_capacity(6);
    // The azimuth reached so far (unwrapped); None until the first defined one.
    let mut phi: Option<f64> = None;
    let mut first: Option<f64> = None;
    for k in 0..4 {
        let (p, q) = (c[k], c[(k + 1) % 4]);
        let m = p.cross(q);
        let len = m.length();
        if len == 0.0 {
            continue;
        }
        let m = m / len;
        // The edge's azimuths at its ends: a pole corner takes the other end's meridian
        // (the edge is then a meridian arc).
        let (pp, qq) = (phi_z(p).0, phi_z(q).0);
        let (pp, qq) = match (at_pole(p), at_pole(q)) {
            (true, false) => (qq, qq),
            (false, true) => (pp, pp),
            (true, true) => continue,
            _ => (pp, qq),
        };
        // Unwrapped start: continue from where the last side ended, via a pole segment
        // when the azimuth jumps there (a corner at a pole).
        let start = match phi {
            None => pp,
            Some(prev) => {
                let start = prev + wrap(pp - prev);
                if (start - prev).abs() > 1e-15 && at_pole(p) {
                    out.push(Side::Flat {
                        z: p.y.signum(),
                        from: prev,
                        to: start,
                    });
                }
                start
            }
        };
        if first.is_none() {
            first = Some(start);
        }
        let end = start + wrap(qq - pp);
        let r = m.x.hypot(m.z);
        if m.y.abs() > 1e-14 && (end - start).abs() > 0.0 {
            out.push(Side::Arc {
                s: m.y.signum(),
                r,
                my: m.y,
                phi_m: m.z.atan2(m.x),
                from: start,
                to: end,
            });
        }
        phi = Some(end);
    }
    // Back at the first corner: a jump there (a pole corner) or a full turn (a pole
    // inside) is closed along the pole.
    if let (Some(first), Some(last)) = (first, phi) {
        let back = first - last;
        let turn = (back / (2.0 * PI)).round() * 2.0 * PI;
        let pole_z = if c.iter().map(|d| d.y).sum::<f64>() >= 0.0 {
            1.0
        } else {
            -1.0
        };
        let corner_jump = back - turn;
        if corner_jump.abs() > 1e-15 {
            out.push(Side::Flat {
                z: pole_z,
                from: last,
                to: last + corner_jump,
            });
        }
        if turn != 0.0 {
            out.push(Side::Flat {
                z: pole_z,
                from: last + corner_jump,
                to: last + corner_jump + turn,
            });
        }
    }
    out
}

/// The azimuth range (unwrapped) and the probe rows `[r0, r1]` the sides reach.
fn span_of(sides: &[Side], h: u32) -> ([f64; 2], [i64; 2]) {
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    let (mut z_lo, mut z_hi) = (f64::MAX, f64::MIN);
    for s in sides {
        let (a, b) = s.range();
        lo = lo.min(a);
        hi = hi.max(b);
        // z's extremes on a side: its ends and the arc's turning points.
        let mut zs = vec![s.z(a), s.z(b)];
        if let Side::Arc { phi_m, .. } = *s {
            for base in [phi_m, phi_m + PI] {
                let p = base + 2.0 * PI * ((a - base) / (2.0 * PI)).ceil();
                if p < b {
                    zs.push(s.z(p));
                }
            }
        }
        for z in zs {
            z_lo = z_lo.min(z);
            z_hi = z_hi.max(z);
        }
    }
    let row = |z: f64| {
        let y = (z.clamp(-1.0, 1.0).acos() / PI * f64::from(h)).floor() as i64;
        y.clamp(0, i64::from(h) - 1)
    };
    let (r0, r1) = (row(z_hi), row(z_lo));
    ([lo, hi], [r0, r1])
}

/// Every overlap of the spherical quadrilateral with corners `corners` (unit, in order
/// around it, either orientation: a cube texel's footprint) with the texels of a
/// `w` x `h` equirect probe whose row boundaries have z = `row_z[r]` = cos(pi r / h):
/// calls `add(x, y, solid angle)` for each, exactly (up to rounding).
pub fn exact_overlaps(
    corners: &[DVec3; 4],
    w: u32,
    row_z: &[f64],
    mut add: impl FnMut(u32, u32, f64),
) {
    let h = row_z.len() as u32 - 1;
    let sides = sides(corners);
    if sides.is_empty() {
        return;
    }
    // The orientation: the signed area is minus the sum of the sides' Integral z dphi
    // (the curve is closed in phi), positive counter-clockwise.
    let signed: f64 = sides
        .iter()
        .map(|s| {
            let (a, b) = s.range();
            let i = s.integral(a, b);
            match *s {
                Side::Arc { from, to, .. } | Side::Flat { from, to, .. } if to < from => i,
                _ => -i,
            }
        })
        .sum();
    let orient = if signed < 0.0 { -1.0 } else { 1.0 };
    let ([lo, hi], [r0, r1]) = span_of(&sides, h);
    let dphi = 2.0 * PI / f64::from(w);
    let col = |p: f64| ((p + PI) / dphi).floor() as i64;
    let rows = (r1 - r0 + 2) as usize;
    // Per side and row boundary y: the running integral G(phi) of max(z - y, 0) from the
    // side's start of range, from its pieces between the crossings of y.
    let runs: Vec<Vec<Running>> = sides
        .iter()
        .map(|side| {
            (0..rows)
                .map(|k| Running::new(side, row_z[(r0 + k as i64) as usize]))
                .collect()
        })
        .collect();
    let mut s_at = vec![0.0f64; rows];
    // G at the column's left boundary, per side and row boundary (the right one of the
    // column before: each side's F is evaluated once per column boundary).
    let mut left: Vec<Vec<f64>> = sides.iter().map(|_| vec![0.0; rows]).collect();
    for (si, side) in sides.iter().enumerate() {
        let (p, _) = side.range();
        let a = (col(lo) as f64 * dphi - PI).max(lo).max(p);
        let f = side.antiderivative(a);
        for (k, g) in left[si].iter_mut().enumerate() {
            *g = runs[si][k].at(a, f);
        }
    }
    for c in col(lo)..=col(hi) {
        let b = ((c + 1) as f64 * dphi - PI).min(hi);
        s_at.fill(0.0);
        for (si, side) in sides.iter().enumerate() {
            let (p, q) = side.range();
            let bb = b.clamp(p, q);
            let f = side.antiderivative(bb);
            let sign = side.direction();
            for k in 0..rows {
                let g = runs[si][k].at(bb, f);
                s_at[k] += sign * (g - left[si][k]);
                left[si][k] = g;
            }
        }
        let x = c.rem_euclid(i64::from(w)) as u32;
        for r in r0..=r1 {
            let k = (r - r0) as usize;
            // Row r spans z in [row_z[r + 1], row_z[r]]: S(lo) - S(hi), negated.
            let area = orient * (s_at[k] - s_at[k + 1]);
            if area != 0.0 {
                add(x, r as u32, area);
            }
        }
    }
}

/// The running integral of max(z(phi) - y, 0) along a side, from the start of its
/// range: the pieces between the points where z = y, each with G at its start.
struct Running {
    /// Piece starts (the range's start, then the crossings), at most 4.
    at: [f64; 4],
    /// The antiderivative there.
    f: [f64; 4],
    /// G there.
    g: [f64; 4],
    /// Whether z > y on the piece.
    above: [bool; 4],
    n: usize,
    y: f64,
}

impl Running {
    fn new(side: &Side, y: f64) -> Self {
        let (p, q) = side.range();
        let mut cuts = vec![p];
        side.crossings(y, p, q, &mut cuts);
        cuts.push(q);
        cuts.sort_by(f64::total_cmp);
        let mut r = Running {
            at: [0.0; 4],
            f: [0.0; 4],
            g: [0.0; 4],
            above: [false; 4],
            n: 0,
            y,
        };
        let mut g = 0.0;
        for w in cuts.windows(2).take(4) {
            let (a, b) = (w[0], w[1]);
            let (fa, fb) = (side.antiderivative(a), side.antiderivative(b));
            let above = b > a && side.z(0.5 * (a + b)) > y;
            r.at[r.n] = a;
            r.f[r.n] = fa;
            r.g[r.n] = g;
            r.above[r.n] = above;
            r.n += 1;
            if above {
                g += fb - fa - y * (b - a);
            }
        }
        r
    }

    /// G(phi), given the antiderivative `f` at `phi` (within the range).
    fn at(&self, phi: f64, f: f64) -> f64 {
        let i = self.at[..self.n]
            .iter()
            .rposition(|&a| a <= phi)
            .unwrap_or(0);
        if self.n == 0 {
            return 0.0;
        }
        if self.above[i] {
            self.g[i] + (f - self.f[i]) - self.y * (phi - self.at[i])
        } else {
            self.g[i]
        }
    }
}

/// A bound on the area a cube texel's footprint misplaces when each of its edges is
/// followed as `segments` chords in (phi, z) instead of the arc, over the texel's solid
/// angle: per chord the parabolic segment between chord and arc, 2/3 x chord x sagitta
/// (the sagitta from the arc's midpoint), times 1.5 for the arc not being a parabola.
#[must_use]
pub fn chord_error(
    face: crate::math::direction::CubeFace,
    i: u32,
    j: u32,
    n: u32,
    segments: u32,
) -> f64 {
    let tc = |k: f64| 2.0 * k / f64::from(n) - 1.0;
    let (i, j) = (f64::from(i), f64::from(j));
    let corners = [(i, j), (i + 1.0, j), (i + 1.0, j + 1.0), (i, j + 1.0)];
    let k = segments.max(1);
    let mut area = 0.0;
    for e in 0..4 {
        let (a, b) = (corners[e], corners[(e + 1) % 4]);
        for s in 0..k {
            let t0 = f64::from(s) / f64::from(k);
            let t1 = f64::from(s + 1) / f64::from(k);
            let at = |t: f64| {
                face.direction(tc(a.0 + t * (b.0 - a.0)), tc(a.1 + t * (b.1 - a.1)))
                    .normalize()
            };
            let (p, q) = (at(t0), at(t1));
            let m = (p + q).normalize();
            let (pp, pz) = phi_z(p);
            let unwrap = |d: DVec3| {
                let (f, z) = phi_z(d);
                (pp + wrap(f - pp), z)
            };
            let (qp, qz) = unwrap(q);
            let (mp, mz) = unwrap(m);
            let (cx, cy) = (qp - pp, qz - pz);
            let (sx, sy) = (mp - 0.5 * (pp + qp), mz - 0.5 * (pz + qz));
            area += 2.0 / 3.0 * (cx * sy - cy * sx).abs();
        }
    }
    let omega =
        crate::math::solid_angle::cube_rect_solid_angle(tc(i), tc(i + 1.0), tc(j), tc(j + 1.0));
    1.5 * area / omega
}

/// [`chord_error`] with one chord per edge for every texel of a face of size `n`, by the
/// symmetries of the faces: the four side faces are turns of +X about y (the same shapes
/// in (phi, z), shifted in phi), -Y mirrors +Y, and each face is symmetric in i and in
/// j. Cached per size (a batch of bakes builds it once).
#[must_use]
pub fn chord_errors(n: u32) -> std::sync::Arc<ChordErrors> {
    use std::collections::HashMap;
    use std::sync::{Arc, Mutex, OnceLock};
    static CACHE: OnceLock<Mutex<HashMap<u32, Arc<ChordErrors>>>> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(t) = cache
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .get(&n)
    {
        return Arc::clone(t);
    }
    use rayon::prelude::*;
    let q = n.div_ceil(2);
    let table = |face| -> Vec<f64> {
        (0..q * q)
            .into_par_iter()
            .map(|k| chord_error(face, k % q, k / q, n, 1))
            .collect()
    };
    use crate::math::direction::CubeFace;
    let t = Arc::new(ChordErrors {
        n,
        side: table(CubeFace::PosX),
        top: table(CubeFace::PosY),
    });
    cache
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .insert(n, Arc::clone(&t));
    t
}

/// [`chord_errors`]' table: one quarter of a side face and of a polar face.
#[derive(Debug)]
pub struct ChordErrors {
    n: u32,
    side: Vec<f64>,
    top: Vec<f64>,
}

impl ChordErrors {
    /// The bound for texel (`i`, `j`) of `face`.
    #[must_use]
    pub fn get(&self, face: crate::math::direction::CubeFace, i: u32, j: u32) -> f64 {
        use crate::math::direction::CubeFace;
        let q = self.n.div_ceil(2);
        let fold = |k: u32| if k < q { k } else { self.n - 1 - k };
        let (i, j) = (fold(i), fold(j));
        match face {
            CubeFace::PosY | CubeFace::NegY => self.top[(j * q + i) as usize],
            _ => self.side[(j * q + i) as usize],
        }
    }
}

#[cfg(test)]
mod tests;
