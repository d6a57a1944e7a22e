//! Convex-polygon clipping against axis-aligned half-planes and polygon area: the exact
//! overlap of a cube texel's footprint with the probe's texels, in (phi, z = cos theta)
//! coordinates, where area is solid angle (Archimedes: dw = dphi dz) and the probe's
//! texels are axis-aligned rectangles.

/// A convex polygon of up to `N` vertices (the input's plus one per clip at most).
#[derive(Clone, Copy, Debug)]
pub struct Polygon<const N: usize> {
    /// Vertices in order (either orientation).
    pub v: [(f64, f64); N],
    /// Number of vertices in use.
    pub n: usize,
}

impl<const N: usize> Polygon<N> {
    /// The polygon of `points` (at most `N` - 8 of them; the rest are dropped).
    #[must_use]
    pub fn new(points: &[(f64, f64)]) -> Self {
        let mut p = Polygon {
            v: [(0.0, 0.0); N],
            n: points.len().min(N.saturating_sub(8)),
        };
        p.v[..p.n].copy_from_slice(&points[..p.n]);
        p
    }

    /// An empty polygon.
    #[must_use]
    pub fn empty() -> Self {
        Polygon {
            v: [(0.0, 0.0); N],
            n: 0,
        }
    }

    /// Both sides of the line coordinate `axis` = `c` in one pass: (the part <= c, the
    /// part >= c).
    #[must_use]
    pub fn split(&self, axis: usize, c: f64) -> (Polygon<N>, Polygon<N>) {
        let (mut lo, mut hi) = (Self::empty(), Self::empty());
        self.split_into(axis, c, &mut lo, &mut hi);
        (lo, hi)
    }

    /// [`Polygon::split`] into existing polygons (no copies of the vertex arrays).
    pub fn split_into(&self, axis: usize, c: f64, lo: &mut Polygon<N>, hi: &mut Polygon<N>) {
        lo.n = 0;
        hi.n = 0;
        let coord = |p: (f64, f64)| if axis == 0 { p.0 } else { p.1 };
        let push = |poly: &mut Polygon<N>, p: (f64, f64)| {
            if poly.n < N {
                poly.v[poly.n] = p;
                poly.n += 1;
            }
        };
        for k in 0..self.n {
            let (a, b) = (self.v[k], self.v[(k + 1) % self.n]);
            let (ca, cb) = (coord(a), coord(b));
            if ca <= c {
                push(lo, a);
            }
            if ca >= c {
                push(hi, a);
            }
            if (ca < c && cb > c) || (ca > c && cb < c) {
                let t = (c - ca) / (cb - ca);
                let p = if axis == 0 {
                    (c, a.1 + t * (b.1 - a.1))
                } else {
                    (a.0 + t * (b.0 - a.0), c)
                };
                push(lo, p);
                push(hi, p);
            }
        }
    }

    /// The part with coordinate `axis` (0: first, 1: second) `>= c` (`keep_above`) or
    /// `<= c` (Sutherland-Hodgman against one line).
    #[must_use]
    pub fn clip(&self, axis: usize, c: f64, keep_above: bool) -> Polygon<N> {
        let mut out = Polygon {
            v: [(0.0, 0.0); N],
            n: 0,
        };
        let coord = |p: (f64, f64)| if axis == 0 { p.0 } else { p.1 };
        let inside = |p: (f64, f64)| {
            if keep_above {
                coord(p) >= c
            } else {
                coord(p) <= c
            }
        };
        for k in 0..self.n {
            let (a, b) = (self.v[k], self.v[(k + 1) % self.n]);
            let (ia, ib) = (inside(a), inside(b));
            if ia && out.n < N {
                out.v[out.n] = a;
                out.n += 1;
            }
            if ia != ib && out.n < N {
                let t = (c - coord(a)) / (coord(b) - coord(a));
                let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
                out.v[out.n] = if axis == 0 { (c, p.1) } else { (p.0, c) };
                out.n += 1;
            }
        }
        out
    }

    /// Unsigned area (shoelace).
    #[must_use]
    pub fn area(&self) -> f64 {
        let mut s = 0.0;
        for k in 0..self.n {
            let (a, b) = (self.v[k], self.v[(k + 1) % self.n]);
            s += a.0 * b.1 - b.0 * a.1;
        }
        0.5 * s.abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_a_square_into_cells_keeps_its_area() {
        // A diamond of area 2, clipped into a 4 x 4 grid of unit cells over [-2, 2]^2.
        let d = Polygon::<16>::new(&[(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)]);
        assert!((d.area() - 2.0).abs() < 1e-15);
        let mut total = 0.0;
        for x in -2..2 {
            let strip = d
                .clip(0, f64::from(x), true)
                .clip(0, f64::from(x + 1), false);
            for y in -2..2 {
                let cell = strip
                    .clip(1, f64::from(y), true)
                    .clip(1, f64::from(y + 1), false);
                let a = cell.area();
                // Each of the four inner cells holds a right triangle of area 1/2.
                if (-1..1).contains(&x) && (-1..1).contains(&y) {
                    assert!((a - 0.5).abs() < 1e-15, "{x} {y} {a}");
                } else {
                    assert_eq!(a, 0.0);
                }
                total += a;
            }
        }
        assert!((total - 2.0).abs() < 1e-15);
        // Splitting walks the same cells.
        let mut total = 0.0;
        let mut rest = d;
        for x in -1..=2 {
            let (strip, right) = rest.split(0, f64::from(x));
            rest = right;
            let mut col = strip;
            for y in -1..=2 {
                let (cell, above) = col.split(1, f64::from(y));
                col = above;
                total += cell.area();
            }
        }
        assert!((total - 2.0).abs() < 1e-15);
    }
}
