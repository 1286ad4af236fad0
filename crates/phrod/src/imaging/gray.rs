//! Grayscale images with intensities in [0, 1]: the targets a scan images and the frames it
//! rebuilds, read from and written to 8- or 16-bit PNG.

use std::path::Path;

/// A grayscale image, row-major from the top row, intensities in [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct Gray {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Intensities, `width * height`, row by row from the top.
    pub pixels: Vec<f64>,
}

/// An image that cannot be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImageError {
    /// The file could not be opened or written.
    #[error("image file `{path}`: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a PNG this reader takes.
    #[error("image file `{path}` is not a readable PNG: {reason}")]
    Format {
        /// The path.
        path: String,
        /// What is wrong.
        reason: String,
    },
}

/// Most pixels of a target image (16 megapixels, 4096 x 4096).
pub const MAX_PIXELS: usize = 1 << 24;

/// A PNG decoder's error in words (its format errors print the decoder's own structures).
fn png_message(e: png::DecodingError) -> String {
    match e {
        png::DecodingError::IoError(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            "the file ends too early (truncated)".into()
        }
        png::DecodingError::IoError(e) => e.to_string(),
        png::DecodingError::Format(_) => {
            "it is not a valid PNG (a corrupt or truncated file)".into()
        }
        png::DecodingError::Parameter(e) => e.to_string(),
        png::DecodingError::LimitsExceeded => {
            format!("it decodes to more than the {MAX_PIXELS} pixels a target may have")
        }
    }
}

impl Gray {
    /// A black image.
    pub fn new(width: usize, height: usize) -> Self {
        Gray {
            width,
            height,
            pixels: vec![0.0; width * height],
        }
    }

    /// The intensity at column `x`, row `y`.
    pub fn at(&self, x: usize, y: usize) -> f64 {
        self.pixels[y * self.width + x]
    }

    /// The pixel that covers (u, v) in [0, 1]^2 (u across from the left edge, v down from the
    /// top edge; a pixel is a uniform square); outside the image: 0.
    pub fn nearest(&self, u: f64, v: f64) -> f64 {
        if !(0.0..=1.0).contains(&u) || !(0.0..=1.0).contains(&v) {
            return 0.0;
        }
        let x = ((u * self.width as f64) as usize).min(self.width - 1);
        let y = ((v * self.height as f64) as usize).min(self.height - 1);
        self.at(x, y)
    }

    /// Read a PNG (grayscale, gray with alpha, RGB or RGBA; 8 or 16 bits; colour is turned
    /// into luma 0.299 R + 0.587 G + 0.114 B, alpha dropped), of at most [`MAX_PIXELS`].
    pub fn read_png(path: &Path) -> Result<Self, ImageError> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| ImageError::Io {
            path: name.clone(),
            source,
        })?;
        Self::decode(&bytes).map_err(|reason| ImageError::Format { path: name, reason })
    }

    /// A PNG's bytes as an image ([`Gray::read_png`]); the error says what is wrong in words.
    pub fn from_png(bytes: &[u8]) -> Result<Self, ImageError> {
        Self::decode(bytes).map_err(|reason| ImageError::Format {
            path: "(bytes)".into(),
            reason,
        })
    }

    /// The decoding of [`Self::from_png`]: the size is read from the header and bounded before
    /// anything is decompressed (a few hundred kilobytes of PNG can hold gigabytes of pixels).
    fn decode(bytes: &[u8]) -> Result<Self, String> {
        let mut decoder = png::Decoder::new_with_limits(
            std::io::Cursor::new(bytes),
            png::Limits {
                bytes: 8 * MAX_PIXELS,
            },
        );
        decoder.set_transformations(png::Transformations::EXPAND);
        let mut reader = decoder.read_info().map_err(png_message)?;
        let (w, h) = (reader.info().width as usize, reader.info().height as usize);
        if w == 0 || h == 0 {
            return Err("it has no pixels".into());
        }
        if w.saturating_mul(h) > MAX_PIXELS {
            return Err(format!(
                "it is {w} x {h} pixels, more than the {MAX_PIXELS} a target may have (scale it down)"
            ));
        }
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).map_err(png_message)?;
        let (width, height) = (info.width as usize, info.height as usize);
        let channels = info.color_type.samples();
        let (depth, max) = match info.bit_depth {
            png::BitDepth::Eight => (1, 255.0),
            png::BitDepth::Sixteen => (2, 65535.0),
            other => {
                return Err(format!(
                    "its bit depth {} is not 8 or 16 after expansion",
                    other as u8
                ))
            }
        };
        let sample = |i: usize| -> f64 {
            if depth == 1 {
                buf[i] as f64 / max
            } else {
                u16::from_be_bytes([buf[2 * i], buf[2 * i + 1]]) as f64 / max
            }
        };
        let mut pixels = Vec::with_capacity(width * height);
        for p in 0..width * height {
            let b = p * channels;
            pixels.push(match channels {
                1 | 2 => sample(b),
                _ => 0.299 * sample(b) + 0.587 * sample(b + 1) + 0.114 * sample(b + 2),
            });
        }
        Ok(Gray {
            width,
            height,
            pixels,
        })
    }

    /// Write as an 8-bit grayscale PNG (intensities clamped to [0, 1]).
    pub fn write_png(&self, path: &Path) -> Result<(), ImageError> {
        let io = |source| ImageError::Io {
            path: path.display().to_string(),
            source,
        };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut encoder = png::Encoder::new(
            std::io::BufWriter::new(file),
            self.width as u32,
            self.height as u32,
        );
        encoder.set_color(png::ColorType::Grayscale);
        encoder.set_depth(png::BitDepth::Eight);
        let bytes: Vec<u8> = self
            .pixels
            .iter()
            .map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
            .collect();
        let encoding = |e: png::EncodingError| io(std::io::Error::other(e.to_string()));
        let mut writer = encoder.write_header().map_err(encoding)?;
        writer.write_image_data(&bytes).map_err(encoding)?;
        writer.finish().map_err(encoding)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trip_keeps_8_bit_values() {
        let mut g = Gray::new(5, 3);
        for (i, p) in g.pixels.iter_mut().enumerate() {
            *p = i as f64 / 14.0;
        }
        let dir = std::env::temp_dir().join(format!("phrod-gray-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("g.png");
        g.write_png(&path).unwrap();
        let back = Gray::read_png(&path).unwrap();
        assert_eq!((back.width, back.height), (5, 3));
        for (a, b) in g.pixels.iter().zip(&back.pixels) {
            assert!((a - b).abs() <= 0.5 / 255.0 + 1e-12);
        }
        std::fs::remove_dir_all(&dir).ok();
        let e = Gray::read_png(Path::new("/nonexistent/x.png")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/x.png"));
    }

    #[test]
    fn nearest_takes_the_covering_pixel_and_is_zero_outside() {
        let mut g = Gray::new(2, 2);
        g.pixels = vec![0.0, 1.0, 0.5, 0.25];
        assert_eq!(g.nearest(0.1, 0.1), 0.0);
        assert_eq!(g.nearest(0.9, 0.1), 1.0);
        assert_eq!(g.nearest(0.1, 0.9), 0.5);
        assert_eq!(g.nearest(1.0, 1.0), 0.25);
        assert_eq!(g.nearest(1.5, 0.5), 0.0);
    }
}
