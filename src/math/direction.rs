//! Direction mappings of the contract: the equirect probe and the cube faces.
//!
//! World space is glTF's: right-handed, +Y up. Both mappings use texel centres.

use glam::DVec3;
use std::f64::consts::PI;

/// A cube face, in KTX2 / Vulkan layer order (the discriminant is the layer index).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CubeFace {
    /// Layer 0.
    PosX = 0,
    /// Layer 1.
    NegX = 1,
    /// Layer 2.
    PosY = 2,
    /// Layer 3.
    NegY = 3,
    /// Layer 4.
    PosZ = 4,
    /// Layer 5.
    NegZ = 5,
}

impl CubeFace {
    /// All faces in layer order.
    pub const ALL: [CubeFace; 6] = [
        CubeFace::PosX,
        CubeFace::NegX,
        CubeFace::PosY,
        CubeFace::NegY,
        CubeFace::PosZ,
        CubeFace::NegZ,
    ];

    /// The layer index (0..6).
    #[must_use]
    pub fn index(self) -> usize {
        self as usize
    }

    /// The face at layer `i`; `None` for `i >= 6`.
    #[must_use]
    pub fn from_index(i: usize) -> Option<CubeFace> {
        CubeFace::ALL.get(i).copied()
    }

    /// Short name as used in file names and messages ("+X", ...).
    #[must_use]
    pub fn name(self) -> &'static str {
        ["+X", "-X", "+Y", "-Y", "+Z", "-Z"][self.index()]
    }

    /// The (unnormalised) direction of face coordinates `a`, `b` in [-1, 1], where
    /// `a` grows with the texel column and `b` with the row (row 0 first in memory).
    #[must_use]
    pub fn direction(self, a: f64, b: f64) -> DVec3 {
        match self {
            CubeFace::PosX => DVec3::new(1.0, -b, -a),
            CubeFace::NegX => DVec3::new(-1.0, -b, a),
            CubeFace::PosY => DVec3::new(a, 1.0, b),
            CubeFace::NegY => DVec3::new(a, -1.0, -b),
            CubeFace::PosZ => DVec3::new(a, -b, 1.0),
            CubeFace::NegZ => DVec3::new(-a, -b, -1.0),
        }
    }
}

/// Face coordinate in [-1, 1] of texel index `i` (column or row) on a face of `n` texels:
/// `2 (i + 0.5) / n - 1`.
#[must_use]
pub fn cube_texel_coord(i: u32, n: u32) -> f64 {
    2.0 * (f64::from(i) + 0.5) / f64::from(n) - 1.0
}

/// Unit direction through the centre of texel (`i`, `j`) of `face` on an `n` x `n` face.
#[must_use]
pub fn cube_texel_direction(face: CubeFace, i: u32, j: u32, n: u32) -> DVec3 {
    face.direction(cube_texel_coord(i, n), cube_texel_coord(j, n))
        .normalize()
}

/// The face a direction hits and its face coordinates (a, b) in [-1, 1], by the Vulkan
/// "Cube Map Face Selection" rule. Ties go to X before Y before Z (the order of the
/// Vulkan table); `d` need not be normalised but must be non-zero and finite.
#[must_use]
pub fn direction_to_cube(d: DVec3) -> (CubeFace, f64, f64) {
    let (ax, ay, az) = (d.x.abs(), d.y.abs(), d.z.abs());
    // (face, sc, tc, |ma|) per the Vulkan table; a = sc / |ma|, b = tc / |ma|.
    let (face, sc, tc, ma) = if ax >= ay && ax >= az {
        if d.x >= 0.0 {
            (CubeFace::PosX, -d.z, -d.y, ax)
        } else {
            (CubeFace::NegX, d.z, -d.y, ax)
        }
    } else if ay >= az {
        if d.y >= 0.0 {
            (CubeFace::PosY, d.x, d.z, ay)
        } else {
            (CubeFace::NegY, d.x, -d.z, ay)
        }
    } else if d.z >= 0.0 {
        (CubeFace::PosZ, d.x, -d.y, az)
    } else {
        (CubeFace::NegZ, -d.x, -d.y, az)
    };
    (face, sc / ma, tc / ma)
}

/// The texel (`face`, `i`, `j`) of an `n` x `n` cube that direction `d` falls in.
#[must_use]
pub fn direction_to_cube_texel(d: DVec3, n: u32) -> (CubeFace, u32, u32) {
    let (face, a, b) = direction_to_cube(d);
    (face, coord_to_index(a, n), coord_to_index(b, n))
}

