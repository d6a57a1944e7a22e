//! The split-sum BRDF look-up table.

use crate::bake::lut::LutVariant;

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
