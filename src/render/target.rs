//! An offscreen target (MSAA colour and depth, resolved colour; or one-sample colour and
//! depth) with readback to RGBA.

use super::{DEPTH_FORMAT, FrameTarget, RenderContext, RenderError, SAMPLE_COUNT};

/// Textures of one size.
pub struct OffscreenTarget {
    size: (u32, u32),
    samples: u32,
    /// The multisampled colour attachment; none with one sample (the image is drawn directly).
    color: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
    resolve_texture: wgpu::Texture,
    resolve: wgpu::TextureView,
    /// The resolved image viewed without sRGB decoding, where the adapter allows it.
    resolve_gamma: Option<wgpu::TextureView>,
    readback: wgpu::Buffer,
    padded_row: u32,
}

impl OffscreenTarget {
    /// Allocates a `size` target of `format` with `SAMPLE_COUNT` samples.
    pub fn new(
        ctx: &RenderContext,
        size: (u32, u32),
        format: wgpu::TextureFormat,
    ) -> Result<Self, RenderError> {
        Self::with_samples(ctx, size, format, SAMPLE_COUNT)
    }

    /// Allocates a `size` target of `format` with `samples` samples per pixel.
    pub fn with_samples(
        ctx: &RenderContext,
        size: (u32, u32),
        format: wgpu::TextureFormat,
        samples: u32,
    ) -> Result<Self, RenderError> {
        let (width, height) = size;
        let max = ctx.max_size();
        if !(16..=max).contains(&width) || !(16..=max).contains(&height) {
            return Err(RenderError::Size { width, height, max });
        }
        let extent = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let unorm = format.remove_srgb_suffix();
        let texture =
            |label: &str, format, samples, view_formats: &[wgpu::TextureFormat], usage| {
                ctx.device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: extent,
                    mip_level_count: 1,
                    sample_count: samples,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats,
                })
            };
        let color = (samples > 1).then(|| {
            texture(
                "msaa colour",
                format,
                samples,
                &[],
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let depth = texture(
            "depth",
            DEPTH_FORMAT,
            samples,
            &[],
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        )
        .create_view(&Default::default());
        let gamma = unorm != format && ctx.view_formats;
        let gamma_formats = if gamma {
            std::slice::from_ref(&unorm)
        } else {
            &[]
        };
        let resolve_texture = texture(
            "resolved colour",
            format,
            1,
            gamma_formats,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let resolve = resolve_texture.create_view(&Default::default());
        // The same bytes read without sRGB decoding: what a UI that works in gamma space
        // (egui) expects of an image it shows.
        let resolve_gamma = gamma.then(|| {
            resolve_texture.create_view(&wgpu::TextureViewDescriptor {
                format: Some(unorm),
                ..Default::default()
            })
        });
        let padded_row = padded_bytes_per_row(width);
        let readback = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(Self {
            size,
            samples,
            color,
            depth,
            resolve_texture,
            resolve,
            resolve_gamma,
            readback,
            padded_row,
        })
    }

    /// Size in pixels.
    pub fn size(&self) -> (u32, u32) {
        self.size
    }

    /// Samples per pixel of its attachments.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// The resolved image in its own (sRGB) format.
    pub fn color_view(&self) -> &wgpu::TextureView {
        &self.resolve
    }

    /// The resolved image viewed without sRGB decoding, for showing in a gamma-space UI;
    /// `None` where the adapter cannot view a texture in another format (or the target is not
    /// sRGB).
    pub fn display_view(&self) -> Option<&wgpu::TextureView> {
        self.resolve_gamma.as_ref()
    }

    /// The views to draw into.
    pub fn frame_target(&self) -> FrameTarget<'_> {
        let (color, resolve) = match &self.color {
            Some(msaa) => (msaa, Some(&self.resolve)),
            None => (&self.resolve, None),
        };
        FrameTarget {
            color,
            resolve,
            depth: &self.depth,
            size: self.size,
        }
    }

    /// Records the copy of the resolved image into the readback buffer.
    pub fn copy_to_readback(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.resolve_texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.size.1),
                },
            },
            wgpu::Extent3d {
                width: self.size.0,
                height: self.size.1,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Waits for the copy and returns the image (rows unpadded).
    pub fn read_rgba(&self, ctx: &RenderContext) -> Result<image::RgbaImage, RenderError> {
        let (sender, receiver) = std::sync::mpsc::channel();
        self.readback.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = sender.send(r);
        });
        ctx.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        receiver
            .recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let pixels = {
            let view = self
                .readback
                .get_mapped_range(..)
                .map_err(|e| RenderError::Readback(e.to_string()))?;
            unpad_rows(&view, self.size.0, self.size.1, self.padded_row)
        };
        self.readback.unmap();
        image::RgbaImage::from_raw(self.size.0, self.size.1, pixels)
            .ok_or_else(|| RenderError::Readback("buffer smaller than the image".into()))
    }
}

/// Bytes per row of an RGBA8 image of `width`, rounded up to what texture copies require.
pub fn padded_bytes_per_row(width: u32) -> u32 {
    let unpadded = width * 4;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    unpadded.div_ceil(align) * align
}

/// Drops the padding at the end of each row: the one place row padding is handled.
pub fn unpad_rows(padded: &[u8], width: u32, height: u32, padded_row: u32) -> Vec<u8> {
    let row = (width * 4) as usize;
    let stride = padded_row as usize;
    let mut out = Vec::with_capacity(row * height as usize);
    for r in 0..height as usize {
        let start = r * stride;
        if let Some(src) = padded.get(start..start + row) {
            out.extend_from_slice(src);
        }
    }
    out
}

/// PNG bytes of `image` (fast compression: snapshots are written often).
pub fn encode_png(image: &image::RgbaImage) -> Result<Vec<u8>, image::ImageError> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    )
    .write_image(
        image.as_raw(),
        image.width(),
        image.height(),
        image::ExtendedColorType::Rgba8,
    )?;
    Ok(out)
}

/// `image` as a compact PNG for embedding in a document: opaque RGB, best compression (slower
/// to write, a third smaller).
pub fn encode_png_compact(image: &image::RgbaImage) -> Result<Vec<u8>, image::ImageError> {
    use image::ImageEncoder;
    let rgb: Vec<u8> = image
        .as_raw()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Best,
        image::codecs::png::FilterType::Adaptive,
    )
    .write_image(
        &rgb,
        image.width(),
        image.height(),
        image::ExtendedColorType::Rgb8,
    )?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_is_removed_row_by_row() {
        let width = 3;
        let padded_row = padded_bytes_per_row(width);
        assert_eq!(padded_row, 256);
        let mut padded = vec![0u8; padded_row as usize * 2];
        for r in 0..2 {
            for b in 0..12 {
                padded[r * 256 + b] = (r * 100 + b) as u8;
            }
        }
        let out = unpad_rows(&padded, width, 2, padded_row);
        assert_eq!(out.len(), 24);
        assert_eq!(out[12], 100);
        assert_eq!(out[23], 111);
    }
}
