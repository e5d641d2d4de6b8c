//! Pure-Rust triangle-mesh loading (STL, binary and ASCII; Wavefront OBJ).

use std::path::Path;

use nalgebra::{Point3, Vector3};

use crate::error::{Error, Result};

/// A triangle mesh: vertices and index triples.
#[derive(Debug, Clone, Default)]
pub struct TriMeshData {
    /// Vertex positions.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as vertex index triples.
    pub indices: Vec<[u32; 3]>,
}

impl TriMeshData {
    /// Loads an `.stl` (binary or ASCII) or `.obj` file.
    pub fn load(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let bad = |m: &str| Error::Input(format!("mesh {}: {}", path.display(), m));
        let mesh = match ext.as_str() {
            "stl" => Self::parse_stl(&bytes).map_err(|m| bad(&m))?,
            "obj" => Self::parse_obj(&String::from_utf8_lossy(&bytes)).map_err(|m| bad(&m))?,
            _ => return Err(bad("unsupported mesh format (use .stl or .obj)")),
        };
        if mesh.indices.is_empty() {
            return Err(bad("mesh has no triangles"));
        }
        Ok(mesh)
    }

    /// Parses STL bytes (binary, or ASCII when the file starts with `solid` and is not a
    /// consistent binary file).
    pub fn parse_stl(bytes: &[u8]) -> std::result::Result<Self, String> {
        let binary_ok = bytes.len() >= 84 && {
            let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
            bytes.len() == 84 + 50 * n
        };
        if binary_ok {
            let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
            let mut m = TriMeshData::default();
            for t in 0..n {
                let base = 84 + 50 * t + 12;
                let mut tri = [0u32; 3];
                for (k, idx) in tri.iter_mut().enumerate() {
                    let o = base + 12 * k;
                    let f = |i: usize| {
                        f32::from_le_bytes([
                            bytes[o + i],
                            bytes[o + i + 1],
                            bytes[o + i + 2],
                            bytes[o + i + 3],
                        ]) as f64
                    };
                    let p = Point3::new(f(0), f(4), f(8));
                    if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                        return Err("non-finite vertex".into());
                    }
                    m.vertices.push(p);
                    *idx = (m.vertices.len() - 1) as u32;
                }
                m.indices.push(tri);
            }
            return Ok(m);
        }
        let text = String::from_utf8_lossy(bytes);
        if !text.trim_start().starts_with("solid") {
            return Err("neither binary nor ASCII STL".into());
        }
        let mut m = TriMeshData::default();
        let mut cur = Vec::new();
        for line in text.lines() {
            let mut it = line.split_whitespace();
            if it.next() == Some("vertex") {
                let c: Vec<f64> = it
                    .map(|s| s.parse::<f64>().map_err(|e| e.to_string()))
                    .collect::<std::result::Result<_, _>>()?;
                if c.len() != 3 || !c.iter().all(|x| x.is_finite()) {
                    return Err(format!("bad vertex line '{line}'"));
                }
                m.vertices.push(Point3::new(c[0], c[1], c[2]));
                cur.push((m.vertices.len() - 1) as u32);
                if cur.len() == 3 {
                    m.indices.push([cur[0], cur[1], cur[2]]);
                    cur.clear();
                }
            }
        }
        Ok(m)
    }

    /// Parses Wavefront OBJ text (`v` and `f` records; polygons are fanned into triangles).
    pub fn parse_obj(text: &str) -> std::result::Result<Self, String> {
        let mut m = TriMeshData::default();
        for line in text.lines() {
            let mut it = line.split_whitespace();
            match it.next() {
                Some("v") => {
                    let c: Vec<f64> = it
                        .take(3)
                        .map(|s| s.parse::<f64>().map_err(|e| e.to_string()))
                        .collect::<std::result::Result<_, _>>()?;
                    if c.len() != 3 || !c.iter().all(|x| x.is_finite()) {
                        return Err(format!("bad vertex line '{line}'"));
                    }
                    m.vertices.push(Point3::new(c[0], c[1], c[2]));
                }
                Some("f") => {
                    let mut ids = Vec::new();
                    for tok in it {
                        let first = tok.split('/').next().unwrap_or("");
                        let i: i64 = first
                            .parse()
                            .map_err(|_| format!("bad face index '{tok}'"))?;
                        let n = m.vertices.len() as i64;
                        let idx = if i < 0 { n + i } else { i - 1 };
                        if idx < 0 || idx >= n {
                            return Err(format!("face index {i} out of range"));
                        }
                        ids.push(idx as u32);
                    }
                    for k in 1..ids.len().saturating_sub(1) {
                        m.indices.push([ids[0], ids[k], ids[k + 1]]);
                    }
                }
                _ => {}
            }
        }
        Ok(m)
    }

    /// The mesh scaled per axis.
    pub fn scaled(mut self, s: Vector3<f64>) -> Self {
        for v in &mut self.vertices {
            *v = Point3::new(v.x * s.x, v.y * s.y, v.z * s.z);
        }
        self
    }
}
