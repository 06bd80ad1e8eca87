//! The benchmarks' GFO problem set (`benches/data/gfo_problems.json`) is what
//! its generator gives, verdicts included; `DEXL_BLESS=1` rewrites the file.

#[path = "../benches/common/problem_set.rs"]
#[allow(dead_code)]
mod problem_set;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn the_problem_set_file_is_what_the_generator_gives() {
    let set = problem_set::generate();
    assert_eq!(set.problems.len(), problem_set::COUNT);
    let feasible = set.problems.iter().filter(|p| p.feasible).count();
    // Both verdicts are represented (the peers are compared on both).
    assert!(feasible > 100 && feasible < 900, "{feasible} feasible");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(problem_set::PATH);
    if std::env::var_os("DEXL_BLESS").is_some() {
        std::fs::write(&path, set.to_text()).expect("writes the set");
    }
    // Compared with tolerances, not bytes: the contact points go through the
    // platform's sin and cos, and a verdict through clarabel's arithmetic.
    let stored = problem_set::load();
    assert_eq!(stored.seed, set.seed);
    assert_eq!(stored.problems.len(), set.problems.len());
    for (i, (a, b)) in stored.problems.iter().zip(&set.problems).enumerate() {
        let numbers = |p: &problem_set::Problem| -> Vec<f64> {
            let mut v: Vec<f64> = p
                .contacts
                .iter()
                .flat_map(|c| c.point_m.iter().chain(&c.normal).copied().chain([c.mu]))
                .collect();
            v.extend(p.force_n.iter().chain(&p.moment_n_m));
            v
        };
        let same_problem = numbers(a)
            .iter()
            .zip(&numbers(b))
            .all(|(x, y)| close(*x, *y, 1e-12));
        assert!(same_problem, "problem {i} is not the generator's");
        assert_eq!(a.feasible, b.feasible, "problem {i}: verdict");
        if let (Some(x), Some(y)) = (a.sum_normal_n, b.sum_normal_n) {
            assert!(close(x, y, 1e-7), "problem {i}: Σ f_n {x} stored, {y} now");
        }
    }
}
