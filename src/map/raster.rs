//! Map images: PGM (P2, P5, 8 and 16 bit), PNG and BMP decoded by the `image` crate, and
//! the PGM / PNG writers.
//!
//! Decoding is bounded before any pixel buffer is allocated: the declared size must pass
//! [`MapLimits::check`], an uncompressed PNM must hold the bytes its header promises (a
//! header declaring 50000 x 50000 over a few bytes is refused at once), and the compressed
//! formats decode under an allocation limit of [`MAX_BYTES_PER_CELL`] bytes per allowed cell.
//! A PNM whose maxval is not 255 or 65535 is rescaled to the full range by the decoder
//! (rounded), as map_server's image library does; a sample above maxval reads as white.
//!
//! **Advanced API**: the format's parts for tests and tools; load a map with [`crate::load_map`].

use super::{MapError, MapLimits};
use image::codecs::bmp::BmpDecoder;
use image::codecs::png::{PngDecoder, PngEncoder};
use image::codecs::pnm::{PnmDecoder, SampleEncoding};
use image::{DynamicImage, ExtendedColorType, ImageDecoder, ImageEncoder, Limits};
use std::io::Cursor;

/// Largest decoded image buffer allowed per cell of [`MapLimits::max_cells`] (bytes): a
/// 16-bit RGBA pixel.
pub const MAX_BYTES_PER_CELL: u64 = 8;

/// The image formats a map may be stored in, told apart by their first bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageKind {
    /// Netpbm (`P1`..`P7`; map images are greyscale P2 / P5).
    Pnm,
    /// PNG (grey, grey + alpha, RGB, RGBA, palette; 8 or 16 bit).
    Png,
    /// Windows bitmap.
    Bmp,
}

impl ImageKind {
    /// The kind of an image file from its first bytes; `None` for anything else.
    pub fn sniff(bytes: &[u8]) -> Option<Self> {
        match bytes {
            [b'P', b'1'..=b'7', ..] => Some(Self::Pnm),
            [0x89, b'P', b'N', b'G', ..] => Some(Self::Png),
            [b'B', b'M', ..] => Some(Self::Bmp),
            _ => None,
        }
    }
}

fn decode_error(path: &str, e: impl std::fmt::Display) -> MapError {
    // One line, cut short: a decoder's message may quote what it read.
    let text = e.to_string().replace(['\n', '\r'], " ");
    let message = match text.char_indices().nth(160) {
        Some((k, _)) => format!("{}...", &text[..k]),
        None => text,
    };
    MapError::Image {
        path: path.to_string(),
        message,
    }
}

/// Decodes a map image's bytes (PGM, PNG or BMP, told apart by their first bytes). `path`
/// is only used in error messages.
pub fn decode_image(bytes: &[u8], path: &str, limits: MapLimits) -> Result<DynamicImage, MapError> {
    let err = |e: image::ImageError| decode_error(path, e);
    match ImageKind::sniff(bytes) {
        Some(ImageKind::Pnm) => {
            let mut rest = bytes;
            let (total, samples, ascii) = {
                let d = PnmDecoder::new(&mut rest).map_err(err)?;
                check_size(d.dimensions(), limits)?;
                let samples = d.total_bytes() / u64::from(d.color_type().bytes_per_pixel())
                    * u64::from(d.color_type().channel_count());
                let ascii = d.subtype().sample_encoding() == SampleEncoding::Ascii;
                (d.total_bytes(), samples, ascii)
            };
            // Every ASCII sample but the last takes a digit and a separator; a binary raster
            // takes its bytes.
            let room = rest.len() as u64;
            let fits = if ascii {
                samples <= room / 2 + 1
            } else {
                total <= room
            };
            if !fits {
                return Err(MapError::Truncated {
                    path: path.to_string(),
                    expected: if ascii { 2 * samples - 1 } else { total } as usize,
                    found: rest.len(),
                });
            }
            let d = PnmDecoder::new(bytes).map_err(err)?;
            DynamicImage::from_decoder(d).map_err(err)
        }
        Some(ImageKind::Png) => {
            let mut d =
                PngDecoder::with_limits(Cursor::new(bytes), decode_limits(limits)).map_err(err)?;
            check_size(d.dimensions(), limits)?;
            d.set_limits(decode_limits(limits)).map_err(err)?;
            DynamicImage::from_decoder(d).map_err(err)
        }
        Some(ImageKind::Bmp) => {
            let mut d = BmpDecoder::new(Cursor::new(bytes)).map_err(err)?;
            check_size(d.dimensions(), limits)?;
            d.set_limits(decode_limits(limits)).map_err(err)?;
            DynamicImage::from_decoder(d).map_err(err)
        }
        None => Err(MapError::parse(
            path,
            1,
            "not a map image: expected a PGM (P2 / P5), PNG or BMP file",
        )),
    }
}

