//! ε row: `grasp::force_closure::epsilon_of_wrenches` (Qhull through the qhull crate) on
//! wrench sets of grasp-like contact sets on object 1 (seeded): three patches of three
//! neighbouring surface samples each, 9 contacts × 8 cone edges = 72 wrenches, about what a
//! precomputed grasp carries (issue 17: 9.4 contacts). Writes the wrenches and our ε.

use std::hint::black_box;

use grasp::force_closure::{
    contact_wrenches, epsilon_of_wrenches, max_distance_from, Contact, ForceClosureParams,
};
use nalgebra::Point3;
use peers::{print_result, time_reps, Args};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

fn main() {
    let args = Args::parse();
    let object = robots::load_object("object1").unwrap();
    let samples = object.sample_surface(0.01, 0.0).unwrap();
    let points: Vec<Point3<f64>> = samples.iter().map(|s| s.point).collect();
    let center = Point3::from(
        points
            .iter()
            .map(|p| p.coords)
            .sum::<nalgebra::Vector3<f64>>()
            / points.len() as f64,
    );
    let params = ForceClosureParams::new(center, max_distance_from(&center, &points));
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let mut sets = Vec::new();
    while sets.len() < 60 {
        let mut contacts = Vec::new();
        for _ in 0..3 {
            let i = rng.gen_range(0..samples.len() - 3);
            for s in &samples[i..i + 3] {
                contacts.push(Contact::new(s.point, s.normal));
            }
        }
        let w = contact_wrenches(&contacts, &params).unwrap();
        // Only sets whose hull is full-dimensional: the rest never reach Qhull on either side.
        if let Ok(q) = epsilon_of_wrenches(&w) {
            if q.hull_dim == 6 {
                sets.push((w, q.epsilon));
            }
        }
    }
    let fc = sets.iter().filter(|s| s.1 > 0.0).count();
    eprintln!(
        "epsilon: {} wrench sets of {} wrenches, {fc} force closure",
        sets.len(),
        sets[0].0.len()
    );
    args.write_inputs(&json!({
        "sets": sets.iter().map(|(w, _)| w.iter().map(|x| x.as_slice().to_vec()).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "epsilon": sets.iter().map(|s| s.1).collect::<Vec<_>>(),
    }));
    let ns = time_reps(args.reps, sets.len(), |i| {
        black_box(epsilon_of_wrenches(black_box(&sets[i].0)).unwrap());
    });
    print_result(
        &format!(
            "grasp epsilon_of_wrenches (Qhull \"Qt\", with the hull volume), {} wrenches",
            sets[0].0.len()
        ),
        &ns,
        json!({"sets": sets.len(), "force_closure": fc}),
    );
}
