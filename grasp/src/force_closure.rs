//! Force-closure quality of a set of contacts (paper section II, "epsilon" quality of
//! Ferrari and Canny as used by OpenRAVE and GraspIt!).
//!
//! Conventions (see also `docs/force-closure.md`):
//! - Everything is in the **object frame**.
//! - A contact's `normal` is the **outward** surface normal of the object at the contact (the
//!   same convention as the surface sampling, where the approach direction is `P_d = -n`). The
//!   finger pushes *into* the object, along `-normal`. Non-unit normals are normalised; a zero,
//!   NaN or infinite normal is an error.
//! - Coulomb friction cones are approximated by `cone_edges` edge forces
//!   `f_j = -n + μ (cos θ_j t₁ + sin θ_j t₂)`, `θ_j = 2πj / cone_edges`: unit normal component,
//!   as in GraspIt!. `μ = 0` is accepted and means frictionless: one wrench (`-n`) per contact.
//! - Wrenches are `w = [f; (p − c) × f / ρ]` with `c` the centre of mass and `ρ` a length that
//!   makes torques commensurate with forces (the object's largest distance from `c`, see
//!   [`max_distance_from`]).
//! - ε is the distance from the origin to the nearest facet of the 6-D convex hull of all
//!   wrenches when the origin is strictly inside (by more than [`EPSILON_TOLERANCE`]), else 0.
//!   Force closure ⇔ ε > 0.
//! - A wrench set whose rank is below 6, or whose affine hull is flat (dimension < 6, e.g. all
//!   contacts on one face with parallel normals: every force has the same normal component),
//!   cannot contain the origin in the interior of its hull; it is reported as not force closure
//!   (ε = 0, volume = 0), never as an error. Zero contacts are such a case. Qhull is only run
//!   on full-dimensional sets, so it never sees the inputs it fails on.

use crate::error::{Error, Result};
use nalgebra::{DMatrix, Matrix6, Point3, Vector3, Vector6};

/// Default Coulomb friction coefficient (the value the paper's tools use).
pub const DEFAULT_MU: f64 = 0.4;

/// Default number of edges of the friction-cone approximation (OpenRAVE and GraspIt! use 8).
pub const DEFAULT_CONE_EDGES: usize = 8;

/// Facets closer to the origin than this count as passing through it: the origin is then on
/// the boundary, not strictly inside, and ε = 0. Qhull's own round-off on unit-sized wrenches is
/// around 1e-15, so 1e-12 is safely above noise and far below any meaningful quality.
pub const EPSILON_TOLERANCE: f64 = 1e-12;

/// Relative singular-value threshold of the rank test: a singular value below
/// `RANK_TOLERANCE × σ_max` counts as zero. Qhull fails ("initial simplex is flat") on sets that
/// are this close to flat, so they are classified here instead.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// A 6-D wrench `[force; torque / ρ]`.
pub type Wrench = Vector6<f64>;

/// One point contact between a finger link and the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Contact point in the object frame.
    pub point: Point3<f64>,
    /// Outward surface normal of the object at `point` (normalised internally).
    pub normal: Vector3<f64>,
}

impl Contact {
    /// A contact at `point` with outward surface normal `normal`.
    pub fn new(point: Point3<f64>, normal: Vector3<f64>) -> Self {
        Contact { point, normal }
    }
}

/// Parameters of the friction and wrench model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceClosureParams {
    /// Coulomb friction coefficient μ ≥ 0 (0 = frictionless).
    pub mu: f64,
    /// Number of edges of the polyhedral friction cone (≥ 3 when μ > 0).
    pub cone_edges: usize,
    /// Centre of mass `c` of the object, object frame.
    pub center_of_mass: Point3<f64>,
    /// Torque scale ρ > 0 (the object's largest distance from `c`).
    pub torque_scale: f64,
}