fn check_size((w, h): (u32, u32), limits: MapLimits) -> Result<usize, MapError> {
    limits.check(w as usize, h as usize)
}

fn decode_limits(limits: MapLimits) -> Limits {
    let mut l = Limits::default();
    l.max_alloc = Some((limits.max_cells as u64).saturating_mul(MAX_BYTES_PER_CELL));
    l
}

/// The pixels of a map image as map_server reads them: per pixel, the sum of the colour
/// channels (grey: one; RGB: three) and the alpha value where the image has one, on a scale
/// of `0..=maxval`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelFormat {
    /// Colour channels averaged (1 or 3).
    pub colours: u32,
    /// Whether a fourth value is alpha (`maxval` = opaque).
    pub alpha: bool,
    /// Full scale of each channel (255 or 65535).
    pub maxval: u32,
}

/// Calls `f(row, col, colour_sum, alpha)` for every pixel of `image`, rows top first;
/// `alpha` is `None` for images without an alpha channel. Returns the format the values are
/// in.
pub fn for_each_pixel(
    image: &DynamicImage,
    mut f: impl FnMut(usize, usize, u32, Option<u32>),
) -> PixelFormat {
    let format = pixel_format(image);
    let w = image.width() as usize;
    let colours = format.colours as usize;
    let per = colours + usize::from(format.alpha);
    fn rows<T: Copy + Into<u32>>(
        data: &[T],
        w: usize,
        per: usize,
        colours: usize,
        f: &mut impl FnMut(usize, usize, u32, Option<u32>),
    ) {
        for (row, line) in data.chunks_exact((w * per).max(1)).enumerate() {
            for (col, px) in line.chunks_exact(per).enumerate() {
                let sum = px[..colours].iter().map(|&v| v.into()).sum();
                f(row, col, sum, (per > colours).then(|| px[per - 1].into()));
            }
        }
    }
    if let Some(s) = image.as_flat_samples_u8() {
        rows(s.samples, w, per, colours, &mut f);
    } else if let Some(s) = image.as_flat_samples_u16() {
        rows(s.samples, w, per, colours, &mut f);
    } else {
        rows(&image.to_rgba16(), w, per, colours, &mut f);
    }
    format
}

/// The format [`for_each_pixel`] reports for `image`.
pub fn pixel_format(image: &DynamicImage) -> PixelFormat {
    let c = image.color();
    if image.as_flat_samples_u8().is_none() && image.as_flat_samples_u16().is_none() {
        // Other sample types are visited as 16-bit RGBA.
        return PixelFormat {
            colours: 3,
            alpha: true,
            maxval: 65535,
        };
    }
    PixelFormat {
        colours: if c.has_color() { 3 } else { 1 },
        alpha: c.has_alpha(),
        maxval: if image.as_flat_samples_u16().is_some() {
            65535
        } else {
            255
        },
    }
}

/// Encodes an 8-bit greyscale image as binary P5 (`maxval` must be <= 255; larger pixel
/// values are clamped).
pub fn write_pgm_p5(width: usize, height: usize, maxval: u8, pixels_top_first: &[u8]) -> Vec<u8> {
    let mut out = format!("P5\n{width} {height}\n{maxval}\n").into_bytes();
    out.extend(pixels_top_first.iter().map(|&p| p.min(maxval)));
    out
}

/// Encodes an 8-bit image as PNG: greyscale (`alpha` false, one byte per pixel) or
/// greyscale + alpha (two bytes per pixel, grey then alpha), top row first.
pub fn write_png(
    width: usize,
    height: usize,
    alpha: bool,
    pixels_top_first: &[u8],
) -> Result<Vec<u8>, MapError> {
    let mut out = Vec::new();
    let colour = if alpha {
        ExtendedColorType::La8
    } else {
        ExtendedColorType::L8
    };
    let (w, h) = (
        u32::try_from(width).map_err(|_| too_wide(width, height))?,
        u32::try_from(height).map_err(|_| too_wide(width, height))?,
    );
    PngEncoder::new(&mut out)
        .write_image(pixels_top_first, w, h, colour)
        .map_err(|e| decode_error("PNG image", e))?;
    Ok(out)
}

fn too_wide(width: usize, height: usize) -> MapError {
    MapError::TooLarge {
        width,
        height,
        max_cells: u32::MAX as usize,
    }
}