fn coord_to_index(a: f64, n: u32) -> u32 {
    // a in [-1, 1] -> [0, n); a = 1 exactly belongs to the last texel.
    let x = ((a + 1.0) * 0.5 * f64::from(n)).floor();
    (x.max(0.0) as u32).min(n - 1)
}

/// Unit direction of equirect texture coordinates `u`, `v` in [0, 1]: azimuth
/// phi = 2 pi (u - 0.5), polar angle theta = pi v from +Y.
#[must_use]
pub fn equirect_direction(u: f64, v: f64) -> DVec3 {
    let phi = 2.0 * PI * (u - 0.5);
    let theta = PI * v;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    DVec3::new(st * cp, ct, st * sp)
}

/// Unit direction through the centre of equirect texel (`x`, `y`) of a `w` x `h` probe.
#[must_use]
pub fn equirect_texel_direction(x: u32, y: u32, w: u32, h: u32) -> DVec3 {
    equirect_direction(
        (f64::from(x) + 0.5) / f64::from(w),
        (f64::from(y) + 0.5) / f64::from(h),
    )
}

/// Equirect coordinates (u, v) in [0, 1] of a unit direction:
/// u = 0.5 + atan2(z, x) / 2 pi, v = acos(y) / pi.
#[must_use]
pub fn direction_to_equirect(d: DVec3) -> (f64, f64) {
    let u = 0.5 + d.z.atan2(d.x) / (2.0 * PI);
    let v = d.y.clamp(-1.0, 1.0).acos() / PI;
    (u, v)
}

/// The equirect texel (x, y) a unit direction falls in.
#[must_use]
pub fn direction_to_equirect_texel(d: DVec3, w: u32, h: u32) -> (u32, u32) {
    let (u, v) = direction_to_equirect(d);
    let x = ((u * f64::from(w)).floor().max(0.0) as u32).min(w - 1);
    let y = ((v * f64::from(h)).floor().max(0.0) as u32).min(h - 1);
    (x, y)
}

/// Finds the equirect texel of many nearby directions without a transcendental per
/// direction: from a guess, it steps across the row boundaries (planes of constant
/// theta, compared by cos) and the column boundaries (half-planes of constant phi,
/// compared by the sign of a 2D cross product) until the direction lies inside. The
/// same texel as [`direction_to_equirect_texel`] except exactly on a boundary.
#[derive(Clone, Debug)]
pub struct EquirectLocator {
    w: u32,
    h: u32,
    /// cos(pi k / h), k = 0..=h: the top of row k.
    row_cos: Vec<f64>,
    /// (cos, sin) of phi_k = 2 pi k / w - pi, k = 0..w: the start of column k.
    col_cs: Vec<(f64, f64)>,
}

impl EquirectLocator {
    /// The locator of a `w` x `h` probe.
    #[must_use]
    pub fn new(w: u32, h: u32) -> Self {
        EquirectLocator {
            w,
            h,
            row_cos: (0..=h)
                .map(|k| (PI * f64::from(k) / f64::from(h)).cos())
                .collect(),
            col_cs: (0..w)
                .map(|k| {
                    let p = 2.0 * PI * f64::from(k) / f64::from(w) - PI;
                    (p.cos(), p.sin())
                })
                .collect(),
        }
    }

