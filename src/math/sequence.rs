//! Deterministic point sets: the rank-1 Fibonacci lattice (with the tent transform),
//! the Hammersley set, and a small seeded generator for tests and dithering.
//!
//! No point set here depends on a thread count, a clock or a global seed, so every
//! output built from them is reproducible bit for bit.

/// Van der Corput radical inverse in base 2 of `i`, in [0, 1).
#[must_use]
pub fn radical_inverse_base2(i: u32) -> f64 {
    f64::from(i.reverse_bits()) / 4_294_967_296.0
}

/// Point `i` of the `n`-point Hammersley set: (i / n, radical_inverse(i)).
#[must_use]
pub fn hammersley(i: u32, n: u32) -> (f64, f64) {
    (f64::from(i) / f64::from(n), radical_inverse_base2(i))
}

/// The Fibonacci numbers F_k used as lattice sizes, ascending (F_12 = 144 ... F_30).
pub const FIBONACCI: [u32; 19] = [
    144, 233, 377, 610, 987, 1597, 2584, 4181, 6765, 10946, 17711, 28657, 46368, 75025, 121393,
    196418, 317811, 514229, 832040,
];

/// The two-dimensional Fibonacci lattice of `FIBONACCI[k]` points, tent-transformed.
///
/// A rank-1 lattice integrates smooth periodic functions with error O(N^-2 log N);
/// the tent (baker's) transform x -> 1 - |2x - 1| periodises a smooth non-periodic
/// integrand without changing its integral, keeping that order (Hickernell 2002).
/// Points are offset by half a cell so that none sits on the border.
#[derive(Clone, Debug)]
pub struct FibonacciLattice {
    n: u32,
    generator: u32,
}

impl FibonacciLattice {
    /// The lattice of F_k points with generator F_{k-1}; `index` selects from
    /// [`FIBONACCI`] (clamped to its range).
    #[must_use]
    pub fn new(index: usize) -> Self {
        let index = index.clamp(1, FIBONACCI.len() - 1);
        FibonacciLattice {
            n: FIBONACCI[index],
            generator: FIBONACCI[index - 1],
        }
    }

    /// The smallest lattice with at least `n` points (the largest one if none).
    #[must_use]
    pub fn with_at_least(n: u32) -> Self {
        let index = FIBONACCI
            .iter()
            .position(|&f| f >= n)
            .unwrap_or(FIBONACCI.len() - 1);
        Self::new(index)
    }

    /// Number of points.
    #[must_use]
    pub fn len(&self) -> u32 {
        self.n
    }

    /// Always false: a lattice has at least 144 points.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Point `i` (0 <= i < len) in [0, 1]^2, tent-transformed.
    #[must_use]
    pub fn point(&self, i: u32) -> (f64, f64) {
        let n = f64::from(self.n);
        let x = (f64::from(i) + 0.5) / n;
        let y =
            ((u64::from(i) * u64::from(self.generator)) % u64::from(self.n)) as f64 / n + 0.5 / n;
        (tent(x), tent(y.fract()))
    }

    /// All points, in index order.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        (0..self.n).map(|i| self.point(i))
    }
}

fn tent(x: f64) -> f64 {
    1.0 - (2.0 * x - 1.0).abs()
}

/// SplitMix64 (Steele et al. 2014): a tiny, seeded, portable generator.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator with the given seed.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radical_inverse_values() {
        assert_eq!(radical_inverse_base2(0), 0.0);
        assert_eq!(radical_inverse_base2(1), 0.5);
        assert_eq!(radical_inverse_base2(2), 0.25);
        assert_eq!(radical_inverse_base2(3), 0.75);
        assert_eq!(radical_inverse_base2(5), 0.625);
        assert_eq!(hammersley(3, 8), (0.375, 0.75));
    }

    #[test]
    fn lattice_is_a_permutation_and_integrates_smooth_functions() {
        for k in [0usize, 5, 9] {
            let lat = FibonacciLattice::new(k);
            let n = lat.len();
            // Before the tent transform each row and column holds exactly one point.
            let mut seen = vec![false; n as usize];
            for i in 0..n {
                let y = (u64::from(i) * u64::from(lat.generator)) % u64::from(n);
                assert!(!seen[y as usize]);
                seen[y as usize] = true;
            }
        }
        // A smooth non-periodic integrand: exp(x) * (1 + y^2) over the unit square.
        let exact = (std::f64::consts::E - 1.0) * (4.0 / 3.0);
        let err = |k: usize| {
            let lat = FibonacciLattice::new(k);
            let s: f64 = lat.points().map(|(x, y)| x.exp() * (1.0 + y * y)).sum();
            (s / f64::from(lat.len()) - exact).abs()
        };
        let (e1, e2) = (err(5), err(10));
        assert!(e2 < 1e-6, "lattice error {e2}");
        // Convergence faster than plain Monte Carlo's N^-1/2 (11x more points).
        assert!(e2 < e1 / 30.0, "{e1} -> {e2}");
    }

    #[test]
    fn splitmix_is_reproducible() {
        let mut a = SplitMix64::new(42);
        let mut b = SplitMix64::new(42);
        for _ in 0..10 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        let x = SplitMix64::new(1).next_f64();
        assert!((0.0..1.0).contains(&x));
    }
}
