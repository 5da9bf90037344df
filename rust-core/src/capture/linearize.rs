//! Stored samples → linear intensities in [0, 1]: the sample type's maximum scales them and the
//! capture's [`Encoding`] (sRGB per IEC 61966-2-1, or linear) is undone through lookup tables.

use std::ops::Range;

use crate::capture::frame::{Frame, Samples};
use crate::color::{luminance, Encoding};

/// Maps stored samples to linear intensities in [0, 1] through lookup tables.
#[derive(Debug, Clone)]
pub(crate) struct Linearizer {
    encoding: Encoding,
    /// Tables of fixed length: indexing by a u8/u16 sample needs no bounds check.
    lut8: Option<Box<[f32; 256]>>,
    lut16: Option<Box<[f32; 65536]>>,
}

impl Linearizer {
    pub(crate) fn new(encoding: Encoding, frames: &[Frame], dark: Option<&Frame>) -> Linearizer {
        let all = || frames.iter().chain(dark);
        let decode = |v: usize, max: usize| encoding.decode(v as f32 / max as f32);
        let needs = |f: fn(&Samples) -> bool| all().any(|frame| f(&frame.samples));
        Linearizer {
            encoding,
            lut8: needs(|s| matches!(s, Samples::U8(_)))
                .then(|| Box::new(std::array::from_fn(|v| decode(v, 255)))),
            lut16: needs(|s| matches!(s, Samples::U16(_))).then(|| {
                let table: Box<[f32]> = (0..65536).map(|v| decode(v, 65535)).collect();
                table.try_into().expect("65536 entries")
            }),
        }
    }

    pub(crate) fn row(
        &self,
        frame: &Frame,
        row: usize,
        columns: Range<usize>,
        out: [&mut [f32]; 3],
    ) {
        let start = (row * frame.width + columns.start) * frame.channels;
        let end = start + columns.len() * frame.channels;
        match &frame.samples {
            Samples::U8(s) => {
                let lut = self.lut8.as_deref().expect("built for 8-bit frames");
                spread(&s[start..end], frame.channels, out, |v| lut[v as usize])
            }
            Samples::U16(s) => {
                let lut = self.lut16.as_deref().expect("built for 16-bit frames");
                spread(&s[start..end], frame.channels, out, |v| lut[v as usize])
            }
            Samples::F32(s) => spread(&s[start..end], frame.channels, out, |v| {
                self.encoding.decode(v)
            }),
        }
    }
}

fn spread<S: Copy>(
    samples: &[S],
    channels: usize,
    out: [&mut [f32]; 3],
    linear: impl Fn(S) -> f32,
) {
    let [red, green, blue] = out;
    if channels == 3 {
        for (((r, g), b), px) in red
            .iter_mut()
            .zip(green.iter_mut())
            .zip(blue.iter_mut())
            .zip(samples.chunks_exact(3))
        {
            (*r, *g, *b) = (linear(px[0]), linear(px[1]), linear(px[2]));
        }
    } else {
        for (((r, g), b), &v) in red
            .iter_mut()
            .zip(green.iter_mut())
            .zip(blue.iter_mut())
            .zip(samples)
        {
            let l = linear(v);
            (*r, *g, *b) = (l, l, l);
        }
    }
}

/// The linear grey of one frame, row-major: grey frames as they are, RGB frames as their
/// Rec. 709 luminance (for calibration images read outside a capture).
pub fn linear_grey(frame: &Frame, encoding: Encoding) -> Vec<f32> {
    let linearizer = Linearizer::new(encoding, std::slice::from_ref(frame), None);
    let width = frame.width;
    let mut rgb = [vec![0f32; width], vec![0f32; width], vec![0f32; width]];
    let mut grey = Vec::with_capacity(width * frame.height);
    for row in 0..frame.height {
        let [r, g, b] = &mut rgb;
        linearizer.row(frame, row, 0..width, [r, g, b]);
        if frame.channels == 1 {
            grey.extend_from_slice(&rgb[0]);
        } else {
            grey.extend((0..width).map(|i| luminance([rgb[0][i], rgb[1][i], rgb[2][i]])));
        }
    }
    grey
}
