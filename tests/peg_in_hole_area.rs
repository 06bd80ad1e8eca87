//! The Karlsruhe paper §7 on the contacts `examples/peg_in_hole.dex` documents: the interval
//! search over the paper's task force area (fx ∈ [0, 550] mN, fz ∈ [0, 320] mN,
//! my ∈ [−33000, 0] mN·mm, Ψ_max = 1100 mN, ε = 0.01 mN) with the peg's weight gives
//! one internal force for the whole area, of the paper's order
//! (λ1, λ2, λ3) = (5400, 6300, 5200) mN.

use dexl_lang::program::{ForceSpec, Statement};
use dexl_runtime::contact::{Contact, ContactModel};
use dexl_runtime::interp::forces::ForcePlan;
use dexl_runtime::math::Wrench;
use nalgebra::Vector3;

#[test]
fn peg_in_hole_area_gives_internal_forces_of_the_papers_order() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/peg_in_hole.dex");
    let text = std::fs::read_to_string(path).expect("the example exists");
    let program = dexl_lang::check_source(path, &text).expect("the example checks");
    let grasp = &program.grasps[0];
    let contacts: Vec<Contact> = grasp
        .contacts
        .iter()
        .map(|c| {
            Contact::new(
                c.name.clone(),
                Vector3::from(c.point_m),
                Vector3::from(c.normal),
                ContactModel::PF,
                c.mu,
            )
        })
        .collect();
    let spec = program
        .statements
        .iter()
        .find_map(|s| match s {
            Statement::Move(m) => match &m.force {
                Some(f @ ForceSpec::OptimalOver { .. }) => Some(f.clone()),
                _ => None,
            },
            _ => None,
        })
        .expect("the example has an `optimal over` move");
    let peg = &program.objects[0];
    let weight = Wrench::new(
        Vector3::new(0.0, 0.0, -9.81 * peg.mass_kg),
        Vector3::zeros(),
    );
    let plan = ForcePlan::new(
        &spec,
        &contacts,
        &weight,
        &grasp.normal_force_n,
        &[],
        &program.force_areas,
        &dexl_runtime::math::Pose::identity(),
        Default::default(),
    )
    .expect("the area can be compensated");
    let ForcePlan::Squeeze(lambda) = plan else {
        panic!("the interval search plans pairwise squeezes, got {plan:?}");
    };
    // Pairs (f1, f2), (f1, f3), (f2, f3) of the example; the paper's order of size.
    let paper = [5.4, 6.3, 5.2];
    assert_eq!(lambda.len(), 3);
    for (got, want) in lambda.iter().zip(paper) {
        assert!(
            *got > want / 2.0 && *got < want * 2.0,
            "λ = {lambda:?} N is not of the order of the paper's {paper:?} N"
        );
    }
    // This script's own result (tolerance 1e-3 relative: the optimum is flat along one
    // direction of λ, see docs/math/stability_security.md).
    let own = [4.6463, 5.2896, 5.4830];
    for (got, want) in lambda.iter().zip(own) {
        assert!(
            (got - want).abs() <= 1e-3 * want,
            "λ = {lambda:?} N differs from this script's recorded {own:?} N"
        );
    }
}
