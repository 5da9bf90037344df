//! Decoding one image file into its stored samples: PNG, TIFF or JPEG, 8- or 16-bit (or 32-bit
//! float), grey or RGB, alpha dropped; the samples stay in their native type until linearised
//! ([`crate::capture::linearize`]).

use std::path::Path;

use crate::error::{Error, Result};

/// Stored samples of one image, in their native type.
#[derive(Debug, Clone, PartialEq)]
pub enum Samples {
    /// 8-bit samples, full scale 255.
    U8(Vec<u8>),
    /// 16-bit samples, full scale 65535.
    U16(Vec<u16>),
    /// Float samples, full scale 1.
    F32(Vec<f32>),
}

/// One decoded image: `channels` (1 or 3) interleaved samples per pixel, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Samples per pixel: 1 (grey) or 3 (RGB).
    pub channels: usize,
    /// The samples, interleaved per pixel.
    pub samples: Samples,
}

/// The decoder of the image file at `path`, its header read.
fn decoder(path: &Path) -> Result<impl image::ImageDecoder> {
    let image_error = |message: String| Error::Image {
        path: path.to_owned(),
        message,
    };
    let file = crate::input::open(path).map_err(|e| Error::io(path, e))?;
    image::ImageReader::new(std::io::BufReader::new(file))
        .with_guessed_format()
        .map_err(|e| image_error(format!("cannot read: {e}")))?
        .into_decoder()
        .map_err(|e| image_error(format!("cannot decode image: {e}")))
}

impl Frame {
    /// Decodes an image file (PNG, TIFF, JPEG), dropping alpha.
    pub fn read(path: &Path) -> Result<Frame> {
        use image::ImageDecoder;
        let decoder = decoder(path)?;
        // A header may state any size: its samples are admitted by the memory budget first.
        crate::budget::admit(&crate::budget::Estimate::new(
            format!("decoding {}", path.display()),
            decoder.total_bytes(),
        ))?;
        let decoded = image::DynamicImage::from_decoder(decoder).map_err(|e| Error::Image {
            path: path.to_owned(),
            message: format!("cannot decode image: {e}"),
        })?;
        Ok(Frame::from_dynamic(decoded))
    }

    /// The bytes the image at `path` decodes to, from its header alone (nothing is decoded).
    pub fn decoded_bytes(path: &Path) -> Result<u64> {
        Ok(Frame::header(path)?.2)
    }

    /// `(width, height, decoded bytes)` of the image at `path`, from its header alone.
    pub fn header(path: &Path) -> Result<(usize, usize, u64)> {
        use image::ImageDecoder;
        let decoder = decoder(path)?;
        let (width, height) = decoder.dimensions();
        Ok((width as usize, height as usize, decoder.total_bytes()))
    }

    fn from_dynamic(image: image::DynamicImage) -> Frame {
        use image::DynamicImage as D;
        let (width, height) = (image.width() as usize, image.height() as usize);
        let (channels, samples) = match image {
            D::ImageLuma8(i) => (1, Samples::U8(i.into_raw())),
            D::ImageLuma16(i) => (1, Samples::U16(i.into_raw())),
            D::ImageLumaA8(_) => (1, Samples::U8(image.to_luma8().into_raw())),
            D::ImageLumaA16(_) => (1, Samples::U16(image.to_luma16().into_raw())),
            D::ImageRgb8(i) => (3, Samples::U8(i.into_raw())),
            D::ImageRgb16(i) => (3, Samples::U16(i.into_raw())),
            D::ImageRgba8(_) => (3, Samples::U8(image.to_rgb8().into_raw())),
            D::ImageRgba16(_) => (3, Samples::U16(image.to_rgb16().into_raw())),
            D::ImageRgb32F(i) => (3, Samples::F32(i.into_raw())),
            other => (3, Samples::F32(other.to_rgb32f().into_raw())),
        };
        Frame {
            width,
            height,
            channels,
            samples,
        }
    }
}

impl Frame {
    /// Samples at the full scale of their type (255, 65535, or ≥ 1 for floats): clipped.
    pub fn saturated_samples(&self) -> usize {
        match &self.samples {
            Samples::U8(s) => s.iter().filter(|&&v| v == u8::MAX).count(),
            Samples::U16(s) => s.iter().filter(|&&v| v == u16::MAX).count(),
            Samples::F32(s) => s.iter().filter(|&&v| v >= 1.0).count(),
        }
    }

    pub(crate) fn samples_len(&self) -> usize {
        match &self.samples {
            Samples::U8(s) => s.len(),
            Samples::U16(s) => s.len(),
            Samples::F32(s) => s.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    //! Bounded fuzzing of the image loader: any bytes under an image's name decode or fail with
    //! an error naming the file, never a panic; the size read from the header is the size
    //! decoded.
    use proptest::prelude::*;

    use super::*;

    fn png(width: u32, height: u32) -> Vec<u8> {
        let image = image::RgbImage::from_fn(width, height, |x, y| {
            image::Rgb([(x * 7) as u8, (y * 13) as u8, (x ^ y) as u8])
        });
        let mut bytes = Vec::new();
        image
            .write_to(
                &mut std::io::Cursor::new(&mut bytes),
                image::ImageFormat::Png,
            )
            .unwrap();
        bytes
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        #[test]
        fn corrupted_images_decode_or_fail_with_their_name(
            flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
            cut in any::<prop::sample::Index>(),
            truncate in any::<bool>(),
        ) {
            let mut bytes = png(23, 17);
            for (at, value) in flips {
                let i = at.index(bytes.len());
                bytes[i] = value;
            }
            if truncate {
                bytes.truncate(cut.index(bytes.len()));
            }
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("led_0.png");
            std::fs::write(&path, &bytes).unwrap();
            match Frame::read(&path) {
                Ok(frame) => {
                    let decoded = Frame::decoded_bytes(&path).unwrap();
                    let bytes_per_sample = match frame.samples {
                        Samples::U8(_) => 1,
                        Samples::U16(_) => 2,
                        Samples::F32(_) => 4,
                    };
                    prop_assert!(frame.width * frame.height * frame.channels * bytes_per_sample <= decoded as usize);
                }
                Err(e) => prop_assert!(e.to_string().contains("led_0.png"), "{e}"),
            }
        }
    }
}
