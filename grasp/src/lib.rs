//! The offline half of "Grasp Planning in Complex Scenes" (Berenson et al., 2007, sections
//! II-A..C): force-closure grasp sets, computed once per hand and object.
//!
//! - [`grasp_policy`]: the paper's grasping policy (Fig. 3): palm at P_t along P_d, rolled by
//!   P_r, in preshape P_p, backed out of collision, fingers closed until contact.
//! - [`force_closure`]: the ε force-closure quality of a set of contacts (friction cones,
//!   6-D wrench hull by Qhull), a cheap exact screen that proves sets not force closure
//!   without a hull, and an independent LP force-closure test.
//! - [`grasp_set`]: the versioned, checksummed binary grasp-set file, with the hashes of the
//!   models it was computed for, and a cache directory keyed by hand, object and parameters.
//! - [`precompute`]: N·R·M candidates from ray-grid surface samples, run through the policy
//!   in parallel, scored by [`force_closure`], kept in a [`GraspSet`]; and the centre-approach
//!   policy of the paper's reference \[1\] for comparison.
//! - [`error`]: the crate's one error type.
//!
//! Nothing here knows scenes, motion or messages. Conventions and the file layout are
//! documented in `docs/force-closure.md` and `docs/grasp-sets.md`.

#![warn(missing_docs)]

pub mod error;
pub mod force_closure;
pub mod grasp_policy;
pub mod grasp_set;
pub mod precompute;

pub use error::{Error, HashedModel, Result};
pub use force_closure::{
    contact_wrenches, contact_wrenches_into, distinct_contacts, epsilon_of_wrenches,
    exclusion_certificate, force_closure_quality, lp_force_closure, max_distance_from,
    screened_quality, wrench_rank, Contact, ForceClosureParams, ForceClosureQuality,
    ForceClosureScratch, LpForceClosure, Screened, Wrench,
};
pub use grasp_set::{
    hash_bytes, Grasp, GraspCache, GraspCacheKey, GraspContact, GraspSet, GraspSetHeader,
    SamplingParams,
};