impl ForceClosureParams {
    /// Parameters with the default μ ([`DEFAULT_MU`]) and cone edges ([`DEFAULT_CONE_EDGES`]).
    pub fn new(center_of_mass: Point3<f64>, torque_scale: f64) -> Self {
        ForceClosureParams {
            mu: DEFAULT_MU,
            cone_edges: DEFAULT_CONE_EDGES,
            center_of_mass,
            torque_scale,
        }
    }

    /// The same parameters with friction coefficient `mu`.
    pub fn with_mu(mut self, mu: f64) -> Self {
        self.mu = mu;
        self
    }

    /// The same parameters with `cone_edges` cone edges.
    pub fn with_cone_edges(mut self, cone_edges: usize) -> Self {
        self.cone_edges = cone_edges;
        self
    }

    fn validate(&self) -> Result<()> {
        if !self.mu.is_finite() || self.mu < 0.0 {
            return Err(Error::InvalidInput(format!(
                "friction coefficient must be finite and >= 0, got {}",
                self.mu
            )));
        }
        if self.mu > 0.0 && self.cone_edges < 3 {
            return Err(Error::InvalidInput(format!(
                "a friction cone needs at least 3 edges, got {}",
                self.cone_edges
            )));
        }
        if !self.torque_scale.is_finite() || self.torque_scale <= 0.0 {
            return Err(Error::InvalidInput(format!(
                "torque scale rho must be finite and > 0, got {}",
                self.torque_scale
            )));
        }
        if !all_finite(self.center_of_mass.coords.iter()) {
            return Err(Error::InvalidInput(format!(
                "centre of mass must be finite, got {:?}",
                self.center_of_mass
            )));
        }
        Ok(())
    }
}

/// The force-closure quality of a wrench set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceClosureQuality {
    /// ε: distance from the origin to the nearest hull facet, 0 unless force closure.
    pub epsilon: f64,
    /// 6-D volume of the wrench hull (0 when the rank is below 6).
    pub volume: f64,
    /// `epsilon > 0`.
    pub is_force_closure: bool,
    /// Numerical rank of the wrench matrix (0..=6).
    pub rank: usize,
    /// Dimension of the wrenches' affine hull (0..=6); the hull is computed only when it is 6.
    pub hull_dim: usize,
    /// Number of wrenches the hull was built from.
    pub num_wrenches: usize,
}

impl ForceClosureQuality {
    fn degenerate(rank: usize, hull_dim: usize, num_wrenches: usize) -> Self {
        ForceClosureQuality {
            epsilon: 0.0,
            volume: 0.0,
            is_force_closure: false,
            rank,
            hull_dim,
            num_wrenches,
        }
    }
}

/// Result of the independent LP force-closure test ([`lp_force_closure`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LpForceClosure {
    /// `max(0, t*)` with `t*` the largest `t` such that `Σλᵢwᵢ = 0`, `Σλᵢ = 1`, `λᵢ ≥ t` is
    /// feasible (0 for a flat set, which is not solved).
    /// It is positive exactly when the origin is in the relative interior of the hull.
    pub margin: f64,
    /// Numerical rank of the wrench matrix.
    pub rank: usize,
    /// `rank == 6 && margin > threshold`.
    pub is_force_closure: bool,
}

fn all_finite<'a>(mut values: impl Iterator<Item = &'a f64>) -> bool {
    values.all(|v| v.is_finite())
}

/// The largest distance from `center` to any of `points` (the usual choice of ρ, computed
/// over the object's mesh vertices). Returns 0 for no points.
pub fn max_distance_from(center: &Point3<f64>, points: &[Point3<f64>]) -> f64 {
    points
        .iter()
        .map(|p| (p - center).norm())
        .fold(0.0, f64::max)
}

/// Two unit vectors spanning the plane orthogonal to the unit vector `n`.
fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    // Pick the world axis least aligned with n so the cross product is well conditioned.
    let a = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let t1 = (a - n * a.dot(n)).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}

