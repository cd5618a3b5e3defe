//! Netpbm greyscale images (PGM): P5 (binary, 8 or 16 bit) and P2 (ASCII), read and write.
//!
//! **Advanced API**: the format's parts for tests and tools; load a map with [`crate::load_map`].

use super::{MapError, MapLimits};

/// A greyscale image, top row first as stored in the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GreyImage {
    /// Columns (pixels).
    pub width: usize,
    /// Rows (pixels).
    pub height: usize,
    /// Largest pixel value (1..=65535).
    pub maxval: u16,
    /// Pixels, `pixels[row * width + col]`, row 0 = top line.
    pub pixels: Vec<u16>,
}

/// Reads header tokens while counting lines, so errors can say where they are.
struct Header<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
    path: &'a str,
}

impl<'a> Header<'a> {
    fn skip_space_and_comments(&mut self) {
        while self.pos < self.bytes.len() {
            match self.bytes[self.pos] {
                b'\n' => {
                    self.line += 1;
                    self.pos += 1;
                }
                b' ' | b'\t' | b'\r' | 0x0b | 0x0c => self.pos += 1,
                b'#' => {
                    while self.pos < self.bytes.len() && self.bytes[self.pos] != b'\n' {
                        self.pos += 1;
                    }
                }
                _ => break,
            }
        }
    }

    /// The next unsigned decimal number, named `what` in errors.
    fn number(&mut self, what: &str) -> Result<u64, MapError> {
        self.skip_space_and_comments();
        let start = self.pos;
        while self.pos < self.bytes.len() && self.bytes[self.pos].is_ascii_digit() {
            self.pos += 1;
        }
        if start == self.pos {
            let (found, line) = match self.bytes.get(self.pos) {
                // A final newline does not start a line of its own.
                None if self.bytes.last() == Some(&b'\n') => {
                    ("end of file".to_string(), self.line - 1)
                }
                None => ("end of file".to_string(), self.line),
                Some(b) => (format!("{:?}", *b as char), self.line),
            };
            return Err(MapError::parse(
                self.path,
                line,
                format!("expected {what} (a non-negative integer), found {found}"),
            ));
        }
        let text = std::str::from_utf8(&self.bytes[start..self.pos]).unwrap_or("");
        text.parse::<u64>().map_err(|_| {
            MapError::parse(self.path, self.line, format!("{what} {text} is too large"))
        })
    }
}

/// A parsed PGM whose binary pixels still live in the file's bytes, so a loader can turn
/// them into cells without a 2-byte-per-pixel copy.
pub(crate) struct PgmRaster<'a> {
    /// Columns (pixels).
    pub width: usize,
    /// Rows (pixels).
    pub height: usize,
    /// Largest pixel value (1..=65535).
    pub maxval: u16,
    /// The pixels, top row first.
    pub pixels: Pixels<'a>,
}

