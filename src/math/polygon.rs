//! The exact overlap of a polygon with the cells of a rectilinear grid, from its edges
//! ([`grid_overlaps`]): a cube texel's footprint against the probe's texels, in
//! (phi, z = cos theta) coordinates, where area is solid angle (Archimedes:
//! dw = dphi dz) and the probe's texels are axis-aligned rectangles. Clipping against
//! half-planes (`Polygon`, the method it replaced, and the twin of `resample.wgsl`'s
//! peel) is kept for the tests, as the independent reference.

/// Twice the signed area of the polygon `v` (shoelace): positive counter-clockwise.
#[must_use]
pub fn twice_signed_area(v: &[(f64, f64)]) -> f64 {
    let n = v.len();
    let mut s = 0.0;
    for k in 0..n {
        let (a, b) = (v[k], v[(k + 1) % n]);
        s += a.0 * b.1 - b.0 * a.1;
    }
    s
}

/// A convex polygon of up to `N` vertices (the input's plus one per clip at most).
#[cfg(test)]
#[derive(Clone, Copy, Debug)]
pub struct Polygon<const N: usize> {
    /// Vertices in order (either orientation).
    pub v: [(f64, f64); N],
    /// Number of vertices in use.
    pub n: usize,
}

#[cfg(test)]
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
        0.5 * twice_signed_area(&self.v[..self.n]).abs()
    }
}

/// Where a column's piece of an edge lies, for [`grid_overlaps`]: x from `xl` to `xr`
/// (`xl < xr`), y linear from `yl` to `yr`, `dir` +1 where the edge runs towards +x.
#[derive(Clone, Copy)]
struct Piece {
    xl: f64,
    xr: f64,
    yl: f64,
    yr: f64,
    dir: f64,
}

impl Piece {
    /// The area between the piece and the level `c` where the piece is above it,
    /// `A(c) = integral of max(y(x) - c, 0) dx`: the trapezoid below the lower end, the
    /// triangle above it, nothing above the upper end (no division by a small slope).
    fn above(&self, c: f64) -> f64 {
        let (lo, hi) = if self.yl < self.yr {
            (self.yl, self.yr)
        } else {
            (self.yr, self.yl)
        };
        let len = self.xr - self.xl;
        if c <= lo {
            len * (0.5 * (self.yl + self.yr) - c)
        } else if c >= hi {
            0.0
        } else {
            len * (hi - c) * (hi - c) / (2.0 * (hi - lo))
        }
    }
}

