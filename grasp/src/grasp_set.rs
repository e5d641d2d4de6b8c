//! The versioned binary grasp-set file (paper section II-C: "each grasp set can be stored in a
//! small file on disk") and a cache directory of such files.
//!
//! Layout (all integers and floats little-endian; full table in `docs/force-closure.md`):
//!
//! ```text
//! offset  size  field
//! 0       8     magic  b"GRASPSET"
//! 8       4     format version (u32) = FORMAT_VERSION
//! 12      8     body length in bytes (u64)
//! 20      4     CRC32 (IEEE) of the body
//! 24      ...   body: header fields, then the grasps
//! ```
//!
//! Strings are a u32 byte length then UTF-8; lists are a u32 count then the items. The reader
//! never allocates from a length it has not checked against the bytes that remain, and never
//! panics: every malformed input is an [`Error`].

use crate::error::{io_error, Error, HashedModel, Result};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use sha2::{Digest, Sha256};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The magic bytes every grasp-set file starts with.
pub const MAGIC: [u8; 8] = *b"GRASPSET";

/// The format version this build writes and the only one it reads.
pub const FORMAT_VERSION: u32 = 1;

/// Size of the fixed preamble before the body (magic, version, body length, CRC32).
pub const PREAMBLE_LEN: usize = 24;

/// How the grasp parameters were sampled (paper section II-C).
#[derive(Debug, Clone, PartialEq)]
pub struct SamplingParams {
    /// Spacing of the six ray grids on the object's bounding box, metres.
    pub grid_spacing: f64,
    /// Number of roll bins R over [0, 2π).
    pub num_rolls: u32,
    /// Names of the hand's preshapes (M of them); a grasp's `preshape_index` indexes this.
    pub preshape_names: Vec<String>,
}

/// Everything a grasp set was computed from, so a stale file can be recognised.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspSetHeader {
    /// Hash of the hand model file's bytes (see [`hash_bytes`]).
    pub hand_hash: [u8; 32],
    /// Hash of the object model file's bytes.
    pub object_hash: [u8; 32],
    /// Version of the tool that wrote the file (normally [`tool_version`]).
    pub tool_version: String,
    /// Name of the hand.
    pub hand_name: String,
    /// Name of the object.
    pub object_name: String,
    /// Grasp-parameter sampling.
    pub sampling: SamplingParams,
    /// Friction coefficient μ used for ε.
    pub mu: f64,
    /// Number of friction-cone edges used for ε.
    pub cone_edges: u32,
    /// Centre of mass `c` of the object (object frame) used for the torques.
    pub center_of_mass: Point3<f64>,
    /// Torque scale ρ used for the torques.
    pub torque_scale: f64,
    /// Names of the finger joints, in the order of [`Grasp::finger_joints`].
    pub finger_joint_names: Vec<String>,
}

/// One contact of a final grasp, object frame.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspContact {
    /// Contact point.
    pub point: Point3<f64>,
    /// Outward surface normal of the object at the contact (as in [`crate::Contact`]).
    pub normal: Vector3<f64>,
    /// Name of the hand link touching the object.
    pub link: String,
}

/// One precomputed grasp: its parameters P, the resulting hand pose and contacts, its quality.
#[derive(Debug, Clone, PartialEq)]
pub struct Grasp {
    /// P_t: target point on the object surface, object frame.
    pub target: Point3<f64>,
    /// P_d: approach direction (the negated outward surface normal at P_t), object frame.
    pub approach: Vector3<f64>,
    /// P_r: roll about the approach direction, radians.
    pub roll: f64,
    /// P_p: index into [`SamplingParams::preshape_names`].
    pub preshape_index: u32,
    /// The preshape's joint values (finger joints, same order as the header's names).
    pub preshape_joints: Vec<f64>,
    /// Final hand (palm) pose relative to the object frame.
    pub hand_pose: Isometry3<f64>,
    /// Final finger joint values, in the order of [`GraspSetHeader::finger_joint_names`].
    pub finger_joints: Vec<f64>,
    /// The contacts the closed hand makes with the object.
    pub contacts: Vec<GraspContact>,
    /// ε force-closure quality (G_q).
    pub epsilon: f64,
    /// Volume of the wrench hull.
    pub volume: f64,
}

impl Grasp {
    /// The contacts ε was computed from: [`Grasp::contacts`] without repeats
    /// ([`crate::force_closure::distinct_contacts`], the rule the precomputation applies before
    /// scoring). The file keeps every contact the policy found, repeats included, so this is
    /// what an independent check of ε (or an export for one) must use.
    pub fn scored_contacts(&self) -> Vec<crate::Contact> {
        crate::force_closure::distinct_contacts(self.contacts.iter().map(|c| (c.point, c.normal)))
    }