/// The wrenches of the friction-cone edges of every contact (`cone_edges` per contact, or one
/// per contact when μ = 0).
///
/// # Errors
/// [`Error::InvalidInput`] for invalid parameters or a non-finite or zero-length contact.
pub fn contact_wrenches(contacts: &[Contact], params: &ForceClosureParams) -> Result<Vec<Wrench>> {
    params.validate()?;
    let per_contact = if params.mu > 0.0 {
        params.cone_edges
    } else {
        1
    };
    let mut wrenches = Vec::with_capacity(contacts.len().saturating_mul(per_contact));
    contact_wrenches_into(contacts, params, &mut wrenches)?;
    Ok(wrenches)
}

/// Numerical rank of the 6×N matrix whose columns are `wrenches`.
pub fn wrench_rank(wrenches: &[Wrench]) -> usize {
    rank_and_hull_dim(wrenches).0
}

/// Singular values of the 6×N matrix with columns `wrenches[i] - shift`.
fn singular_values(wrenches: &[Wrench], shift: &Wrench) -> Vec<f64> {
    // An SVD of W itself rather than an eigen-decomposition of W Wᵀ, whose squared singular
    // values would halve the usable precision; N is small (tens of columns).
    let m = DMatrix::from_fn(6, wrenches.len(), |r, c| wrenches[c][r] - shift[r]);
    m.singular_values().iter().copied().collect()
}

/// (linear rank, affine dimension) of a wrench set. The hull is full-dimensional only when the
/// affine dimension is 6; a set can have linear rank 6 and still be flat, e.g. every force with
/// the same normal component (all contacts on one face), which Qhull rejects.
fn rank_and_hull_dim(wrenches: &[Wrench]) -> (usize, usize) {
    if wrenches.is_empty() {
        return (0, 0);
    }
    let sv = singular_values(wrenches, &Wrench::zeros());
    let max = sv.iter().copied().fold(0.0, f64::max);
    if max <= 0.0 {
        return (0, 0);
    }
    // One threshold, relative to the data's scale, for both ranks.
    let threshold = max * RANK_TOLERANCE;
    let rank = sv.iter().filter(|&&s| s > threshold).count();
    let centroid: Wrench = wrenches.iter().sum::<Wrench>() / wrenches.len() as f64;
    let hull_dim = singular_values(wrenches, &centroid)
        .iter()
        .filter(|&&s| s > threshold)
        .count();
    (rank, hull_dim)
}