/// The overlap of the simple polygon `v` (either orientation, at most `M` vertices) with
/// every cell of a rectilinear grid it reaches, from its edges alone: `add(column, row,
/// area)` per cell with positive overlap.
///
/// Columns `c0..=c1` span x in `[col_x(c), col_x(c + 1)]` (increasing); row `r` spans y
/// in `[row_y(r + 1), row_y(r)]` (decreasing in r); rows `r0..=r1` hold the polygon.
///
/// Green's theorem per column: the overlap of the polygon with the band y in [lo, hi]
/// is minus (for a counter-clockwise polygon) the sum over its edges of the signed
/// integral of clamp(y_e(x), lo, hi) - lo along the edge's x, and clamp(y) - lo =
/// max(y - lo, 0) - max(y - hi, 0). So each cell is a difference of one sum
/// `S(y) = sum_e dir_e A_e(y)` at the row boundaries: O(edges) per cell boundary, no
/// clipped vertex lists (the peel by `Polygon::split_into`, kept for the tests, gives
/// the same areas). A polygon inside one cell is added whole.
pub fn grid_overlaps<const M: usize>(
    v: &[(f64, f64)],
    (c0, c1): (i64, i64),
    (r0, r1): (i64, i64),
    col_x: impl Fn(i64) -> f64,
    row_y: impl Fn(i64) -> f64,
    mut add: impl FnMut(i64, i64, f64),
) {
    let n = v.len().min(M);
    let twice_area = twice_signed_area(&v[..n]);
    if c0 == c1 && r0 == r1 {
        // Inside one cell (a cube finer than the probe): its whole area there.
        let area = 0.5 * twice_area.abs();
        if area > 0.0 {
            add(c0, r0, area);
        }
        return;
    }
    let orient = if twice_area >= 0.0 { -1.0 } else { 1.0 };
    let mut pieces = [Piece {
        xl: 0.0,
        xr: 0.0,
        yl: 0.0,
        yr: 0.0,
        dir: 0.0,
    }; M];
    for c in c0..=c1 {
        let (x0, x1) = (col_x(c), col_x(c + 1));
        let mut m = 0;
        let (mut y_lo, mut y_hi) = (f64::MAX, f64::MIN);
        for k in 0..n {
            let (a, b) = (v[k], v[(k + 1) % n]);
            let (ea, eb) = if a.0 < b.0 { (a, b) } else { (b, a) };
            let (xl, xr) = (ea.0.max(x0), eb.0.min(x1));
            if xr <= xl {
                continue;
            }
            let slope = (eb.1 - ea.1) / (eb.0 - ea.0);
            let (yl, yr) = (ea.1 + (xl - ea.0) * slope, ea.1 + (xr - ea.0) * slope);
            y_lo = y_lo.min(yl.min(yr));
            y_hi = y_hi.max(yl.max(yr));
            pieces[m] = Piece {
                xl,
                xr,
                yl,
                yr,
                dir: if a.0 < b.0 { 1.0 } else { -1.0 },
            };
            m += 1;
        }
        if m < 2 {
            continue;
        }
        let s = |y: f64| -> f64 { pieces[..m].iter().map(|p| p.dir * p.above(y)).sum() };
        // The column's rows, within the polygon's: a short walk (no inverse of row_y).
        let mut top = r0;
        while top < r1 && row_y(top + 1) > y_hi {
            top += 1;
        }
        let mut bottom = top;
        while bottom < r1 && row_y(bottom + 1) > y_lo {
            bottom += 1;
        }
        let mut s_top = s(row_y(top));
        for r in top..=bottom {
            let s_bottom = s(row_y(r + 1));
            let area = orient * (s_bottom - s_top);
            if area > 0.0 {
                add(c, r, area);
            }
            s_top = s_bottom;
        }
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
    /// The edge sums give the same cell areas as peeling the polygon cell by cell, for
    /// random convex and non-convex polygons on an irregular grid.
    #[test]
    fn grid_overlaps_agree_with_clipping() {
        let mut rng = crate::math::sequence::SplitMix64::new(7);
        let xs: Vec<f64> = (0..=12)
            .map(|k| f64::from(k) * 0.37 - 2.0 + 0.05 * f64::from(k % 3))
            .collect();
        let ys: Vec<f64> = (0..=12)
            .map(|k| 2.0 - f64::from(k) * 0.33 - 0.04 * f64::from(k % 2))
            .collect();
        for case in 0..200 {
            // A star-shaped polygon around a random centre (convex when the radii agree).
            let k = 3 + case % 9;
            let (cx, cy) = (rng.next_f64() - 0.5, rng.next_f64() - 0.5);
            let convex = case % 2 == 0;
            let mut v: Vec<(f64, f64)> = (0..k)
                .map(|i| {
                    let t = std::f64::consts::TAU * (f64::from(i as u32) + 0.3 * rng.next_f64())
                        / k as f64;
                    let r = if convex { 1.2 } else { 0.4 + rng.next_f64() };
                    (cx + r * t.cos(), cy + r * t.sin())
                })
                .collect();
            if case % 4 == 1 {
                v.reverse();
            }
            let col_of = |x: f64| xs.iter().rposition(|&b| b <= x).unwrap_or(0) as i64;
            let row_of = |y: f64| (ys.iter().rposition(|&b| b >= y).unwrap_or(0) as i64).min(11);
            let mut got = vec![0.0; 144];
            let (lo, hi) = v
                .iter()
                .fold((f64::MAX, f64::MIN), |(l, h), p| (l.min(p.0), h.max(p.0)));
            let (ylo, yhi) = v
                .iter()
                .fold((f64::MAX, f64::MIN), |(l, h), p| (l.min(p.1), h.max(p.1)));
            grid_overlaps::<16>(
                &v,
                (col_of(lo), col_of(hi).min(11)),
                (row_of(yhi), row_of(ylo)),
                |c| xs[c as usize],
                |r| ys[r as usize],
                |c, r, a| {
                    got[(r * 12 + c) as usize] += a;
                },
            );
            let poly = Polygon::<80>::new(&v);
            let mut total = 0.0;
            for c in 0..12 {
                for r in 0..12 {
                    let cell = poly
                        .clip(0, xs[c], true)
                        .clip(0, xs[c + 1], false)
                        .clip(1, ys[r], false)
                        .clip(1, ys[r + 1], true);
                    // Clipping a simple polygon by the cell's four half-planes keeps its
                    // area there (a non-convex one may come out with degenerate edges).
                    let want = cell.area();
                    assert!(
                        (got[r * 12 + c] - want).abs() < 1e-12,
                        "case {case} cell {c},{r}: {} vs {want}",
                        got[r * 12 + c]
                    );
                    total += got[r * 12 + c];
                }
            }
            assert!(
                (total - poly.area()).abs() < 1e-12,
                "case {case}: {total} vs {}",
                poly.area()
            );
        }
    }
}
