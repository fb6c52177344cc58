//! OBJ/MTL loading with `tobj`: every model of a file goes into one [`Mesh`], one [`MeshPart`] per
//! (model, material) range, with the file's MTL materials mapped to OpenGL material parameters. The
//! text is first rewritten by [`clean`] into the strict form tobj parses (encodings, `strtod` number
//! forms, dropped statements illum does not use), so files as people write them load.
//!
//! - Faces are triangulated (polygons as fans) and re-indexed to one index per vertex; `p` and `l`
//!   elements are skipped (they are not surfaces). A file with only points and lines is an error.
//! - Normals: a model whose every vertex has a `vn` keeps them; otherwise its normals are area-weighted
//!   over welded positions of the whole file (see `mesh`), so a smooth model split by `usemtl` stays
//!   smooth across the split. Degenerate triangles add nothing and never yield NaN.
//! - Materials: `Ka`, `Kd`, `Ks`, `Ns`, `Ke` become ambient, diffuse, specular, shininess, emission; a
//!   missing one takes OpenGL's default for that parameter. (tobj 4 parses `Ke` into `emissive`.) They are
//!   named `"<obj file name>:<mtl name>"`.
//! - A `mtllib` that cannot be read, and a `usemtl` naming a material no MTL defines, are warnings:
//!   the ranges they leave without a material get the scene's default material. One that the read
//!   policy refuses ([`crate::input`]: not a regular file, outside `--confine`, over the budget) is
//!   an error. A value that is not
//!   a number, or out of range, in an MTL file that was read is an error naming the MTL file.
//!
//! Errors are returned as messages that name the file; `validate` attaches the scene key. Warnings
//! come back on [`LoadedObj::warnings`], without the file (the caller knows it).
//!
//! The reader (`read` and the modules it uses) needs the `obj` cargo feature (tobj); without it
//! every OBJ file is refused with an error that names the file and the feature.

#[cfg(feature = "obj")]
mod clean;
#[cfg(feature = "obj")]
mod maps;
#[cfg(feature = "obj")]
mod mtl;
#[cfg(feature = "obj")]
mod read;

#[cfg(not(feature = "obj"))]
use std::path::Path;

#[cfg(feature = "obj")]
pub(super) use read::load;

use super::texture::TextureImage;
use super::{Material, Mesh};

/// A loaded OBJ file.
#[derive(Debug, Clone)]
pub(super) struct LoadedObj {
    pub mesh: Mesh,
    /// The MTL materials, checked, named `"<obj file name>:<mtl name>"`, in MTL order.
    pub materials: Vec<Material>,
    /// For each part of `mesh`, its index into `materials`, or `None` when it has no MTL material.
    pub part_materials: Vec<Option<usize>>,
    /// What the file had that illum replaced or could not use, one message each.
    pub warnings: Vec<String>,
    /// The images the materials' maps read (their [`crate::scene::texture::TextureMap::image`]).
    pub images: Vec<TextureImage>,
}

/// Without the `obj` feature, every OBJ file is refused, by name (the caller adds the file).
#[cfg(not(feature = "obj"))]
pub(super) fn load(
    _path: &Path,
    _policy: &crate::input::ReadPolicy,
    _image_files: &mut super::texture::load::ImageFiles,
) -> Result<LoadedObj, String> {
    Err(
        "OBJ import needs illum's `obj` cargo feature (on by default, with `cli`), which this build \
         was made without"
            .to_string(),
    )
}
