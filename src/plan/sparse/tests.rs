//! Tests of the sparse tree: its error bounds against the kernel, its cut against the
//! exact sum, its table against the bounds.

use super::*;
use crate::plan::bound::{Cell, ErrorTable, HORIZON_MARGIN};
use crate::plan::tiles::TILE;

/// The contract's kernel up to a constant (`backend::cpu::specular`).
fn kernel(alpha: f64, mu: f64) -> f64 {
    let a2 = alpha * alpha;
    let t = a2 + 0.5 * (1.0 - a2) * (1.0 - mu);
    mu.max(0.0) / (t * t)
}

#[test]
fn the_error_bound_holds_for_the_kernel() {
    let mut checked = 0;
    for alpha in [0.02, 0.0625, 0.25, 0.5625, 1.0] {
        for d in (0..=28).map(|k| f64::from(k) * 0.05) {
            for spread in [1e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1] {
                let (near, far) = (d - spread, d + spread);
                if far >= FRAC_PI_2 {
                    continue;
                }
                let at = |a: f64| kernel(alpha, a.cos());
                // Two equal texels at +-spread from the mean: along the arc to R, and
                // across it (at angle acos(cos d cos spread) from R).
                let along = 0.5 * (at(d + spread) + at((d - spread).abs()));
                let across = at((d.cos() * spread.cos()).acos());
                let bound = aggregate_error(spread, 0.0, spread, near, far, Lobe::Ggx(alpha));
                if bound > 0.05 {
                    continue;
                }
                for exact in [along, across] {
                    let err = (exact / at(d) - 1.0).abs();
                    assert!(
                        err <= bound,
                        "alpha {alpha}, spread {spread}, d {d}: {err} > {bound}"
                    );
                }
                // A channel all at one texel `spread` nearer R than the luminance mean.
                let err = (at((d - spread).abs()) / at(d) - 1.0).abs();
                let bound = aggregate_error(0.0, spread, spread, near, far, Lobe::Ggx(alpha));
                if bound <= 0.05 {
                    assert!(
                        err <= bound,
                        "shift: alpha {alpha}, {spread}, d {d}: {err} > {bound}"
                    );
                }
                checked += 1;
            }
        }
    }
    assert!(checked > 300, "{checked}");
}

/// A sparse set of three bright blobs (one with a colour gradient across it, one
/// straddling a cube edge) and scattered texels, as `split_sun` would give it.
fn blobs() -> SourceSet {
    let mut set = SourceSet::default();
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let centres = [
        (DVec3::new(0.3, 0.9, -0.2), 0.08, 900),
        (DVec3::new(1.0, 0.02, 0.99), 0.03, 400),
        (DVec3::new(-0.5, -0.2, 0.8), 0.15, 600),
    ];
    for (b, &(c, size, count)) in centres.iter().enumerate() {
        let c = c.normalize();
        let (e1, e2) = c.any_orthonormal_pair();
        for _ in 0..count {
            let (u, v) = (next() - 0.5, next() - 0.5);
            let d = (c + size * (u * e1 + v * e2)).normalize();
            let red = if b == 0 { 1.0 + 4.0 * u } else { 1.0 };
            set.push(d, [1e4 * red, 1e4, 1e4 * (1.0 + next())], 1e-5);
        }
    }
    for _ in 0..200 {
        let d = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
        set.push(d, [3e3, 2e3, 1e3], 2e-5);
    }
    set
}