    /// The texel of direction `d` (non-zero, need not be unit), starting at `guess`
    /// (a texel near it, e.g. the previous direction's); falls back to the closed form
    /// after a few steps (at the poles, where columns converge).
    #[must_use]
    pub fn locate(&self, d: DVec3, guess: (u32, u32)) -> (u32, u32) {
        const MAX_STEPS: u32 = 8;
        let (w, h) = (self.w, self.h);
        let direct = || direction_to_equirect_texel(d.normalize(), w, h);
        let ct = d.y / d.length();
        let mut y = guess.1.min(h - 1);
        let mut steps = 0;
        while y > 0 && ct > self.row_cos[y as usize] {
            y -= 1;
            steps += 1;
        }
        while y + 1 < h && ct <= self.row_cos[y as usize + 1] {
            y += 1;
            steps += 1;
        }
        if steps > MAX_STEPS {
            return direct();
        }
        // Past the start of column k: sin(phi - phi_k) >= 0, i.e. z cos phi_k - x sin phi_k >= 0.
        let past = |k: u32| {
            let (c, s) = self.col_cs[k as usize];
            d.z * c - d.x * s >= 0.0
        };
        let mut x = guess.0.min(w - 1);
        for _ in 0..MAX_STEPS {
            let next = if x + 1 == w { 0 } else { x + 1 };
            if !past(x) {
                x = if x == 0 { w - 1 } else { x - 1 };
            } else if past(next) && w > 2 {
                x = next;
            } else {
                return (x, y);
            }
        }
        direct()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::sequence::SplitMix64;

    #[test]
    fn locator_agrees_with_the_closed_form() {
        let mut rng = SplitMix64::new(7);
        for (w, h) in [(4, 2), (64, 32), (2048, 1024)] {
            let loc = EquirectLocator::new(w, h);
            let mut guess = (0, 0);
            for _ in 0..20_000 {
                let d = random_dir(&mut rng);
                let want = direction_to_equirect_texel(d, w, h);
                let got = loc.locate(d * 3.0, guess);
                assert_eq!(got, want, "{w}x{h} {d:?} from {guess:?}");
                // Alternate far guesses and near ones.
                guess = if rng.next_f64() < 0.5 {
                    got
                } else {
                    (0, h - 1)
                };
            }
        }
    }

    fn random_dir(rng: &mut SplitMix64) -> DVec3 {
        loop {
            let d = DVec3::new(
                rng.next_f64() * 2.0 - 1.0,
                rng.next_f64() * 2.0 - 1.0,
                rng.next_f64() * 2.0 - 1.0,
            );
            let l = d.length();
            if l > 1e-3 && l <= 1.0 {
                return d / l;
            }
        }
    }

    #[test]
    fn contract_landmarks() {
        // Image centre looks along +X, top row is +Y, u = 0.75 looks along +Z.
        assert!((equirect_direction(0.5, 0.5) - DVec3::X).length() < 1e-12);
        assert!((equirect_direction(0.3, 0.0) - DVec3::Y).length() < 1e-12);
        assert!((equirect_direction(0.75, 0.5) - DVec3::Z).length() < 1e-12);
        assert!((equirect_direction(0.25, 0.5) + DVec3::Z).length() < 1e-12);
        // Face centres point along their axes.
        let axes = [
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
        ];
        for (face, axis) in CubeFace::ALL.iter().zip(axes) {
            assert_eq!(face.direction(0.0, 0.0), axis, "face {}", face.name());
        }
        // +Z face: column grows along +X, row grows along -Y (row 0 is the top).
        assert_eq!(
            direction_to_cube(DVec3::new(0.5, 0.0, 1.0)),
            (CubeFace::PosZ, 0.5, 0.0)
        );
        assert_eq!(
            direction_to_cube(DVec3::new(0.0, 0.5, 1.0)),
            (CubeFace::PosZ, 0.0, -0.5)
        );
    }

    #[test]
    fn cube_round_trip_random_and_edges() {
        let mut rng = SplitMix64::new(7);
        for _ in 0..100_000 {
            let d = random_dir(&mut rng);
            let (face, a, b) = direction_to_cube(d);
            assert!((-1.0..=1.0).contains(&a) && (-1.0..=1.0).contains(&b));
            let back = face.direction(a, b).normalize();
            assert!(
                (back - d).length() < 1e-12,
                "{d:?} -> {face:?} {a} {b} -> {back:?}"
            );
        }
        // Texel centres, including the ones along every edge and corner, map to themselves.
        for n in [1u32, 2, 3, 16, 255] {
            for face in CubeFace::ALL {
                for j in 0..n {
                    for i in 0..n {
                        if n > 16 && !(i == 0 || j == 0 || i == n - 1 || j == n - 1 || i == j) {
                            continue;
                        }
                        let d = cube_texel_direction(face, i, j, n);
                        assert_eq!(direction_to_cube_texel(d, n), (face, i, j));
                    }
                }
            }
        }
        // Exact edges and corners select a face and stay within [-1, 1].
        for d in [
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(-1.0, 0.0, -1.0),
        ] {
            let (face, a, b) = direction_to_cube(d);
            assert!((face.direction(a, b).normalize() - d.normalize()).length() < 1e-12);
        }
    }

    #[test]
    fn equirect_round_trip_random_and_poles() {
        let mut rng = SplitMix64::new(11);
        for _ in 0..100_000 {
            let d = random_dir(&mut rng);
            let (u, v) = direction_to_equirect(d);
            assert!((0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v));
            assert!((equirect_direction(u, v) - d).length() < 1e-9);
        }
        for (w, h) in [(4u32, 2u32), (64, 32), (2048, 1024)] {
            for y in [0, 1, h / 2, h - 1] {
                for x in [0, 1, w / 2, w - 1] {
                    let d = equirect_texel_direction(x, y, w, h);
                    assert_eq!(direction_to_equirect_texel(d, w, h), (x, y));
                }
            }
        }
        // The poles themselves land in the first and last rows.
        assert_eq!(direction_to_equirect_texel(DVec3::Y, 64, 32).1, 0);
        assert_eq!(direction_to_equirect_texel(-DVec3::Y, 64, 32).1, 31);
    }
}
