//! A small software rasteriser for looking at chart distance fields: an orthographic, z-buffered
//! view of the split surface coloured per pixel by the exact field (appendix A.1 at the pixel's
//! surface point, so kinks and centres are sharp even on coarse meshes), Lambert-shaded, written
//! as PNG by a minimal encoder (stored deflate blocks; no compression dependency).

use super::colormap::red_blue;
use super::densify::densify;
use super::fields::{cdf, dcdf};
use super::split::ChartSplit;
use glam::DVec3;

/// Which field a picture shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RenderField {
    /// The CDF.
    Cdf,
    /// The DCDF.
    Dcdf,
}

/// View and picture settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Camera azimuth around +z, degrees.
    pub azimuth_deg: f64,
    /// Camera elevation above the xy-plane, degrees.
    pub elevation_deg: f64,
    /// The field shown.
    pub field: RenderField,
    /// Densification factor (0: none).
    pub densify: u32,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            width: 512,
            height: 512,
            azimuth_deg: 35.0,
            elevation_deg: 25.0,
            field: RenderField::Cdf,
            densify: 0,
        }
    }
}

/// An RGB picture, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `3 · width · height` bytes.
    pub rgb: Vec<u8>,
}

/// Renders the field on the split surface.
pub fn render(split: &ChartSplit, opts: &RenderOptions) -> Image {
    let (w, h) = (opts.width.max(1), opts.height.max(1));
    let mut rgb = vec![255u8; 3 * w * h];
    let mut depth = vec![f64::NEG_INFINITY; w * h];
    let (az, el) = (opts.azimuth_deg.to_radians(), opts.elevation_deg.to_radians());
    // `view` points from the object towards the camera.
    let view = DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
    let right = DVec3::Z.cross(view).normalize_or(DVec3::X);
    let up = view.cross(right);
    let corners: Vec<DVec3> = split.cells.iter().flat_map(|c| c.quad.q).collect();
    let Some((lo, hi)) = crate::mesh::bounding_box(&corners) else {
        return Image { width: w, height: h, rgb };
    };
    let centre = (lo + hi) * 0.5;
    let radius = corners.iter().map(|p| p.distance(centre)).fold(0.0, f64::max).max(1e-300);
    let scale = 0.95 * 0.5 * w.min(h) as f64 / radius;
    let project = |p: DVec3| {
        let d = p - centre;
        (0.5 * w as f64 + d.dot(right) * scale, 0.5 * h as f64 - d.dot(up) * scale, d.dot(view))
    };
    let light = (view + up * 0.5 + right * 0.3).normalize();
    for (t, tri) in split.triangles.iter().enumerate() {
        if tri.area <= 0.0 {
            continue;
        }
        let pts = split.triangle_corners(t as u32);
        let s = pts.map(project);
        let area2 = (s[1].0 - s[0].0) * (s[2].1 - s[0].1) - (s[2].0 - s[0].0) * (s[1].1 - s[0].1);
        if area2.abs() < 1e-12 {
            continue;
        }
        let x0 = s.iter().map(|p| p.0).fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
        let x1 = (s.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max).ceil() as isize)
            .min(w as isize - 1);
        let y0 = s.iter().map(|p| p.1).fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
        let y1 = (s.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max).ceil() as isize)
            .min(h as isize - 1);
        if x1 < 0 || y1 < 0 {
            continue;
        }
        let shade = 0.35 + 0.65 * tri.normal.dot(light).abs();
        for py in y0..=y1 as usize {
            for px in x0..=x1 as usize {
                let (cx, cy) = (px as f64 + 0.5, py as f64 + 0.5);
                let e = |a: (f64, f64, f64), b: (f64, f64, f64)| {
                    (b.0 - a.0) * (cy - a.1) - (cx - a.0) * (b.1 - a.1)
                };
                let l = [e(s[1], s[2]) / area2, e(s[2], s[0]) / area2, e(s[0], s[1]) / area2];
                if l.iter().any(|&x| x < -1e-9) {
                    continue;
                }
                let z = l[0] * s[0].2 + l[1] * s[1].2 + l[2] * s[2].2;
                let k = py * w + px;
                if z <= depth[k] {
                    continue;
                }
                depth[k] = z;
                let p = pts[0] * l[0] + pts[1] * l[1] + pts[2] * l[2];
                let sc = split.coords_on(t as u32, p);
                let (mut c, mut d) = (cdf(sc.p), dcdf(sc.p));
                if opts.densify > 0 {
                    let ds = densify(1.0 - c, d, DVec3::ZERO, DVec3::ZERO, opts.densify);
                    (c, d) = (ds.cdf, ds.dcdf);
                }
                let v = if opts.field == RenderField::Cdf { c } else { d };
                let col = red_blue(v);
                for ch in 0..3 {
                    rgb[3 * k + ch] = (col[ch] as f64 * shade).round().clamp(0.0, 255.0) as u8;
                }
            }
        }
    }
    Image { width: w, height: h, rgb }
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut table = [0u32; 256];
    for (i, e) in table.iter_mut().enumerate() {
        let mut c = i as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
        *e = c;
    }
    !bytes.iter().fold(!0u32, |c, &b| table[((c ^ b as u32) & 0xff) as usize] ^ (c >> 8))
}

fn adler32(bytes: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for chunk in bytes.chunks(5552) {
        for &x in chunk {
            a += x as u32;
            b += a;
        }
        a %= 65521;
        b %= 65521;
    }
    (b << 16) | a
}

impl Image {
    /// The picture as a PNG file (8-bit RGB, no filtering, stored deflate blocks).
    pub fn to_png(&self) -> Vec<u8> {
        let mut raw = Vec::with_capacity((3 * self.width + 1) * self.height);
        for row in self.rgb.chunks(3 * self.width) {
            raw.push(0);
            raw.extend_from_slice(row);
        }
        let mut z = vec![0x78, 0x01];
        let blocks: Vec<&[u8]> = raw.chunks(65535).collect();
        for (i, b) in blocks.iter().enumerate() {
            z.push((i + 1 == blocks.len()) as u8);
            let len = b.len() as u16;
            z.extend_from_slice(&len.to_le_bytes());
            z.extend_from_slice(&(!len).to_le_bytes());
            z.extend_from_slice(b);
        }
        z.extend_from_slice(&adler32(&raw).to_be_bytes());
        let mut out = vec![0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
        let mut chunk = |kind: &[u8; 4], data: &[u8]| {
            out.extend_from_slice(&(data.len() as u32).to_be_bytes());
            let mut c = kind.to_vec();
            c.extend_from_slice(data);
            out.extend_from_slice(&c);
            out.extend_from_slice(&crc32(&c).to_be_bytes());
        };
        let mut ihdr = Vec::new();
        ihdr.extend_from_slice(&(self.width as u32).to_be_bytes());
        ihdr.extend_from_slice(&(self.height as u32).to_be_bytes());
        ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
        chunk(b"IHDR", &ihdr);
        chunk(b"IDAT", &z);
        chunk(b"IEND", &[]);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checksums_match_known_values() {
        assert_eq!(crc32(b"IEND"), 0xAE42_6082);
        assert_eq!(adler32(b"Wikipedia"), 0x11E6_0398);
    }
}
