// Shared by every stage: the cube conventions of docs/conventions.md, the same as
// src/math/direction.rs (CubeFace::direction) and src/bake/fast.rs (TILE).

// Output tiles are TILE x TILE texels, one workgroup each (keep in sync: bake::fast::TILE).
const TILE: u32 = 8u;

// Unnormalised direction of face coordinates a (grows with the column) and b (grows
// with the row, row 0 first), faces in KTX2 order +X -X +Y -Y +Z -Z.
fn face_direction(face: u32, a: f32, b: f32) -> vec3<f32> {
    switch face {
        case 0u: { return vec3<f32>(1.0, -b, -a); }
        case 1u: { return vec3<f32>(-1.0, -b, a); }
        case 2u: { return vec3<f32>(a, 1.0, b); }
        case 3u: { return vec3<f32>(a, -1.0, -b); }
        case 4u: { return vec3<f32>(a, -b, 1.0); }
        default: { return vec3<f32>(-a, -b, -1.0); }
    }
}

// Unit direction through the centre of texel (i, j) of an n x n face.
fn texel_direction(face: u32, i: u32, j: u32, n: u32) -> vec3<f32> {
    let a = 2.0 * (f32(i) + 0.5) / f32(n) - 1.0;
    let b = 2.0 * (f32(j) + 0.5) / f32(n) - 1.0;
    return normalize(face_direction(face, a, b));
}