/// ε, hull volume and rank of a wrench set: the lower-level entry point, for wrenches that
/// were not built by [`contact_wrenches`] (e.g. tests with a known hull).
pub fn epsilon_of_wrenches(wrenches: &[Wrench]) -> Result<ForceClosureQuality> {
    if let Some(i) = wrenches.iter().position(|w| !all_finite(w.iter())) {
        return Err(Error::InvalidInput(format!(
            "wrench {i} is not finite: {:?}",
            wrenches[i].as_slice()
        )));
    }
    let n = wrenches.len();
    let (rank, hull_dim) = rank_and_hull_dim(wrenches);
    if hull_dim < 6 {
        return Ok(ForceClosureQuality::degenerate(rank, hull_dim, n));
    }
    let coords: Vec<f64> = wrenches.iter().flat_map(|w| w.iter().copied()).collect();
    // 'Qt' triangulates the output so every facet is a simplex, which makes the volume a sum
    // of simplex volumes; the facet hyperplanes (and so ε) are the same as without it.
    // Qhull's messages go to a captured stderr so that a failure's explanation ends up in
    // the error (the `qhull` crate uses a `tmpfile()` for it); nothing is printed to stdout
    // without output options, so that stream is not captured (one temporary file less per
    // hull).
    let qh = qhull::Qh::builder()
        .capture_stderr(true)
        .capture_stdout(false)
        .qhull_args(["Qt"])
        .map_err(|e| Error::Hull(e.to_string()))?
        .build_managed(6, coords)
        .map_err(|e| {
            Error::Hull(format!(
                "{:?}: {}",
                e.kind,
                e.error_message.clone().unwrap_or_default()
            ))
        })?;

    // Interior reference point for the volume: the centroid of the input is strictly inside a
    // full-dimensional hull.
    let centroid: Wrench = wrenches.iter().sum::<Wrench>() / n as f64;
    let mut min_dist = f64::INFINITY;
    let mut volume = 0.0;
    for facet in qh.facets() {
        // Qhull's hyperplane: normal·x + offset = 0 with an outward unit normal, so the signed
        // distance of the origin to the facet's plane is `offset` (negative = inside).
        min_dist = min_dist.min(-facet.offset());
        let verts = facet
            .vertices()
            .ok_or_else(|| Error::Hull("facet without vertices".into()))?;
        let mut m = Matrix6::<f64>::zeros();
        let mut k = 0;
        for v in verts.iter() {
            let p = v
                .point()
                .ok_or_else(|| Error::Hull("vertex without coordinates".into()))?;
            if k < 6 {
                for r in 0..6 {
                    m[(r, k)] = p[r] - centroid[r];
                }
            }
            k += 1;
        }
        if k != 6 {
            return Err(Error::Hull(format!(
                "triangulated facet has {k} vertices, expected 6"
            )));
        }
        // Volume of the simplex (centroid, facet vertices) = |det| / 6!.
        volume += m.determinant().abs() / 720.0;
    }
    let epsilon = if min_dist > EPSILON_TOLERANCE {
        min_dist
    } else {
        0.0
    };
    Ok(ForceClosureQuality {
        epsilon,
        volume,
        is_force_closure: epsilon > 0.0,
        rank,
        hull_dim,
        num_wrenches: n,
    })
}

/// The paper's force-closure quality of `contacts`: friction-cone wrenches, 6-D hull, ε.
pub fn force_closure_quality(
    contacts: &[Contact],
    params: &ForceClosureParams,
) -> Result<ForceClosureQuality> {
    let wrenches = contact_wrenches(contacts, params)?;
    epsilon_of_wrenches(&wrenches)
}

/// Margin below which [`lp_force_closure`] calls the origin "on the boundary".
pub const LP_MARGIN_TOLERANCE: f64 = 1e-9;

/// Independent force-closure test by linear programming (no convex hull): the origin is
/// strictly inside the hull of `wrenches` ⇔ the wrenches span 6-D and there is a strictly
/// positive convex combination of them equal to zero. Maximises `t` subject to
/// `Σλᵢwᵢ = 0`, `Σλᵢ = 1`, `λᵢ ≥ t` (t free) and reports `max(t, 0)`. Sets whose affine hull is flat (dimension < 6,
/// the same SVD test as [`epsilon_of_wrenches`]) are answered "no" without solving.
pub fn lp_force_closure(wrenches: &[Wrench]) -> Result<LpForceClosure> {
    use good_lp::{constraint, microlp, variable, variables, Expression, Solution, SolverModel};
    if let Some(i) = wrenches.iter().position(|w| !all_finite(w.iter())) {
        return Err(Error::InvalidInput(format!("wrench {i} is not finite")));
    }
    let (rank, hull_dim) = rank_and_hull_dim(wrenches);
    if hull_dim < 6 {
        // A flat set has no interior; solving would only expose the LP solver to a singular
        // basis (microlp reports "Singular matrix" on such sets).
        return Ok(LpForceClosure {
            margin: 0.0,
            rank,
            is_force_closure: false,
        });
    }
    let mut vars = variables!();
    // t and λ are free (λᵢ ≥ t is the only bound): with a full-dimensional set the origin is
    // always an affine combination of the wrenches, so the LP is always feasible and bounded
    // (t ≤ 1/N). That keeps the solver away from infeasibility detection, where microlp
    // reports "Singular matrix" on nearly flat sets. t* > 0 ⇔ a strictly positive convex
    // combination is zero.
    let t = vars.add(variable());
    let lambdas: Vec<_> = wrenches.iter().map(|_| vars.add(variable())).collect();
    let mut model = vars.maximise(t).using(microlp);
    let total: Expression = lambdas.iter().copied().sum();
    model = model.with(constraint!(total == 1.0));
    for k in 0..6 {
        let row: Expression = lambdas.iter().zip(wrenches).map(|(&l, w)| w[k] * l).sum();
        model = model.with(constraint!(row == 0.0));
    }
    for &l in &lambdas {
        model = model.with(constraint!(l - t >= 0.0));
    }
    let margin = match model.solve() {
        Ok(sol) => sol.value(t).max(0.0),
        // Cannot happen mathematically (see above); a numerically flat set may still get here.
        Err(good_lp::ResolutionError::Infeasible) => 0.0,
        Err(e) => return Err(Error::Lp(e.to_string())),
    };
    Ok(LpForceClosure {
        margin,
        rank,
        is_force_closure: rank == 6 && margin > LP_MARGIN_TOLERANCE,
    })
}

