//! Pictures for people, in one place: one pixel type ([`Picture`], 8-bit palette indices), one
//! way to lay pictures out ([`stacked`], [`side_by_side`]) and one encoder each for PNG and
//! looping GIF, both written with the picture's palette (plots' RGB bitmaps go through the same
//! PNG writer, [`encode_rgb_png`]). The tabletop renderer
//! ([`crate::render`]), chapter 3's episode pictures and the arm renderer of `babble render`
//! all draw through it (it lives in the lowest crate that draws).

use std::io::Cursor;

use crate::error::{Result, TableError};

/// An 8-bit indexed picture, row-major: each pixel is an index into the palette it is encoded
/// with.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// `height * width` palette indices.
    pub pixels: Vec<u8>,
}

impl Picture {
    /// A picture filled with palette index `index`.
    pub fn filled(width: usize, height: usize, index: u8) -> Self {
        Self { width, height, pixels: vec![index; width * height] }
    }

    /// The palette index at column `x`, row `y` (`None` outside the picture).
    pub fn at(&self, x: usize, y: usize) -> Option<u8> {
        (x < self.width && y < self.height).then(|| self.pixels[y * self.width + x])
    }

    /// Copies `src` in with its top-left corner at `(x0, y0)`, clipped to this picture.
    pub fn blit(&mut self, src: &Picture, x0: usize, y0: usize) {
        let w = src.width.min(self.width.saturating_sub(x0));
        for r in 0..src.height.min(self.height.saturating_sub(y0)) {
            let dst = (y0 + r) * self.width + x0;
            self.pixels[dst..dst + w].copy_from_slice(&src.pixels[r * src.width..r * src.width + w]);
        }
    }

    /// Fills the rectangle of `w x h` px at `(x0, y0)` (clipped) with `index`.
    pub fn fill_rect(&mut self, x0: usize, y0: usize, w: usize, h: usize, index: u8) {
        for y in y0..(y0 + h).min(self.height) {
            let row = y * self.width;
            self.pixels[row + x0.min(self.width)..row + (x0 + w).min(self.width)].fill(index);
        }
    }

    /// The pixels as 8-bit RGB triples by `palette` (an index past its end wraps around).
    pub fn rgb(&self, palette: &[[u8; 3]]) -> Vec<u8> {
        self.pixels.iter().flat_map(|&i| palette[usize::from(i) % palette.len().max(1)]).collect()
    }
}

/// The 256 greys: index `g` is the colour `(g, g, g)`, so a grey picture's bytes are its
/// indices.
pub fn grey_palette() -> Vec<[u8; 3]> {
    (0..=255u8).map(|g| [g, g, g]).collect()
}

/// `panels` top to bottom (each as wide as it is, the picture as wide as the widest), `gap` px
/// of index `fill` between two panels and around narrower ones.
pub fn stacked(panels: &[Picture], gap: usize, fill: u8) -> Picture {
    let w = panels.iter().map(|p| p.width).max().unwrap_or(1);
    let h = panels.iter().map(|p| p.height).sum::<usize>() + gap * panels.len().saturating_sub(1);
    let mut out = Picture::filled(w, h.max(1), fill);
    let mut y0 = 0;
    for p in panels {
        out.blit(p, 0, y0);
        y0 += p.height + gap;
    }
    out
}

/// `panels` left to right (the picture as high as the highest), `gap` px of index `fill`
/// between two panels and under lower ones.
pub fn side_by_side(panels: &[Picture], gap: usize, fill: u8) -> Picture {
    let h = panels.iter().map(|p| p.height).max().unwrap_or(1);
    let w = panels.iter().map(|p| p.width).sum::<usize>() + gap * panels.len().saturating_sub(1);
    let mut out = Picture::filled(w.max(1), h, fill);
    let mut x0 = 0;
    for p in panels {
        out.blit(p, x0, 0);
        x0 += p.width + gap;
    }
    out
}

fn encode_error(format: &'static str) -> impl Fn(String) -> TableError {
    move |message| TableError::Encode { format, message }
}

/// `picture` as an indexed 8-bit PNG with `palette` (at most 256 colours).
pub fn encode_png(picture: &Picture, palette: &[[u8; 3]]) -> Result<Vec<u8>> {
    check_palette(palette, "png")?;
    let flat = palette.iter().flatten().copied().collect();
    png_bytes(picture.width, picture.height, Some(flat), &picture.pixels)
}

/// 8-bit RGB triples (`width * height * 3` bytes, row-major: a plot's bitmap) as a PNG.
pub fn encode_rgb_png(rgb: &[u8], width: usize, height: usize) -> Result<Vec<u8>> {
    if rgb.len() != width * height * 3 {
        let message = format!("{} bytes are not {width} x {height} RGB pixels", rgb.len());
        return Err(encode_error("png")(message));
    }
    png_bytes(width, height, None, rgb)
}

/// The one PNG writer: indexed with `palette`, or RGB without one.
fn png_bytes(width: usize, height: usize, palette: Option<Vec<u8>>, data: &[u8]) -> Result<Vec<u8>> {
    let err = encode_error("png");
    let (Ok(w), Ok(h)) = (u32::try_from(width), u32::try_from(height)) else {
        return Err(err(format!("{width} x {height} px is too large")));
    };
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(Cursor::new(&mut bytes), w, h);
        enc.set_depth(png::BitDepth::Eight);
        match palette {
            Some(palette) => {
                enc.set_color(png::ColorType::Indexed);
                enc.set_palette(palette);
            }
            None => enc.set_color(png::ColorType::Rgb),
        }
        let mut writer = enc.write_header().map_err(|e| err(e.to_string()))?;
        writer.write_image_data(data).map_err(|e| err(e.to_string()))?;
        writer.finish().map_err(|e| err(e.to_string()))?;
    }
    Ok(bytes)
}

