//! A small software rasteriser (orthographic camera, z-buffer, flat Lambert shading, 2×2
//! supersampling) that draws a model's visual geometry to a PNG file.

use std::path::Path;

use nalgebra::{Point3, Vector3};
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder};

use crate::collision::urdf_to_parry;
use crate::error::{Error, Result};
use crate::model::{GeometryShape, Model};
use crate::Pose;

/// Camera settings.
#[derive(Debug, Clone, Copy)]
pub struct View {
    /// Image width (pixels).
    pub width: u32,
    /// Image height (pixels).
    pub height: u32,
    /// Azimuth of the camera about the vertical axis (deg; 0 = camera on +x looking back).
    pub azimuth_deg: f64,
    /// Elevation of the camera above the horizontal plane (deg).
    pub elevation_deg: f64,
}

impl Default for View {
    fn default() -> Self {
        View {
            width: 640,
            height: 480,
            azimuth_deg: 35.0,
            elevation_deg: 20.0,
        }
    }
}

/// An RGB image.
#[derive(Debug, Clone)]
pub struct Image {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// Row-major RGB bytes.
    pub rgb: Vec<u8>,
}

impl Image {
    /// Writes the image as PNG.
    pub fn save_png(&self, path: &Path) -> Result<()> {
        let file = std::fs::File::create(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), self.width, self.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc
            .write_header()
            .map_err(|e| Error::Render(e.to_string()))?;
        w.write_image_data(&self.rgb)
            .map_err(|e| Error::Render(e.to_string()))
    }
}

/// A coloured triangle in world coordinates, for drawing things that are not models (sample
/// points, approach directions, distance maps) with the same camera and shading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tri {
    /// Corners.
    pub p: [Point3<f64>; 3],
    /// RGB in [0, 1].
    pub color: [f64; 3],
}

/// Triangles of an axis-aligned cube of half side `half` centred at `c`.
pub fn cube_tris(c: &Point3<f64>, half: f64, color: [f64; 3]) -> Vec<Tri> {
    let (v, idx) = Cuboid::new(Vector3::repeat(half)).to_trimesh();
    idx.iter()
        .map(|t| Tri {
            p: [
                c + v[t[0] as usize].coords,
                c + v[t[1] as usize].coords,
                c + v[t[2] as usize].coords,
            ],
            color,
        })
        .collect()
}

/// Triangles of a square prism of half width `half` from `a` to `b` (a thick line).
pub fn segment_tris(a: &Point3<f64>, b: &Point3<f64>, half: f64, color: [f64; 3]) -> Vec<Tri> {
    let d = b - a;
    let len = d.norm();
    if len < 1e-12 {
        return Vec::new();
    }
    let rot = nalgebra::UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
        nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    let pose = Pose::from_parts((a.coords + d / 2.0).into(), rot);
    let (v, idx) = Cuboid::new(Vector3::new(half, half, len / 2.0)).to_trimesh();
    idx.iter()
        .map(|t| Tri {
            p: [
                pose * v[t[0] as usize],
                pose * v[t[1] as usize],
                pose * v[t[2] as usize],
            ],
            color,
        })
        .collect()
}

const PALETTE: [[f64; 3]; 6] = [
    [0.75, 0.75, 0.78],
    [0.35, 0.5, 0.8],
    [0.8, 0.45, 0.3],
    [0.4, 0.7, 0.4],
    [0.7, 0.6, 0.3],
    [0.6, 0.4, 0.7],
];

fn shape_mesh(shape: &GeometryShape) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    match shape {
        GeometryShape::Box { half_extents } => Cuboid::new(*half_extents).to_trimesh(),
        GeometryShape::Cylinder { radius, length } => {
            Cylinder::new(length / 2.0, *radius).to_trimesh(48)
        }
        GeometryShape::Capsule { radius, length } => {
            Capsule::new_y(length / 2.0, *radius).to_trimesh(32, 16)
        }
        GeometryShape::Sphere { radius } => Ball::new(*radius).to_trimesh(32, 16),
        GeometryShape::Mesh(m) => (m.vertices.clone(), m.indices.clone()),
    }
}