/// Largest support `max_i d̂·wᵢ` (d̂ a unit direction) that [`exclusion_certificate`] accepts as
/// proof that ε = 0. A unit direction along which no wrench reaches further than this bounds
/// the true ε by it; Qhull's ε differs from the true one by round-off (~1e-15 on unit-sized
/// wrenches), so a bound 10× below [`EPSILON_TOLERANCE`] cannot turn into a Qhull ε above it.
pub const EXCLUSION_TOLERANCE: f64 = 1e-13;

/// Rows of the screening LP: six wrench components and the convexity row.
const LP_ROWS: usize = 7;

/// Reusable buffers of [`exclusion_certificate`] (and of [`screened_quality`]), so that
/// screening thousands of contact sets allocates nothing once the buffers have grown.
#[derive(Debug, Default, Clone)]
pub struct ForceClosureScratch {
    /// The contacts actually scored (see [`distinct_contacts_into`]).
    pub contacts: Vec<Contact>,
    /// Their friction-cone wrenches.
    pub wrenches: Vec<Wrench>,
    tableau: Vec<f64>,
    basis: Vec<usize>,
}

impl ForceClosureScratch {
    /// Empty buffers.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Two contacts closer than this in point and in normal are one contact (see
/// [`distinct_contacts_into`]).
pub const DUPLICATE_CONTACT_DISTANCE: f64 = 1e-6;

/// Writes into `out` the contacts of `points_and_normals` without repeats: a contact whose point
/// and normal are both within [`DUPLICATE_CONTACT_DISTANCE`] of an earlier kept one is dropped.
/// Touching patches of neighbouring sub-shapes repeat corners; a repeated contact adds no
/// wrench and makes the hull needlessly degenerate for Qhull. These are the contacts ε is
/// computed from; the grasp-set file stores all of them (its format predates the rule).
pub fn distinct_contacts_into(
    points_and_normals: impl IntoIterator<Item = (Point3<f64>, Vector3<f64>)>,
    out: &mut Vec<Contact>,
) {
    out.clear();
    for (point, normal) in points_and_normals {
        push_distinct(out, Contact::new(point, normal));
    }
}

/// Appends `k` to `kept` unless it repeats one of them (the rule of [`distinct_contacts_into`]).
pub(crate) fn push_distinct(kept: &mut Vec<Contact>, k: Contact) {
    if !kept.iter().any(|o| {
        (o.point - k.point).norm() < DUPLICATE_CONTACT_DISTANCE
            && (o.normal - k.normal).norm() < DUPLICATE_CONTACT_DISTANCE
    }) {
        kept.push(k);
    }
}

/// [`distinct_contacts_into`] into a new vector.
pub fn distinct_contacts(
    points_and_normals: impl IntoIterator<Item = (Point3<f64>, Vector3<f64>)>,
) -> Vec<Contact> {
    let mut out = Vec::new();
    distinct_contacts_into(points_and_normals, &mut out);
    out
}

/// [`contact_wrenches`] into `out` (cleared first), so a caller can reuse one buffer.
///
/// # Errors
/// [`Error::InvalidInput`] for invalid parameters or a non-finite or zero-length contact.
pub fn contact_wrenches_into(
    contacts: &[Contact],
    params: &ForceClosureParams,
    out: &mut Vec<Wrench>,
) -> Result<()> {
    out.clear();
    params.validate()?;
    for (i, c) in contacts.iter().enumerate() {
        if !all_finite(c.point.coords.iter()) || !all_finite(c.normal.iter()) {
            return Err(Error::InvalidInput(format!(
                "contact {i} has a non-finite point or normal: {:?}",
                c
            )));
        }
        let len = c.normal.norm();
        if len < 1e-12 {
            return Err(Error::InvalidInput(format!(
                "contact {i} has a zero-length normal"
            )));
        }
        let n = c.normal / len;
        let inward = -n;
        let arm = c.point - params.center_of_mass;
        let mut push = |f: Vector3<f64>| {
            let tau = arm.cross(&f) / params.torque_scale;
            out.push(Wrench::new(f.x, f.y, f.z, tau.x, tau.y, tau.z));
        };
        if params.mu > 0.0 {
            let (t1, t2) = tangent_basis(&n);
            for j in 0..params.cone_edges {
                let theta = std::f64::consts::TAU * j as f64 / params.cone_edges as f64;
                push(inward + params.mu * (theta.cos() * t1 + theta.sin() * t2));
            }
        } else {
            push(inward);
        }
    }
    Ok(())
}

/// A cheap proof that a wrench set is **not** force closure, without a hull: a unit direction
/// `d̂` along which no wrench reaches further than [`EXCLUSION_TOLERANCE`]
/// (`max_i d̂·wᵢ ≤ EXCLUSION_TOLERANCE`), so the origin is outside the hull, on its boundary or
/// inside by less than that, and ε (by Qhull, as [`epsilon_of_wrenches`] computes it) is 0.
/// Returns that largest support `max_i d̂·wᵢ`, or `None` when no such direction was found: the
/// set may be force closure and only the hull can tell (the proof is one-sided, so using it to
/// skip hulls never changes an ε).
///
/// Sets of fewer than 7 wrenches are flat (their affine dimension is at most 5) and are
/// answered `Some(0.0)` without solving, as [`epsilon_of_wrenches`] gives them ε = 0.
///
/// How: a ray from the wrenches' centroid `ḡ` (inside the hull when the set is
/// full-dimensional) through the origin leaves the hull at `−α ḡ`; the origin is strictly
/// inside iff `α > 0`. The LP `max α` s.t. `Σλᵢwᵢ + (α+1)ḡ = ḡ`, `Σλᵢ = 1`, `λ ≥ 0` has 7 rows
/// whatever the number of wrenches, so a dense two-phase simplex (Bland's rule) solves it in
/// microseconds; its dual at the optimum is the exit facet's normal, which is checked against
/// every wrench here, so a numerically poor LP can only cost a hull, never a wrong answer.
pub fn exclusion_certificate(
    wrenches: &[Wrench],
    scratch: &mut ForceClosureScratch,
) -> Option<f64> {
    let n = wrenches.len();
    if n < LP_ROWS {
        return Some(0.0);
    }
    if wrenches.iter().any(|w| !all_finite(w.iter())) {
        return None;
    }
    let mut g = Wrench::zeros();
    for w in wrenches {
        g += w;
    }
    g /= n as f64;
    let scale = wrenches.iter().map(|w| w.amax()).fold(0.0, f64::max);
    // The ray needs a direction: a centroid at the origin means the origin is (nearly) the
    // centroid, i.e. inside if anything, and the hull decides.
    if scale <= 0.0 || g.norm() <= 1e-9 * scale {
        return None;
    }
    let d = solve_exit_facet(wrenches, &g, scratch)?;
    let len = d.norm();
    if !len.is_finite() || len <= 0.0 {
        return None;
    }
    let support = wrenches
        .iter()
        .map(|w| w.dot(&d) / len)
        .fold(f64::NEG_INFINITY, f64::max);
    (support <= EXCLUSION_TOLERANCE).then_some(support)
}

/// The two-phase simplex of [`exclusion_certificate`]: returns `-y_w`, minus the wrench part of
/// the optimal dual, or `None` when the solver cannot finish cleanly (degenerate basis it
/// cannot leave, iteration cap, unboundedness from round-off).
fn solve_exit_facet(
    wrenches: &[Wrench],
    g: &Wrench,
    scratch: &mut ForceClosureScratch,
) -> Option<Wrench> {
    let n = wrenches.len();
    // Columns: λ₀..λₙ₋₁, a = α + 1 (≥ 0, since λ uniform gives α = −1), 7 artificials, rhs.
    let col_a = n;
    let art0 = n + 1;
    let rhs = art0 + LP_ROWS;
    let width = rhs + 1;
    let obj = LP_ROWS; // the objective row (reduced costs) after the constraint rows
    let t = &mut scratch.tableau;
    t.clear();
    t.resize((LP_ROWS + 1) * width, 0.0);
    let mut sign = [1.0f64; LP_ROWS];
    for r in 0..LP_ROWS {
        let b = if r < 6 { g[r] } else { 1.0 };
        // Rows with a negative right-hand side are negated so the artificials start feasible.
        sign[r] = if b < 0.0 { -1.0 } else { 1.0 };
        let row = &mut t[r * width..(r + 1) * width];
        for (i, w) in wrenches.iter().enumerate() {
            row[i] = sign[r] * if r < 6 { w[r] } else { 1.0 };
        }
        row[col_a] = sign[r] * if r < 6 { g[r] } else { 0.0 };
        row[art0 + r] = 1.0;
        row[rhs] = sign[r] * b;
    }
    let basis = &mut scratch.basis;
    basis.clear();
    basis.extend(art0..art0 + LP_ROWS);

    // Phase 1: maximise −Σ artificials. Reduced cost of column j: c_B B⁻¹ A_j − c_j.
    for j in 0..width {
        let mut s = 0.0;
        for r in 0..LP_ROWS {
            s -= t[r * width + j];
        }
        t[obj * width + j] = if (art0..rhs).contains(&j) { 0.0 } else { s };
    }
    simplex_iterate(t, basis, width, art0)?;
    let scale_b = 1.0 + g.amax();
    if t[obj * width + rhs] < -1e-9 * scale_b {
        return None; // infeasible: impossible for this LP, so round-off; let the hull decide
    }
    // Drive artificials still basic (at zero) out of the basis.
    for r in 0..LP_ROWS {
        if basis[r] >= art0 {
            let row = &t[r * width..(r + 1) * width];
            // No non-artificial entry: the row is a combination of the others (a flat set, whose
            // wrenches' affine hull misses a dimension). The artificial stays basic at zero and
            // can never move, as no column has an entry in its row.
            if let Some(j) = (0..art0).find(|&j| row[j].abs() > 1e-9) {
                pivot(t, basis, width, r, j);
            }
        }
    }
    // Phase 2: maximise a (cost 1 on column a, 0 elsewhere; artificials may not re-enter).
    for j in 0..width {
        let mut s = 0.0;
        for r in 0..LP_ROWS {
            if basis[r] == col_a {
                s += t[r * width + j];
            }
        }
        t[obj * width + j] = s - if j == col_a { 1.0 } else { 0.0 };
    }
    simplex_iterate(t, basis, width, art0)?;
    // The dual of the (sign-flipped) rows is the objective row under the artificial columns
    // (their cost is 0 in phase 2); undo the flips.
    let mut d = Wrench::zeros();
    for k in 0..6 {
        d[k] = -sign[k] * t[obj * width + art0 + k];
    }
    Some(d)
}

/// Simplex iterations with Bland's rule on the tableau (maximisation; the objective row holds
/// reduced costs, optimal when none is negative). Only columns below `enter_limit` may enter.
/// `None` on unboundedness or when the iteration cap is hit.
fn simplex_iterate(
    t: &mut [f64],
    basis: &mut [usize],
    width: usize,
    enter_limit: usize,
) -> Option<()> {
    const REDUCED_COST_TOL: f64 = 1e-12;
    const PIVOT_TOL: f64 = 1e-12;
    let rhs = width - 1;
    let obj = LP_ROWS;
    // Bland's rule cannot cycle; the cap only guards against round-off loops.
    for _ in 0..50 * (width + LP_ROWS) {
        let Some(j) = (0..enter_limit).find(|&j| t[obj * width + j] < -REDUCED_COST_TOL) else {
            return Some(());
        };
        let mut leave: Option<(usize, f64)> = None;
        for r in 0..LP_ROWS {
            let a = t[r * width + j];
            if a > PIVOT_TOL {
                let ratio = t[r * width + rhs] / a;
                let better = match leave {
                    None => true,
                    Some((l, best)) => ratio < best || (ratio == best && basis[r] < basis[l]),
                };
                if better {
                    leave = Some((r, ratio));
                }
            }
        }
        let (r, _) = leave?;
        pivot(t, basis, width, r, j);
    }
    None
}

/// Gauss–Jordan pivot on row `r`, column `j` (every row, the objective row included).
fn pivot(t: &mut [f64], basis: &mut [usize], width: usize, r: usize, j: usize) {
    let p = t[r * width + j];
    for x in &mut t[r * width..(r + 1) * width] {
        *x /= p;
    }
    for k in 0..=LP_ROWS {
        if k == r {
            continue;
        }
        let f = t[k * width + j];
        if f != 0.0 {
            for c in 0..width {
                t[k * width + c] -= f * t[r * width + c];
            }
        }
    }
    basis[r] = j;
}

/// What [`screened_quality`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Screened {
    /// [`exclusion_certificate`] proved ε = 0; no hull was built. Holds the certificate's
    /// largest support.
    Excluded(f64),
    /// The hull was built: the quality [`epsilon_of_wrenches`] gives.
    Hull(ForceClosureQuality),
}