    /// For each of [`Grasp::scored_contacts`], the index in [`Grasp::contacts`] of the contact
    /// it is (the first of its repeats), so that an export can name the link.
    pub fn scored_contact_indices(&self) -> Vec<usize> {
        let mut kept: Vec<crate::Contact> = Vec::new();
        let mut indices = Vec::new();
        for (i, c) in self.contacts.iter().enumerate() {
            let before = kept.len();
            crate::force_closure::push_distinct(&mut kept, crate::Contact::new(c.point, c.normal));
            if kept.len() > before {
                indices.push(i);
            }
        }
        indices
    }
}

/// A grasp-set file in memory: the header and the grasps. The file's grasp count is
/// `grasps.len()` (not stored twice, so it cannot disagree).
#[derive(Debug, Clone, PartialEq)]
pub struct GraspSet {
    /// What the set was computed from.
    pub header: GraspSetHeader,
    /// The grasps (normally only force-closure ones).
    pub grasps: Vec<Grasp>,
}

/// The version string of this crate, for [`GraspSetHeader::tool_version`].
pub fn tool_version() -> String {
    format!("planner {}", env!("CARGO_PKG_VERSION"))
}

/// SHA-256 of `bytes`: the hash used for model files and parameter sets.
pub fn hash_bytes(bytes: &[u8]) -> [u8; 32] {
    Sha256::digest(bytes).into()
}

/// SHA-256 of a file's bytes.
pub fn hash_file(path: &Path) -> Result<[u8; 32]> {
    let bytes = std::fs::read(path).map_err(|e| io_error(path, e))?;
    Ok(hash_bytes(&bytes))
}

/// Lower-case hex of a byte string.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

// ---------------------------------------------------------------------------------------------
// Writing

struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn count(&mut self, n: usize, what: &str) -> Result<()> {
        let n = u32::try_from(n)
            .map_err(|_| Error::InvalidInput(format!("{what}: {n} items do not fit a u32")))?;
        self.u32(n);
        Ok(())
    }
    fn str(&mut self, s: &str, what: &str) -> Result<()> {
        self.count(s.len(), what)?;
        self.buf.extend_from_slice(s.as_bytes());
        Ok(())
    }
    fn strs(&mut self, v: &[String], what: &str) -> Result<()> {
        self.count(v.len(), what)?;
        for s in v {
            self.str(s, what)?;
        }
        Ok(())
    }
    fn f64s(&mut self, v: &[f64], what: &str) -> Result<()> {
        self.count(v.len(), what)?;
        for &x in v {
            self.f64(x);
        }
        Ok(())
    }
    fn xyz(&mut self, x: f64, y: f64, z: f64) {
        self.f64(x);
        self.f64(y);
        self.f64(z);
    }
}

// ---------------------------------------------------------------------------------------------
// Reading

// Smallest encoded sizes, used to reject counts that cannot fit in the remaining bytes before
// anything is allocated.
const MIN_STR: u64 = 4;
const MIN_CONTACT: u64 = 6 * 8 + MIN_STR;
const MIN_GRASP: u64 = 3 * 8 + 3 * 8 + 8 + 4 + 4 + 7 * 8 + 4 + 4 + 2 * 8;

struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    path: &'a Path,
}