/// Renders the visual geometry (collision geometry for links without visuals) of `model` at
/// configuration `q`.
pub fn render_model(model: &Model, q: &[f64], view: &View) -> Result<Image> {
    render_scene(&[(model, q, Pose::identity())], view)
}

/// Renders several models, each at its configuration and world pose (e.g. a robot with the
/// table and objects of a scene).
pub fn render_scene(items: &[(&Model, &[f64], Pose)], view: &View) -> Result<Image> {
    render_scene_with(items, &[], view)
}

/// [`render_scene`] with extra triangles drawn in the same scene.
pub fn render_scene_with(
    items: &[(&Model, &[f64], Pose)],
    extra: &[Tri],
    view: &View,
) -> Result<Image> {
    if view.width == 0 || view.height == 0 || view.width > 2048 || view.height > 2048 {
        return Err(Error::Input(format!(
            "image size {}x{} out of range",
            view.width, view.height
        )));
    }
    if !(view.azimuth_deg.is_finite() && view.elevation_deg.is_finite()) {
        return Err(Error::Input("camera angles must be finite".into()));
    }
    let mut tris = Vec::new();
    for (model, q, base) in items {
        add_model(&mut tris, model, q, base)?;
    }
    tris.extend_from_slice(extra);
    if tris.is_empty() {
        return Err(Error::Render("nothing to draw: no geometry".into()));
    }
    rasterise(&tris, view)
}

fn add_model(tris: &mut Vec<Tri>, model: &Model, q: &[f64], base: &Pose) -> Result<()> {
    let poses = model.fk(q)?;
    for (li, link) in model.links.iter().enumerate() {
        let geoms = if link.visuals.is_empty() {
            &link.collisions
        } else {
            &link.visuals
        };
        for g in geoms {
            let c = g
                .color
                .map(|c| [c[0], c[1], c[2]])
                .unwrap_or(PALETTE[li % PALETTE.len()]);
            let pose = base * poses[li] * g.origin * urdf_to_parry(&g.shape);
            let (v, idx) = shape_mesh(&g.shape);
            let v: Vec<Point3<f64>> = v.iter().map(|p| pose * p).collect();
            for t in idx {
                tris.push(Tri {
                    p: [v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]],
                    color: c,
                });
            }
        }
    }
    Ok(())
}