/// Every texel of the set is summed once per tile (itself or one cell holding it)
/// unless it is below the horizon of the whole tile; and the cut's sum is within the
/// tolerance of the exact sum of every texel: at most `tolerance` of it plus
/// `PEAK_RATIO tolerance` of the set's contribution at the lobe's peak.
#[test]
fn tile_runs_sum_every_texel_once_within_the_tolerance() {
    use crate::math::direction::cube_texel_direction;
    let sun = blobs();
    let tree = SparseTree::new(&sun);
    let n = tree.texel_count;
    assert_eq!(n, sun.len());
    let dir = |k: usize| {
        DVec3::new(
            f64::from(tree.set.dir[0][k]),
            f64::from(tree.set.dir[1][k]),
            f64::from(tree.set.dir[2][k]),
        )
    };
    let total: [f64; 3] = std::array::from_fn(|c| {
        tree.set.weighted[c][..n]
            .iter()
            .map(|&v| f64::from(v))
            .sum()
    });
    let mut aggregated = 0usize;
    let mut charlie_aggregated = 0usize;
    for (lobe, size, tolerance) in [
        (Lobe::Ggx(0.0625), 64, 1e-3),
        (Lobe::Ggx(0.25), 32, 4e-3),
        (Lobe::Ggx(1.0), 16, 1e-3),
        // The Charlie mips' lobes (mip 1 at face 512, mip 3 at 256), at smaller faces.
        (Lobe::Charlie(12.5), 32, 1e-3),
        (Lobe::Charlie(1.39), 16, 4e-3),
    ] {
        let runs = tree.tile_runs(size, lobe, tolerance, f64::INFINITY);
        let kernel = |r: DVec3, l: DVec3| {
            let mu = r.dot(l);
            match lobe {
                Lobe::Ggx(alpha) => {
                    let a2 = alpha * alpha;
                    let t = a2 + 0.5 * (1.0 - a2) * (1.0 - mu);
                    mu.max(0.0) / (t * t)
                }
                Lobe::Charlie(h) => mu.max(0.0) * (1.0 - mu).max(0.0).powf(h),
            }
        };
        let peak = match lobe {
            Lobe::Ggx(alpha) => 1.0 / (alpha * alpha * alpha * alpha),
            Lobe::Charlie(h) => (1.0 / (1.0 + h)) * (h / (1.0 + h)).powf(h),
        };
        let before = aggregated;
        let (per_side, t) = (tiles_per_side(size), TILE.min(size));
        for (tile, &[a, b]) in runs.tiles.iter().enumerate() {
            let tile = tile as u32;
            let face = CubeFace::ALL[(tile / (per_side * per_side)) as usize];
            let (ti, tj) = (tile % per_side, (tile / per_side) % per_side);
            // Each texel: how many terms hold it.
            let mut held = vec![0u32; n];
            for &[lo, hi] in &runs.runs[a as usize..b as usize] {
                for k in lo..hi {
                    let k = k as usize;
                    if k < n {
                        held[k] += 1;
                    } else {
                        aggregated += 1;
                        let [l0, l1] = tree.nodes[k - n].texels;
                        for h in &mut held[l0 as usize..l1 as usize] {
                            *h += 1;
                        }
                    }
                }
            }
            let texels: Vec<DVec3> = (0..t * t)
                .map(|e| cube_texel_direction(face, ti * t + e % t, tj * t + e / t, size))
                .collect();
            for (k, &h) in held.iter().enumerate() {
                let above = texels.iter().any(|r| r.dot(dir(k)) > 0.0);
                assert!(h == 1 || (h == 0 && !above), "texel {k} held {h} times");
            }
            for r in texels {
                for c in 0..3 {
                    let exact: f64 = (0..n)
                        .map(|k| kernel(r, dir(k)) * f64::from(tree.set.weighted[c][k]))
                        .sum();
                    let cut: f64 = runs.runs[a as usize..b as usize]
                        .iter()
                        .flat_map(|&[lo, hi]| lo as usize..hi as usize)
                        .map(|k| kernel(r, dir(k)) * f64::from(tree.set.weighted[c][k]))
                        .sum();
                    // Each term is held to the tolerance of its own contribution, which
                    // the first blob's red gradient makes negative in places.
                    let own: f64 = (0..n)
                        .map(|k| (kernel(r, dir(k)) * f64::from(tree.set.weighted[c][k])).abs())
                        .sum();
                    let bar = tolerance * own + PEAK_RATIO * tolerance * peak * total[c];
                    assert!(
                        (cut - exact).abs() <= bar,
                        "{lobe:?}: {cut} vs {exact} (bar {bar})"
                    );
                }
            }
        }
        if matches!(lobe, Lobe::Charlie(_)) {
            charlie_aggregated += aggregated - before;
        }
    }
    assert!(aggregated > 1000, "the cut aggregates ({aggregated} terms)");
    assert!(
        charlie_aggregated > 100,
        "the Charlie cut aggregates ({charlie_aggregated} terms)"
    );
}

/// The table's decision never takes an aggregate the exact bounds would refuse (up
/// to the cells' resolution: 1 % of slack on the bound).
#[test]
fn the_table_is_as_strict_as_the_bounds() {
    let mut taken = 0;
    let lobes = [0.0625, 0.25, 0.5625, 1.0]
        .map(Lobe::Ggx)
        .into_iter()
        .chain([12.5, 3.125].map(Lobe::Charlie));
    for lobe in lobes {
        let table = ErrorTable::new(lobe);
        for k in 0..4000u32 {
            let f = |m: u32, n: u32| f64::from((k * m + n) % 1000) / 1000.0;
            let nd = Node {
                dir: DVec3::Z,
                radius: 0.05 * f(7, 3),
                spread: 0.02 * f(13, 5),
                shift: 0.002 * f(17, 11),
                m2: 0.0,
                texels: [0, 0],
                children: [0, 0],
            };
            // A tile's centre at d from the cell's mean, the tile's radius plus the
            // cell's r: the pairs are between d - r and d + r apart.
            let (d, r) = (1.6 * f(31, 7), nd.radius + 0.1 * f(37, 1));
            let (near, far) = (d - r, d + r);
            let tolerance = [1e-4, 1e-3, 4e-3][(k % 3) as usize];
            if !table.takes_aggregate(
                Cell {
                    spread: nd.spread,
                    shift: nd.shift,
                    radius: nd.radius,
                },
                near,
                far,
                tolerance,
                f64::INFINITY,
            ) {
                continue;
            }
            taken += 1;
            let smooth = far <= FRAC_PI_2 - HORIZON_MARGIN
                && aggregate_error(nd.spread, nd.shift, nd.radius, near, far, lobe)
                    <= 1.01 * tolerance;
            let peak = peak_error(nd.spread, nd.shift, nd.radius, near, far, lobe)
                <= 1.01 * PEAK_RATIO * tolerance;
            assert!(smooth || peak, "{lobe:?}, {nd:?}, near {near}, far {far}");
        }
    }
    assert!(taken > 500, "{taken}");
}
