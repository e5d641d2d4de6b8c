//! `planner precompute` (a grasp set) and `planner policies` (the surface-normal policy
//! against reference \[1\]'s centre-approach policy).

use std::path::Path;

use grasp::grasp_policy::PolicyParams;
use grasp::grasp_set::GraspSet;
use grasp::precompute::{precompute, CandidatePolicy, PrecomputeParams, PrecomputeReport};
use planner::config::Config;
use serde_json::json;

use super::progress_bar;
use crate::cli::{Policy, SamplingArgs};

pub fn params_of(s: &SamplingArgs, robot: &str, policy: Policy) -> crate::Result<PrecomputeParams> {
    let configured = Config::load(s.config.as_deref())?.precompute_params(robot);
    Ok(PrecomputeParams {
        spacing: s.spacing.unwrap_or(configured.spacing),
        rolls: s.rolls,
        preshapes: s.preshapes.clone(),
        mu: s.mu,
        policy: match policy {
            Policy::Surface => CandidatePolicy::SurfaceNormal,
            Policy::Centre => CandidatePolicy::CentreApproach,
        },
        policy_params: PolicyParams {
            support_plane: !s.no_support_plane,
            ..PolicyParams::default()
        },
        ..configured
    })
}

pub fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> crate::Result<T> + Send,
) -> crate::Result<T> {
    match threads {
        None => f(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| crate::Error::InvalidInput(format!("cannot start {n} threads: {e}")))?
            .install(f),
    }
}

pub fn compute(
    robot: &str,
    hand: &str,
    object: &str,
    params: &PrecomputeParams,
    threads: Option<usize>,
) -> crate::Result<(GraspSet, PrecomputeReport)> {
    let r = robots::load_robot(robot)?;
    let o = robots::load_object(object)?;
    let bar = progress_bar(format!("{robot}/{hand} on {object}"));
    with_threads(threads, || Ok(precompute(&r, hand, &o, params, &bar)?))
}

/// `planner precompute`: computes the grasp set and writes it to `out`.
pub fn precompute_command(
    robot: &str,
    hand: &str,
    object: &str,
    out: &Path,
    policy: Policy,
    sampling: &SamplingArgs,
) -> crate::Result<()> {
    let params = params_of(sampling, robot, policy)?;
    let (set, report) = compute(robot, hand, object, &params, sampling.threads)?;
    set.write_to(out)?;
    println!(
        "{}: {} surface points x {} rolls x {} preshapes = {} candidates; {} placed; {} force closure ({:.1} %); {:.2} s, {:.0} candidates/s",
        out.display(),
        report.points,
        params.rolls,
        set.header.sampling.preshape_names.len(),
        report.candidates,
        report.placed,
        report.force_closure,
        100.0 * report.force_closure_share(),
        report.seconds,
        report.candidates as f64 / report.seconds.max(1e-9)
    );
    // The stages go to stderr: stdout is the one summary line scripts/grasp-sets parses.
    let s = &report.stages;
    eprintln!(
        "{}: {:.0} candidates/s, {:.2} s; stages (thread seconds summed over the workers): \
         setup {:.3} (wall), policy {:.3}, force-closure screen {:.3} ({} sets excluded without \
         a hull), hull and epsilon {:.3} ({} hulls, {} repeated sets reused), grasps {:.3}",
        out.display(),
        report.candidates as f64 / report.seconds.max(1e-9),
        report.seconds,
        s.setup,
        s.policy,
        s.screen,
        s.excluded,
        s.hull,
        s.hulls,
        s.reused_hulls,
        s.collect
    );
    Ok(())
}

/// `planner policies`: the share of force-closure grasps under both policies, per object.
pub fn policies(
    robot: &str,
    hand: &str,
    objects: &[String],
    json_out: Option<&Path>,
    sampling: &SamplingArgs,
) -> crate::Result<()> {
    let mut rows = Vec::new();
    println!("| object | policy | candidates | force closure | share |");
    println!("|---|---|---|---|---|");
    for object in objects {
        let mut shares = Vec::new();
        for policy in [Policy::Surface, Policy::Centre] {
            let params = params_of(sampling, robot, policy)?;
            let (_, r) = compute(robot, hand, object, &params, sampling.threads)?;
            println!(
                "| {object} | {policy:?} | {} | {} | {:.1} % |",
                r.candidates,
                r.force_closure,
                100.0 * r.force_closure_share()
            );
            shares.push(r.force_closure_share());
            rows.push(
                json!({"object": object, "policy": format!("{policy:?}").to_lowercase(),
                "candidates": r.candidates, "force_closure": r.force_closure,
                "share": r.force_closure_share()}),
            );
        }
        let ratio = if shares[1] > 0.0 {
            format!("{:.2} x", shares[0] / shares[1])
        } else {
            "no centre-policy grasp".to_string()
        };
        println!("| {object} | surface / centre | | | {ratio} |");
    }
    if let Some(path) = json_out {
        let doc = json!({"robot": robot, "hand": hand, "spacing": sampling.spacing,
            "rolls": sampling.rolls, "mu": sampling.mu, "rows": rows});
        std::fs::write(path, serde_json::to_string_pretty(&doc).unwrap_or_default())
            .map_err(|e| crate::Error::InvalidInput(format!("{}: {e}", path.display())))?;
    }
    Ok(())
}