/// `frames` (all the same size) as an endlessly looping GIF with `palette` (at most 256
/// colours), each shown for `delay` seconds (rounded to the GIF's 1/100 s, at least 1/100 s).
pub fn encode_gif(frames: &[Picture], palette: &[[u8; 3]], delay: f64) -> Result<Vec<u8>> {
    let err = encode_error("gif");
    check_palette(palette, "gif")?;
    let Some(first) = frames.first() else { return Err(err("no frames to encode".into())) };
    let (w, h) = (u16::try_from(first.width), u16::try_from(first.height));
    let (Ok(w), Ok(h)) = (w, h) else {
        return Err(err(format!(
            "frame {} x {} px exceeds the GIF limit of 65535",
            first.width, first.height
        )));
    };
    let flat: Vec<u8> = palette.iter().flatten().copied().collect();
    let centis = (delay * 100.0).round().clamp(1.0, f64::from(u16::MAX)) as u16;
    let mut bytes = Vec::new();
    {
        let gif_err = |e: gif::EncodingError| err(e.to_string());
        let mut enc = gif::Encoder::new(&mut bytes, w, h, &flat).map_err(gif_err)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
        for (i, f) in frames.iter().enumerate() {
            if (f.width, f.height) != (first.width, first.height) {
                return Err(err(format!(
                    "frame {i} is {} x {} px, frame 0 is {} x {}",
                    f.width, f.height, first.width, first.height
                )));
            }
            let mut frame = gif::Frame::from_indexed_pixels(w, h, f.pixels.as_slice(), None);
            frame.delay = centis;
            enc.write_frame(&frame).map_err(gif_err)?;
        }
    }
    Ok(bytes)
}

fn check_palette(palette: &[[u8; 3]], format: &'static str) -> Result<()> {
    if (1..=256).contains(&palette.len()) {
        Ok(())
    } else {
        Err(encode_error(format)(format!("a palette has 1 to 256 colours, this one {}", palette.len())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_by_one(a: u8, b: u8) -> Picture {
        Picture { width: 2, height: 1, pixels: vec![a, b] }
    }

    #[test]
    fn stacked_and_side_by_side_put_the_gap_between_panels_only() {
        let s = stacked(&[two_by_one(1, 2), two_by_one(3, 4)], 1, 9);
        assert_eq!((s.width, s.height, s.pixels.clone()), (2, 3, vec![1, 2, 9, 9, 3, 4]));
        let wide = Picture::filled(3, 1, 5);
        let s = stacked(&[two_by_one(1, 2), wide], 0, 9);
        assert_eq!(s.pixels, vec![1, 2, 9, 5, 5, 5], "a narrower panel is padded with the fill");
        let s = side_by_side(&[two_by_one(1, 2), two_by_one(3, 4)], 2, 9);
        assert_eq!((s.width, s.height, s.pixels), (6, 1, vec![1, 2, 9, 9, 3, 4]));
    }

    /// Width, height and RGB bytes of a PNG.
    fn decode_png(png: Vec<u8>) -> (u32, u32, Vec<u8>) {
        let mut decoder = png::Decoder::new(Cursor::new(png));
        decoder.set_transformations(png::Transformations::EXPAND);
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        (info.width, info.height, buf[..info.buffer_size()].to_vec())
    }

    #[test]
    fn the_png_and_gif_decode_to_the_palette_colours_of_the_pixels() {
        let palette = [[10, 20, 30], [200, 100, 0], [1, 2, 3]];
        let pic = Picture { width: 3, height: 2, pixels: vec![0, 1, 2, 2, 1, 0] };
        assert_eq!(decode_png(encode_png(&pic, &palette).unwrap()), (3, 2, pic.rgb(&palette)));
        let rgb = pic.rgb(&palette);
        assert_eq!(decode_png(encode_rgb_png(&rgb, 3, 2).unwrap()), (3, 2, rgb), "an RGB bitmap's PNG");
        let gif = encode_gif(&[pic.clone(), pic.clone()], &palette, 0.05).unwrap();
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::Indexed);
        let mut decoder = options.read_info(Cursor::new(gif)).unwrap();
        let mut frames = 0;
        while let Some(frame) = decoder.read_next_frame().unwrap() {
            assert_eq!((frame.width, frame.height, frame.delay), (3, 2, 5));
            assert_eq!(&frame.buffer[..], pic.pixels.as_slice());
            frames += 1;
        }
        assert_eq!(frames, 2);
    }

    #[test]
    fn frames_of_different_sizes_and_oversized_palettes_are_refused() {
        let err =
            encode_gif(&[two_by_one(0, 0), Picture::filled(3, 1, 0)], &grey_palette(), 0.1).unwrap_err();
        assert!(err.to_string().contains("frame 1 is 3 x 1 px"), "{err}");
        let too_many = vec![[0, 0, 0]; 257];
        assert!(encode_png(&two_by_one(0, 0), &too_many).is_err());
        assert!(encode_gif(&[], &grey_palette(), 0.1).is_err());
        let err = encode_rgb_png(&[0; 5], 1, 2).unwrap_err();
        assert!(err.to_string().contains("5 bytes are not 1 x 2 RGB pixels"), "{err}");
    }
}