impl<'a> Reader<'a> {
    fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }
    fn truncated(&self, needed: u64) -> Error {
        Error::Truncated {
            path: self.path.to_path_buf(),
            offset: self.pos as u64,
            needed,
            available: self.remaining() as u64,
        }
    }
    fn corrupt(&self, offset: usize, reason: String) -> Error {
        Error::Corrupt {
            path: self.path.to_path_buf(),
            offset: offset as u64,
            reason,
        }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        if n > self.remaining() {
            return Err(self.truncated(n as u64));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N]> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(self.array()?))
    }
    /// A count of items each at least `min_size` bytes long, checked against what remains.
    fn count_u64(&mut self, n: u64, min_size: u64) -> Result<usize> {
        let needed = n.saturating_mul(min_size);
        if needed > self.remaining() as u64 {
            return Err(self.truncated(needed));
        }
        // `needed <= remaining <= usize::MAX`, and min_size >= 1, so n fits a usize.
        Ok(n as usize)
    }
    fn count(&mut self, min_size: u64) -> Result<usize> {
        let n = self.u32()? as u64;
        self.count_u64(n, min_size)
    }
    fn str(&mut self) -> Result<String> {
        let n = self.count(1)?;
        let at = self.pos;
        let bytes = self.take(n)?;
        String::from_utf8(bytes.to_vec())
            .map_err(|e| self.corrupt(at, format!("string is not UTF-8: {e}")))
    }
    fn strs(&mut self) -> Result<Vec<String>> {
        let n = self.count(MIN_STR)?;
        (0..n).map(|_| self.str()).collect()
    }
    fn f64s(&mut self) -> Result<Vec<f64>> {
        let n = self.count(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    fn point(&mut self) -> Result<Point3<f64>> {
        Ok(Point3::new(self.f64()?, self.f64()?, self.f64()?))
    }
    fn vector(&mut self) -> Result<Vector3<f64>> {
        Ok(Vector3::new(self.f64()?, self.f64()?, self.f64()?))
    }
}

impl GraspSet {
    /// The number of grasps.
    pub fn len(&self) -> usize {
        self.grasps.len()
    }

    /// Whether the set has no grasp.
    pub fn is_empty(&self) -> bool {
        self.grasps.is_empty()
    }

    /// The file image of the set. Fails only on data that cannot be encoded (a list longer
    /// than u32::MAX, finger joint values that do not match the header's joint names).
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let h = &self.header;
        let mut w = Writer {
            buf: Vec::with_capacity(256 + self.grasps.len() * 400),
        };
        w.buf.extend_from_slice(&h.hand_hash);
        w.buf.extend_from_slice(&h.object_hash);
        w.str(&h.tool_version, "tool version")?;
        w.str(&h.hand_name, "hand name")?;
        w.str(&h.object_name, "object name")?;
        w.f64(h.sampling.grid_spacing);
        w.u32(h.sampling.num_rolls);
        w.strs(&h.sampling.preshape_names, "preshape names")?;
        w.f64(h.mu);
        w.u32(h.cone_edges);
        w.xyz(h.center_of_mass.x, h.center_of_mass.y, h.center_of_mass.z);
        w.f64(h.torque_scale);
        w.strs(&h.finger_joint_names, "finger joint names")?;
        w.u64(self.grasps.len() as u64);
        for (i, g) in self.grasps.iter().enumerate() {
            if g.finger_joints.len() != h.finger_joint_names.len() {
                return Err(Error::InvalidInput(format!(
                    "grasp {i} has {} finger joint values but the header names {} joints",
                    g.finger_joints.len(),
                    h.finger_joint_names.len()
                )));
            }
            w.xyz(g.target.x, g.target.y, g.target.z);
            w.xyz(g.approach.x, g.approach.y, g.approach.z);
            w.f64(g.roll);
            w.u32(g.preshape_index);
            w.f64s(&g.preshape_joints, "preshape joints")?;
            let t = &g.hand_pose.translation.vector;
            w.xyz(t.x, t.y, t.z);
            let q = g.hand_pose.rotation.quaternion();
            w.f64(q.w);
            w.xyz(q.i, q.j, q.k);
            w.f64s(&g.finger_joints, "finger joints")?;
            w.count(g.contacts.len(), "contacts")?;
            for c in &g.contacts {
                w.xyz(c.point.x, c.point.y, c.point.z);
                w.xyz(c.normal.x, c.normal.y, c.normal.z);
                w.str(&c.link, "contact link name")?;
            }
            w.f64(g.epsilon);
            w.f64(g.volume);
        }
        let body = w.buf;
        let mut out = Vec::with_capacity(PREAMBLE_LEN + body.len());
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(&crc32fast::hash(&body).to_le_bytes());
        out.extend_from_slice(&body);
        Ok(out)
    }

    /// Writes the set to `path` atomically: to a temporary file in the same directory, synced,
    /// then renamed over `path`, so a reader never sees a half-written file.
    pub fn write_to(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let bytes = self.to_bytes()?;
        write_atomically(path, &bytes)
    }

    /// Parses a file image (errors name the path `<memory>`).
    pub fn from_bytes(bytes: &[u8]) -> Result<GraspSet> {
        parse(bytes, Path::new("<memory>"))
    }

    /// Reads a grasp-set file, checking magic, version, length, checksum, structure, and — when
    /// given — that it was computed for the expected hand and object models.
    pub fn read_from(
        path: impl AsRef<Path>,
        expected_hand_hash: Option<[u8; 32]>,
        expected_object_hash: Option<[u8; 32]>,
    ) -> Result<GraspSet> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| io_error(path, e))?;
        let set = parse(&bytes, path)?;
        let checks = [
            (HashedModel::Hand, expected_hand_hash, set.header.hand_hash),
            (
                HashedModel::Object,
                expected_object_hash,
                set.header.object_hash,
            ),
        ];
        for (model, expected, found) in checks {
            if let Some(expected) = expected {
                if expected != found {
                    return Err(Error::HashMismatch {
                        path: path.to_path_buf(),
                        model,
                        expected: hex(&expected),
                        found: hex(&found),
                    });
                }
            }
        }
        Ok(set)
    }
}

