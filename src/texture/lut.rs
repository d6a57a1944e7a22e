//! The split-sum BRDF look-up table and the closed set of integrals it can hold.

use std::fmt;

/// A two-channel LUT, texel (i, j) at `texels[j * width + i]`, row j = 0 first:
/// NdotV = (i + 0.5) / width, perceptual roughness r = (j + 0.5) / height.
/// Channel meaning depends on `variant` (see [`LutVariant::channels`]).
#[derive(Clone, Debug, PartialEq)]
pub struct BrdfLut {
    /// Texels along NdotV.
    pub width: u32,
    /// Texels along perceptual roughness.
    pub height: u32,
    /// What the channels hold.
    pub variant: LutVariant,
    /// Row-major (R, G) values.
    pub texels: Vec<[f32; 2]>,
}

impl BrdfLut {
    /// The value at column `i`, row `j`.
    #[must_use]
    pub fn get(&self, i: u32, j: u32) -> [f32; 2] {
        self.texels[(j * self.width + i) as usize]
    }
}

/// Which split-sum integral a LUT holds, and so what its two channels mean.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum LutVariant {
    /// Schlick-GGX G1 with the IBL remapping k = alpha / 2 (Karis 2013). R = A, G = B.
    Schlick,
    /// Schlick-GGX G1 with the analytic-light remapping k = (r + 1)^2 / 8. R = A, G = B.
    /// Offered for engines that use it; Karis: too dark at grazing angles for IBL.
    SchlickAnalytic,
    /// Separable Smith-GGX G = G1(l) G1(v). R = A, G = B.
    Smith,
    /// Height-correlated Smith-GGX (Heitz 2014). R = A, G = B.
    SmithCorrelated,
    /// Filament's multiscatter DFG pair with height-correlated Smith: R = B, G = A + B,
    /// so the single-scatter response is mix(R, G, F0) and the energy compensation is
    /// 1 + F0 (1 / G - 1).
    Multiscatter,
    /// Sheen directional albedo with the Charlie NDF (alpha = r^2) and Ashikhmin
    /// visibility: R = Integral D V (n.l) dl, G = 0.
    Charlie,
}

impl LutVariant {
    /// Every variant, in the order of `--help`.
    pub const ALL: [LutVariant; 6] = [
        LutVariant::Schlick,
        LutVariant::SchlickAnalytic,
        LutVariant::Smith,
        LutVariant::SmithCorrelated,
        LutVariant::Multiscatter,
        LutVariant::Charlie,
    ];

    /// The name used on the command line, in file names and in metadata.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            LutVariant::Schlick => "schlick",
            LutVariant::SchlickAnalytic => "schlick-analytic",
            LutVariant::Smith => "smith",
            LutVariant::SmithCorrelated => "smith-correlated",
            LutVariant::Multiscatter => "multiscatter",
            LutVariant::Charlie => "charlie",
        }
    }

    /// What the R and G channels hold, as written into metadata.
    #[must_use]
    pub fn channels(self) -> (&'static str, &'static str) {
        match self {
            LutVariant::Multiscatter => {
                ("B = Integral Fc f (n.l) dl", "A + B = Integral f (n.l) dl")
            }
            LutVariant::Charlie => ("E = Integral D_charlie V_ashikhmin (n.l) dl", "0"),
            _ => (
                "A = Integral (1 - Fc) f (n.l) dl",
                "B = Integral Fc f (n.l) dl",
            ),
        }
    }

    /// The geometry term, in words, for metadata.
    #[must_use]
    pub fn geometry(self) -> &'static str {
        match self {
            LutVariant::Schlick => "Schlick-GGX G1, k = alpha/2",
            LutVariant::SchlickAnalytic => "Schlick-GGX G1, k = (r+1)^2/8",
            LutVariant::Smith => "separable Smith-GGX",
            LutVariant::SmithCorrelated | LutVariant::Multiscatter => "height-correlated Smith-GGX",
            LutVariant::Charlie => "Ashikhmin visibility",
        }
    }

    /// The NDF the variant integrates.
    #[must_use]
    pub fn distribution(self) -> Distribution {
        match self {
            LutVariant::Charlie => Distribution::Charlie,
            _ => Distribution::Ggx,
        }
    }
}

impl fmt::Display for LutVariant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A half-vector distribution with a closed-form inverse CDF.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Distribution {
    /// GGX / Trowbridge-Reitz.
    Ggx,
    /// Charlie (sheen).
    Charlie,
}