impl Screened {
    /// ε (0 when excluded).
    pub fn epsilon(&self) -> f64 {
        match self {
            Screened::Excluded(_) => 0.0,
            Screened::Hull(q) => q.epsilon,
        }
    }

    /// Hull volume (0 when excluded, where [`force_closure_quality`] would give the volume of
    /// a hull that does not contain the origin).
    pub fn volume(&self) -> f64 {
        match self {
            Screened::Excluded(_) => 0.0,
            Screened::Hull(q) => q.volume,
        }
    }
}

/// The ε of `contacts` as [`force_closure_quality`] computes it, with a hull only for sets
/// that [`exclusion_certificate`] cannot exclude: ε is bit for bit that of
/// [`force_closure_quality`], and so is the whole quality when the hull is built. An excluded
/// set has ε = 0 and no volume (its hull is never built; nothing keeps a set without force
/// closure). The wrenches are left in `scratch.wrenches`.
///
/// # Errors
/// As [`force_closure_quality`]: invalid parameters or contacts, or a Qhull failure
/// ([`Error::Hull`]) on a set that was not excluded.
pub fn screened_quality(
    contacts: &[Contact],
    params: &ForceClosureParams,
    scratch: &mut ForceClosureScratch,
) -> Result<Screened> {
    let mut wrenches = std::mem::take(&mut scratch.wrenches);
    let r = contact_wrenches_into(contacts, params, &mut wrenches).and_then(|()| {
        match exclusion_certificate(&wrenches, scratch) {
            Some(s) => Ok(Screened::Excluded(s)),
            None => epsilon_of_wrenches(&wrenches).map(Screened::Hull),
        }
    });
    scratch.wrenches = wrenches;
    r
}
