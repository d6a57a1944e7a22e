//! The preview scene, defined once (docs/preview.md is its description and the engine
//! pages of `tests/browser/` read it as JSON from [`Scene::to_json`], so every renderer
//! draws the very same numbers).
//!
//! World frame: the contract's (glTF: right-handed, +Y up). An orthographic camera looks
//! along -Z with +Y up, so the view vector towards the camera is v = +Z everywhere.

use serde::Serialize;

/// One sphere of the ladder.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Sphere {
    /// Centre in world units (z = 0).
    pub center: [f64; 2],
    /// glTF `baseColorFactor` RGB, linear.
    pub base_color: [f64; 3],
    /// glTF `metallicFactor`.
    pub metallic: f64,
    /// glTF `roughnessFactor` (perceptual roughness r; alpha = r^2).
    pub roughness: f64,
    /// KHR_materials_specular `specularFactor`: 1 (glTF's default dielectric, F0 = 0.04,
    /// F90 = 1) or 0 for the diffuse spheres (it scales a dielectric's F0 and F90 alike,
    /// so no specular lobe remains).
    pub specular_factor: f64,
    /// Row label ("metallic 1", "metallic 0", "diffuse").
    pub kind: &'static str,
}

/// The scene: camera, spheres, exposure, background, output size.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scene {
    /// Output width in pixels.
    pub width: u32,
    /// Output height in pixels.
    pub height: u32,
    /// Orthographic half extents in world units: x in [-half_width, half_width],
    /// y in [-half_height, half_height] (pixel centres at (px + 0.5) / pixels_per_unit).
    pub half_width: f64,
    /// See `half_width`.
    pub half_height: f64,
    /// Camera position (looking along -Z). Far away, because some engines (Babylon.js)
    /// take the view vector from the eye position even for an orthographic camera: at
    /// 1000 units it tilts by at most 0.2 degrees over the scene.
    pub camera_z: f64,
    /// Sphere radius in world units.
    pub radius: f64,
    /// Linear scale applied to the lit radiance before clamping.
    pub exposure: f64,
    /// Background, linear RGB (not lit, not exposed): output = sRGB OETF(background).
    pub background: [f64; 3],
    /// The spheres, row by row.
    pub spheres: Vec<Sphere>,
}

/// Perceptual roughness of the ladder's columns.
pub const ROUGHNESS: [f64; 6] = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0];

impl Scene {
    /// The one preview scene: two rows of six spheres (metallic 1 with white base, so
    /// F0 = 1; metallic 0 with a red-orange base) over roughness 0, 0.2, ..., 1, and a
    /// seventh column of two diffuse spheres (no specular lobe), white and coloured.
    #[must_use]
    pub fn standard(exposure: f64) -> Scene {
        let columns = ROUGHNESS.len() + 1;
        let pixels_per_unit = 64.0;
        let (half_width, half_height) = (columns as f64 / 2.0, 1.0);
        let x = |c: usize| c as f64 + 0.5 - half_width;
        let mut spheres = Vec::new();
        for (row, (y, metallic, base, kind)) in [
            (0.5, 1.0, [1.0, 1.0, 1.0], "metallic 1"),
            (-0.5, 0.0, [0.8, 0.3, 0.15], "metallic 0"),
        ]
        .into_iter()
        .enumerate()
        {
            for (c, &r) in ROUGHNESS.iter().enumerate() {
                spheres.push(Sphere {
                    center: [x(c), y],
                    base_color: base,
                    metallic,
                    roughness: r,
                    specular_factor: 1.0,
                    kind,
                });
            }
            spheres.push(Sphere {
                center: [x(ROUGHNESS.len()), y],
                base_color: if row == 0 {
                    [0.8, 0.8, 0.8]
                } else {
                    [0.8, 0.3, 0.15]
                },
                metallic: 0.0,
                roughness: 1.0,
                specular_factor: 0.0,
                kind: "diffuse",
            });
        }
        Scene {
            width: (2.0 * half_width * pixels_per_unit) as u32,
            height: (2.0 * half_height * pixels_per_unit) as u32,
            half_width,
            half_height,
            camera_z: 1000.0,
            radius: 0.45,
            exposure,
            background: [0.0, 0.0, 0.0],
            spheres,
        }
    }

    /// World units per pixel.
    #[must_use]
    pub fn pixel_size(&self) -> f64 {
        2.0 * self.half_width / f64::from(self.width)
    }

    /// World (x, y) of pixel (px, py)'s centre; py = 0 is the top row.
    #[must_use]
    pub fn pixel_center(&self, px: u32, py: u32) -> (f64, f64) {
        let s = self.pixel_size();
        (
            -self.half_width + (f64::from(px) + 0.5) * s,
            self.half_height - (f64::from(py) + 0.5) * s,
        )
    }

    /// Which sphere pixel (px, py)'s centre sees, and the unit normal there.
    #[must_use]
    pub fn hit(&self, px: u32, py: u32) -> Option<(usize, [f64; 3])> {
        let (x, y) = self.pixel_center(px, py);
        self.spheres.iter().enumerate().find_map(|(k, s)| {
            let (dx, dy) = (
                (x - s.center[0]) / self.radius,
                (y - s.center[1]) / self.radius,
            );
            let q = dx * dx + dy * dy;
            (q < 1.0).then(|| (k, [dx, dy, (1.0 - q).sqrt()]))
        })
    }

    /// The distance in pixels from pixel (px, py)'s centre to the nearest silhouette:
    /// comparisons of renderers skip pixels within a pixel or two of an edge, where
    /// rasterisation rules and tessellation differ.
    #[must_use]
    pub fn edge_distance(&self, px: u32, py: u32) -> f64 {
        let (x, y) = self.pixel_center(px, py);
        self.spheres
            .iter()
            .map(|s| ((x - s.center[0]).hypot(y - s.center[1]) - self.radius).abs())
            .fold(f64::INFINITY, f64::min)
            / self.pixel_size()
    }

    /// The scene as JSON (for the engine pages).
    #[must_use]
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

/// The tone map every renderer of the preview uses: clamp(exposure L, 0, 1), then the
/// sRGB OETF (IEC 61966-2-1), rounded to 8 bits.
#[must_use]
pub fn tone_map(linear: f64, exposure: f64) -> u8 {
    let v = (linear * exposure).clamp(0.0, 1.0);
    let e = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (e * 255.0).round() as u8
}
