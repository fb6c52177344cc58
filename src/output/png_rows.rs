//! Streaming PNG encoding of 8-bit RGBA rows: the very bytes that [`super::write_rgba8`] writes
//! (the `image` crate's PNG encoder with fast compression and the Sub filter), made from rows that
//! arrive a band at a time, so the pixels need never be whole in memory.
//!
//! What is kept is the compressed stream, as the png crate keeps it too: a PNG's image data is one
//! run of IDAT chunks, each led by its length. Like the png crate, the rows are compressed filtered
//! (fdeflate) and, should that come out larger than storing them, stored unfiltered instead; that
//! fallback reads the rows a second time, so a [`RowSource`] can hand them over more than once.

use std::io::{Cursor, Write};
use std::path::Path;

use crate::{Error, Result};

/// The rows of an 8-bit RGBA image (4 bytes per pixel, row 0 at the top) that can be handed over
/// more than once. A closure `FnMut(&mut dyn FnMut(&[u8]) -> Result<()>) -> Result<()>` is one.
pub trait RowSource {
    /// Calls `sink` with every row in order, in bands of whole rows; stops at the first error.
    fn rows(&mut self, sink: &mut dyn FnMut(&[u8]) -> Result<()>) -> Result<()>;
}

impl<F> RowSource for F
where
    F: FnMut(&mut dyn FnMut(&[u8]) -> Result<()>) -> Result<()>,
{
    fn rows(&mut self, sink: &mut dyn FnMut(&[u8]) -> Result<()>) -> Result<()> {
        self(sink)
    }
}

/// The png crate's filter type byte for Sub.
const SUB: u8 = 1;

/// Encodes `source`'s `width` x `height` rows as a PNG into `out`; `path` names the file in errors.
pub(super) fn encode(
    path: &Path,
    out: impl Write,
    width: u32,
    height: u32,
    source: &mut dyn RowSource,
) -> Result<()> {
    let row_len = width as usize * 4;
    let io = |source: std::io::Error| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let filtered = {
        let mut compressor = fdeflate::Compressor::new(Cursor::new(Vec::new())).map_err(io)?;
        let mut current = vec![0; row_len + 1];
        current[0] = SUB;
        read_rows(path, row_len, height, source, &mut |line| {
            sub_filter(line, &mut current[1..]);
            compressor.write_data(&current).map_err(io)
        })?;
        compressor.finish().map_err(io)?.into_inner()
    };
    let stored_len = (row_len + 1) * height as usize;
    let zlib = if filtered.len() > fdeflate::StoredOnlyCompressor::<()>::compressed_size(stored_len)
    {
        drop(filtered);
        let mut compressor =
            fdeflate::StoredOnlyCompressor::new(Cursor::new(Vec::new())).map_err(io)?;
        read_rows(path, row_len, height, source, &mut |line| {
            compressor.write_data(&[0]).map_err(io)?;
            compressor.write_data(line).map_err(io)
        })?;
        compressor.finish().map_err(io)?.into_inner()
    } else {
        filtered
    };

    let png = |e: png::EncodingError| match e {
        png::EncodingError::IoError(source) => io(source),
        other => Error::Output {
            path: path.to_path_buf(),
            message: format!("cannot encode the image: {other}"),
        },
    };
    let mut encoder = png::Encoder::new(out, width, height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::Filter::Sub);
    let mut writer = encoder.write_header().map_err(png)?;
    // The png crate's own split of the image data into IDAT chunks.
    for chunk in zlib.chunks((u32::MAX >> 1) as usize) {
        writer.write_chunk(png::chunk::IDAT, chunk).map_err(png)?;
    }
    writer.finish().map_err(png)
}

/// Hands `line` each of `source`'s rows, checking that they are whole and `height` in all.
fn read_rows(
    path: &Path,
    row_len: usize,
    height: u32,
    source: &mut dyn RowSource,
    line: &mut dyn FnMut(&[u8]) -> Result<()>,
) -> Result<()> {
    let fail = |message: String| Error::Output {
        path: path.to_path_buf(),
        message,
    };
    let mut rows = 0u64;
    source.rows(&mut |band| {
        if band.len() % row_len != 0 {
            return Err(fail(format!(
                "a band of {} bytes is not whole rows of {row_len}",
                band.len()
            )));
        }
        for row in band.chunks_exact(row_len) {
            line(row)?;
        }
        rows += (band.len() / row_len) as u64;
        Ok(())
    })?;
    if rows != u64::from(height) {
        return Err(fail(format!(
            "{rows} rows do not make an image {height} high"
        )));
    }
    Ok(())
}

/// PNG's Sub filter at 4 bytes per pixel: each byte less the byte one pixel to its left.
fn sub_filter(line: &[u8], out: &mut [u8]) {
    let pixel = line.len().min(4);
    out[..pixel].copy_from_slice(&line[..pixel]);
    for ((o, &byte), &left) in out[pixel..].iter_mut().zip(&line[pixel..]).zip(line) {
        *o = byte.wrapping_sub(left);
    }
}
