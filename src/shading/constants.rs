// The numbers the host and the shaders share, as plain constants and nothing else: `build.rs`
// includes this file too and writes each one into `$OUT_DIR/shared.glsl` (`#define NAME VALUEu`),
// which the shaders include, so no constant is written twice. Keep every item a `pub const` of an
// integer type with a doc comment; build.rs lists the ones it emits.

/// Tile edge in pixels: the culling pass bins lights per tile of `TILE_SIZE` x `TILE_SIZE` pixels.
pub const TILE_SIZE: u32 = 16;

/// Block edge in tiles: the culling pass's first stage bounds every light over a block of
/// `BLOCK_TILES` x `BLOCK_TILES` tiles (one workgroup, one invocation per tile), the second stage
/// only the block's survivors.
pub const BLOCK_TILES: u32 = 8;

/// The share of epsilon the block stage may drop is `2^-BLOCK_SHARE_LOG2`; the tile stage gets what
/// it leaves.
pub const BLOCK_SHARE_LOG2: u32 = 1;

/// Histogram bins of the culling pass's selection (256 bound bins, one for zero bounds, one for
/// lights that are never dropped), in workgroup shared memory.
pub const CULL_BINS: u32 = 258;

/// Shared `uint` scalars of the culling pass besides its arrays (depth min and max, the cut, the
/// dropped units, the zero count, the survivors).
pub const CULL_SHARED_SCALARS: u32 = 6;

/// RGBA32F texels per light when the culled lit pass reads the std140 light buffer through a
/// texel-buffer view: a `Light` is 64 bytes, four `vec4`s.
pub const LIGHT_TEXELS: u32 = 4;

/// The texel of a light that holds `position.xyz` and `range` (`.w`).
pub const LIGHT_TEXEL_POSITION: u32 = 0;

/// The texel that holds `direction.xyz` and `spot_cos_cutoff` (`.w`).
pub const LIGHT_TEXEL_DIRECTION: u32 = 1;

/// The texel that holds `color.xyz` and `spot_exponent` (`.w`).
pub const LIGHT_TEXEL_COLOR: u32 = 2;

/// The texel that holds `attenuation.xyz` and `spot_cos_inner` (`.w`).
pub const LIGHT_TEXEL_ATTENUATION: u32 = 3;

/// `vec4` slots of a draw's material terms (base colour and shininess; k_d and the material index;
/// k_s), as flat inputs (`v_material`) or baked constants.
pub const MATERIAL_SLOTS: u32 = 3;

/// Lights a pipeline with baked scene constants holds at most (`src/render/baked.rs`).
pub const BAKED_LIGHTS: u32 = 4;

/// The `constant_id` of the first baked scene constant: `BAKED_LIGHTS * LIGHT_TEXELS` light slots,
/// then `MATERIAL_SLOTS` material slots, four floats each, in order.
pub const BAKED_FIRST_ID: u32 = 64;

/// Flat `vec4` slots of a textured draw's material (`v_surface`): the ambient term and shininess,
/// k_d or the base colour and metallic, k_s or F0 and roughness, the emission and the material's
/// kind, the map parameters (normal scale, occlusion strength, alpha cutoff, alpha factor), and
/// which UV channel each map reads with the material index.
pub const SURFACE_SLOTS: u32 = 6;

/// The descriptor set of a textured pipeline that holds the draw's material (its surface block and
/// its maps).
pub const MATERIAL_SET: u32 = 2;

/// The `constant_id` of a textured pipeline's first surface constant (`HAS_DIFFUSE_MAP` and on,
/// `src/render/specialization.rs`).
pub const SURFACE_FIRST_ID: u32 = 32;