fn parse(bytes: &[u8], path: &Path) -> Result<GraspSet> {
    let mut r = Reader {
        buf: bytes,
        pos: 0,
        path,
    };
    // Magic: a short file whose bytes are a prefix of the magic is a truncated grasp-set file;
    // anything else is not a grasp-set file at all.
    let head = &bytes[..bytes.len().min(MAGIC.len())];
    if head != &MAGIC[..head.len()] {
        return Err(Error::WrongMagic {
            path: path.to_path_buf(),
            found: head.to_vec(),
        });
    }
    r.take(MAGIC.len())?;
    let version = r.u32()?;
    if version != FORMAT_VERSION {
        return Err(Error::UnknownVersion {
            path: path.to_path_buf(),
            found: version,
            supported: FORMAT_VERSION,
        });
    }
    let body_len = r.u64()?;
    let stored_crc = r.u32()?;
    let remaining = r.remaining() as u64;
    if body_len > remaining {
        return Err(Error::Truncated {
            path: path.to_path_buf(),
            offset: bytes.len() as u64,
            needed: body_len - remaining,
            available: 0,
        });
    }
    if body_len < remaining {
        return Err(r.corrupt(
            PREAMBLE_LEN + body_len as usize,
            format!(
                "{} bytes after the declared end of the body",
                remaining - body_len
            ),
        ));
    }
    let body = &bytes[PREAMBLE_LEN..];
    let computed = crc32fast::hash(body);
    if computed != stored_crc {
        return Err(Error::ChecksumMismatch {
            path: path.to_path_buf(),
            stored: stored_crc,
            computed,
        });
    }

    let hand_hash = r.array::<32>()?;
    let object_hash = r.array::<32>()?;
    let tool_version = r.str()?;
    let hand_name = r.str()?;
    let object_name = r.str()?;
    let grid_spacing = r.f64()?;
    let num_rolls = r.u32()?;
    let preshape_names = r.strs()?;
    let mu = r.f64()?;
    let cone_edges = r.u32()?;
    let center_of_mass = r.point()?;
    let torque_scale = r.f64()?;
    let finger_joint_names = r.strs()?;
    let header = GraspSetHeader {
        hand_hash,
        object_hash,
        tool_version,
        hand_name,
        object_name,
        sampling: SamplingParams {
            grid_spacing,
            num_rolls,
            preshape_names,
        },
        mu,
        cone_edges,
        center_of_mass,
        torque_scale,
        finger_joint_names,
    };
    let n_raw = r.u64()?;
    let n = r.count_u64(n_raw, MIN_GRASP)?;
    let mut grasps = Vec::with_capacity(n);
    for i in 0..n {
        let target = r.point()?;
        let approach = r.vector()?;
        let roll = r.f64()?;
        let preshape_index = r.u32()?;
        let preshape_joints = r.f64s()?;
        let translation = r.vector()?;
        let q_at = r.pos;
        let (w, x, y, z) = (r.f64()?, r.f64()?, r.f64()?, r.f64()?);
        let q = Quaternion::new(w, x, y, z);
        // Stored as written (no renormalisation), so a re-write is byte-identical; a quaternion
        // that is not unit is damage, not rounding.
        let norm = q.norm();
        if norm.is_nan() || (norm - 1.0).abs() >= 1e-6 {
            return Err(r.corrupt(
                q_at,
                format!(
                    "grasp {i}: hand orientation quaternion has norm {}",
                    q.norm()
                ),
            ));
        }
        let rotation = UnitQuaternion::new_unchecked(q);
        let fj_at = r.pos;
        let finger_joints = r.f64s()?;
        if finger_joints.len() != header.finger_joint_names.len() {
            return Err(r.corrupt(
                fj_at,
                format!(
                    "grasp {i}: {} finger joint values for {} joint names",
                    finger_joints.len(),
                    header.finger_joint_names.len()
                ),
            ));
        }
        let nc = r.count(MIN_CONTACT)?;
        let mut contacts = Vec::with_capacity(nc);
        for _ in 0..nc {
            contacts.push(GraspContact {
                point: r.point()?,
                normal: r.vector()?,
                link: r.str()?,
            });
        }
        let epsilon = r.f64()?;
        let volume = r.f64()?;
        grasps.push(Grasp {
            target,
            approach,
            roll,
            preshape_index,
            preshape_joints,
            hand_pose: Isometry3::from_parts(Translation3::from(translation), rotation),
            finger_joints,
            contacts,
            epsilon,
            volume,
        });
    }
    if r.remaining() != 0 {
        return Err(r.corrupt(
            r.pos,
            format!("{} bytes after the last grasp", r.remaining()),
        ));
    }
    Ok(GraspSet { header, grasps })
}

fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::sync::atomic::{AtomicU64, Ordering};
    // Unique per process and call, so concurrent writers never share a temporary file.
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let file_name = path
        .file_name()
        .ok_or_else(|| Error::InvalidInput(format!("{} has no file name", path.display())))?;
    let mut tmp_name = file_name.to_os_string();
    tmp_name.push(format!(
        ".tmp-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let tmp = path.with_file_name(tmp_name);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp).map_err(|e| io_error(&tmp, e))?;
        f.write_all(bytes).map_err(|e| io_error(&tmp, e))?;
        f.sync_all().map_err(|e| io_error(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| io_error(path, e))
    })();
    if result.is_err() {
        // Best effort: do not leave a stray temporary behind; the original error is what counts.
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

// ---------------------------------------------------------------------------------------------
// Cache

/// What a cached grasp set is keyed by.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GraspCacheKey {
    /// Name of the hand (part of the file name, for people).
    pub hand_name: String,
    /// Hash of the hand model file.
    pub hand_hash: [u8; 32],
    /// Name of the object (part of the file name, for people).
    pub object_name: String,
    /// Hash of the object model file.
    pub object_hash: [u8; 32],
    /// Hash of the computation's parameters (sampling, μ, cone edges, …), computed by the
    /// caller, e.g. with [`hash_bytes`] over a canonical encoding of them.
    pub params_hash: [u8; 32],
}

/// A directory of grasp-set files, one per (hand, object, parameters).
#[derive(Debug, Clone)]
pub struct GraspCache {
    dir: PathBuf,
}

fn file_name_part(name: &str) -> String {
    // Names come from model files; keep the file name portable and bounded.
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .take(48)
        .collect();
    if s.is_empty() {
        "unnamed".into()
    } else {
        s
    }
}

impl GraspCache {
    /// A cache in `dir` (created when the first file is written).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        GraspCache { dir: dir.into() }
    }

    /// The cache directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The file for a (hand, object, parameters) triple: the names, sanitised, for people, and
    /// the first 64 bits of each hash (hex) for the key. The full model hashes are checked on
    /// load, so a prefix collision cannot return a wrong set.
    pub fn path_for(
        &self,
        hand_name: &str,
        hand_hash: &[u8; 32],
        object_name: &str,
        object_hash: &[u8; 32],
        params_hash: &[u8; 32],
    ) -> PathBuf {
        self.dir.join(format!(
            "{}__{}__h{}-o{}-p{}.grasps",
            file_name_part(hand_name),
            file_name_part(object_name),
            hex(&hand_hash[..8]),
            hex(&object_hash[..8]),
            hex(&params_hash[..8]),
        ))
    }

    /// [`GraspCache::path_for`] of a key.
    pub fn path_for_key(&self, key: &GraspCacheKey) -> PathBuf {
        self.path_for(
            &key.hand_name,
            &key.hand_hash,
            &key.object_name,
            &key.object_hash,
            &key.params_hash,
        )
    }

    /// Loads the set for `key`, or computes it with `compute`, writes it atomically and returns
    /// it. A file that exists but cannot be used (damaged, older format, other model hash) is
    /// derived data and is recomputed and replaced. The computed set must carry the key's model
    /// hashes (else [`Error::InvalidInput`]: the file would never match again).
    pub fn load_or_compute(
        &self,
        key: &GraspCacheKey,
        compute: impl FnOnce() -> Result<GraspSet>,
    ) -> Result<GraspSet> {
        let path = self.path_for_key(key);
        if let Ok(set) = GraspSet::read_from(&path, Some(key.hand_hash), Some(key.object_hash)) {
            return Ok(set);
        }
        let set = compute()?;
        if set.header.hand_hash != key.hand_hash || set.header.object_hash != key.object_hash {
            return Err(Error::InvalidInput(format!(
                "computed grasp set has hand/object hashes {}/{} but the cache key has {}/{}",
                hex(&set.header.hand_hash),
                hex(&set.header.object_hash),
                hex(&key.hand_hash),
                hex(&key.object_hash)
            )));
        }
        std::fs::create_dir_all(&self.dir).map_err(|e| io_error(&self.dir, e))?;
        set.write_to(&path)?;
        Ok(set)
    }
}