/// Pixel storage of a [`PgmRaster`].
pub(crate) enum Pixels<'a> {
    /// P5 with maxval <= 255: one byte per pixel, borrowed from the file.
    Bytes(&'a [u8]),
    /// P5 with maxval > 255: two big-endian bytes per pixel, borrowed from the file.
    Words(&'a [u8]),
    /// P2: values parsed from the text (or an image's pixels, borrowed).
    Values(std::borrow::Cow<'a, [u16]>),
}

impl PgmRaster<'_> {
    /// Calls `f` with each row's cells (top row first), classifying pixel values through a
    /// lookup table built once from `classify`, so the cost per pixel is one table read.
    pub(crate) fn for_each_row<C: Copy>(
        &self,
        classify: impl Fn(u16) -> C,
        mut f: impl FnMut(&mut dyn Iterator<Item = C>),
    ) {
        let lut: Vec<C> = (0..=self.maxval).map(&classify).collect();
        let w = self.width;
        match &self.pixels {
            Pixels::Bytes(data) => {
                for row in data.chunks_exact(w) {
                    f(&mut row.iter().map(|&b| lut[b as usize]));
                }
            }
            Pixels::Words(data) => {
                for row in data.chunks_exact(2 * w) {
                    f(&mut row
                        .chunks_exact(2)
                        .map(|c| lut[u16::from_be_bytes([c[0], c[1]]) as usize]));
                }
            }
            Pixels::Values(values) => {
                // Values may come from a caller's image: classify any beyond maxval directly.
                for row in values.chunks_exact(w) {
                    f(&mut row
                        .iter()
                        .map(|&v| lut.get(v as usize).copied().unwrap_or_else(|| classify(v))));
                }
            }
        }
    }
}

/// Parses a PGM file's bytes. `path` is only used in error messages.
pub fn parse_pgm(bytes: &[u8], path: &str, limits: MapLimits) -> Result<GreyImage, MapError> {
    let raster = parse_pgm_raster(bytes, path, limits)?;
    let mut pixels = Vec::with_capacity(raster.width * raster.height);
    raster.for_each_row(|v| v, |row| pixels.extend(row));
    Ok(GreyImage {
        width: raster.width,
        height: raster.height,
        maxval: raster.maxval,
        pixels,
    })
}

/// Parses a PGM's header and checks its pixels (count, values within maxval); binary pixels
/// stay borrowed from `bytes`.
pub(crate) fn parse_pgm_raster<'a>(
    bytes: &'a [u8],
    path: &str,
    limits: MapLimits,
) -> Result<PgmRaster<'a>, MapError> {
    let binary = match bytes.get(0..2) {
        Some(b"P5") => true,
        Some(b"P2") => false,
        _ => {
            return Err(MapError::parse(
                path,
                1,
                "not a PGM image: the file must start with P5 (binary) or P2 (ASCII)",
            ))
        }
    };
    let mut h = Header {
        bytes,
        pos: 2,
        line: 1,
        path,
    };
    let width = h.number("width")?;
    let height = h.number("height")?;
    h.skip_space_and_comments();
    let maxval_line = h.line;
    let maxval = h.number("maxval")?;
    if maxval == 0 || maxval > 65535 {
        return Err(MapError::parse(
            path,
            maxval_line,
            format!("maxval {maxval} is invalid: it must be between 1 and 65535"),
        ));
    }
    let (width, height) = (
        usize::try_from(width).unwrap_or(usize::MAX),
        usize::try_from(height).unwrap_or(usize::MAX),
    );
    let n = limits.check(width, height)?;
    let maxval = maxval as u16;
    let pixels = if binary {
        // Exactly one whitespace byte separates the header from the raster.
        match bytes.get(h.pos) {
            Some(b) if b.is_ascii_whitespace() => h.pos += 1,
            _ => {
                return Err(MapError::parse(
                    path,
                    h.line,
                    "expected one whitespace byte after maxval",
                ))
            }
        }
        let bytes_per = if maxval > 255 { 2 } else { 1 };
        let data = &bytes[h.pos..];
        let expected = n * bytes_per;
        if data.len() < expected {
            return Err(MapError::Truncated {
                path: path.to_string(),
                expected,
                found: data.len(),
            });
        }
        let data = &data[..expected];
        let too_big = if bytes_per == 1 {
            data.iter().map(|&b| b as u16).find(|&v| v > maxval)
        } else {
            data.chunks_exact(2)
                .map(|c| u16::from_be_bytes([c[0], c[1]]))
                .find(|&v| v > maxval)
        };
        if let Some(bad) = too_big {
            return Err(MapError::parse(
                path,
                h.line,
                format!("pixel value {bad} exceeds maxval {maxval}"),
            ));
        }
        if bytes_per == 1 {
            Pixels::Bytes(data)
        } else {
            Pixels::Words(data)
        }
    } else {
        // Every value but the last takes a digit and a separator: a header cannot make the
        // reader reserve more than the file could hold.
        let room = bytes.len().saturating_sub(h.pos) / 2 + 1;
        let mut values = Vec::with_capacity(n.min(room));
        for k in 0..n {
            let line = {
                h.skip_space_and_comments();
                h.line
            };
            let v = h.number(&format!("pixel {k}"))?;
            if v > maxval as u64 {
                return Err(MapError::parse(
                    path,
                    line,
                    format!("pixel value {v} exceeds maxval {maxval}"),
                ));
            }
            values.push(v as u16);
        }
        Pixels::Values(values.into())
    };
    Ok(PgmRaster {
        width,
        height,
        maxval,
        pixels,
    })
}

/// Encodes an 8-bit image as binary P5 (`maxval` must be <= 255; larger values are clamped).
pub fn write_pgm_p5(width: usize, height: usize, maxval: u8, pixels_top_first: &[u8]) -> Vec<u8> {
    let mut out = format!("P5\n{width} {height}\n{maxval}\n").into_bytes();
    out.extend(pixels_top_first.iter().map(|&p| p.min(maxval)));
    out
}