fn rasterise(tris: &[Tri], view: &View) -> Result<Image> {
    let (az, el) = (
        view.azimuth_deg.to_radians(),
        view.elevation_deg.to_radians(),
    );
    let to_cam = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
    let right = Vector3::z().cross(&to_cam).normalize();
    let up = to_cam.cross(&right);
    let light = (to_cam * 0.6 + up * 0.6 + right * -0.4).normalize();
    let fill = (to_cam * 0.5 - up * 0.2 + right * 0.8).normalize();
    let ss = 2u32;
    let (w, h) = (view.width * ss, view.height * ss);
    // Projected bounds.
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for t in tris {
        for p in &t.p {
            let (x, y) = (p.coords.dot(&right), p.coords.dot(&up));
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    let scale = 0.9 * (w as f64 / (x1 - x0).max(1e-9)).min(h as f64 / (y1 - y0).max(1e-9));
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let mut color = vec![[0.0f64; 3]; (w * h) as usize];
    for y in 0..h {
        let t = y as f64 / h as f64;
        let bg = [0.97 - 0.12 * t, 0.97 - 0.1 * t, 1.0 - 0.06 * t];
        for x in 0..w {
            color[(y * w + x) as usize] = bg;
        }
    }
    let mut depth = vec![f64::NEG_INFINITY; (w * h) as usize];
    for t in tris {
        let n = (t.p[1] - t.p[0]).cross(&(t.p[2] - t.p[0]));
        let nn = n.norm();
        if nn < 1e-15 {
            continue;
        }
        let mut n = n / nn;
        if n.dot(&to_cam) < 0.0 {
            n = -n;
        }
        let shade = 0.42 + 0.5 * n.dot(&light).max(0.0) + 0.18 * n.dot(&fill).max(0.0);
        let c = [
            (t.color[0] * shade).min(1.0),
            (t.color[1] * shade).min(1.0),
            (t.color[2] * shade).min(1.0),
        ];
        let s: Vec<(f64, f64, f64)> =
            t.p.iter()
                .map(|p| {
                    (
                        (p.coords.dot(&right) - cx) * scale + w as f64 / 2.0,
                        h as f64 / 2.0 - (p.coords.dot(&up) - cy) * scale,
                        p.coords.dot(&to_cam),
                    )
                })
                .collect();
        let minx = s
            .iter()
            .map(|v| v.0)
            .fold(f64::MAX, f64::min)
            .floor()
            .max(0.0) as i64;
        let maxx = s
            .iter()
            .map(|v| v.0)
            .fold(f64::MIN, f64::max)
            .ceil()
            .min(w as f64 - 1.0) as i64;
        let miny = s
            .iter()
            .map(|v| v.1)
            .fold(f64::MAX, f64::min)
            .floor()
            .max(0.0) as i64;
        let maxy = s
            .iter()
            .map(|v| v.1)
            .fold(f64::MIN, f64::max)
            .ceil()
            .min(h as f64 - 1.0) as i64;
        let area = (s[1].0 - s[0].0) * (s[2].1 - s[0].1) - (s[2].0 - s[0].0) * (s[1].1 - s[0].1);
        if area.abs() < 1e-12 {
            continue;
        }
        for py in miny..=maxy {
            for px in minx..=maxx {
                let (fx, fy) = (px as f64 + 0.5, py as f64 + 0.5);
                let w0 = ((s[1].0 - fx) * (s[2].1 - fy) - (s[2].0 - fx) * (s[1].1 - fy)) / area;
                let w1 = ((s[2].0 - fx) * (s[0].1 - fy) - (s[0].0 - fx) * (s[2].1 - fy)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9 {
                    continue;
                }
                let z = w0 * s[0].2 + w1 * s[1].2 + w2 * s[2].2;
                let i = (py as u32 * w + px as u32) as usize;
                if z > depth[i] {
                    depth[i] = z;
                    color[i] = c;
                }
            }
        }
    }
    // Dark outline where depth jumps (silhouettes), then downsample.
    let mut out = vec![0u8; (view.width * view.height * 3) as usize];
    for y in 0..view.height {
        for x in 0..view.width {
            let mut acc = [0.0; 3];
            for dy in 0..ss {
                for dx in 0..ss {
                    let (sx, sy) = (x * ss + dx, y * ss + dy);
                    let i = (sy * w + sx) as usize;
                    let mut c = color[i];
                    let d = depth[i];
                    let edge = [(1i64, 0i64), (0, 1), (-1, 0), (0, -1)]
                        .iter()
                        .any(|&(ox, oy)| {
                            let (nx, ny) = (sx as i64 + ox, sy as i64 + oy);
                            if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                                return false;
                            }
                            let nd = depth[(ny as u32 * w + nx as u32) as usize];
                            (d.is_finite() != nd.is_finite())
                                || (d.is_finite() && (d - nd).abs() > 0.03)
                        });
                    if edge && d.is_finite() {
                        c = [c[0] * 0.4, c[1] * 0.4, c[2] * 0.4];
                    }
                    for k in 0..3 {
                        acc[k] += c[k];
                    }
                }
            }
            let o = ((y * view.width + x) * 3) as usize;
            for k in 0..3 {
                out[o + k] = (acc[k] / (ss * ss) as f64 * 255.0)
                    .round()
                    .clamp(0.0, 255.0) as u8;
            }
        }
    }
    Ok(Image {
        width: view.width,
        height: view.height,
        rgb: out,
    })
}
