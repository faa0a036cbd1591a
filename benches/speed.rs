//! The fitting speed benchmark: `Crowd(n)` scenes (n = 1..=6 people in view,
//! seed 1, noise 1) through the tracker with our Gauss-Newton solver at the
//! default iterations and the paper's plain gradient optimiser at 6, 30 and
//! 100 iterations, one table row each. `cargo bench --bench speed`.
//!
//! Times are `Tracker::step` wall time divided by the people fitted that
//! frame (`mocapd::bench::run_scene`), median and p99 over the frames. This
//! measures one thread: the tracker is single-threaded, and nothing is
//! pinned to a core, so expect some noise from the rest of the machine.
//! `ratio` is the row's median over the Gauss-Newton median of the same n in
//! the same run.

use mocapd::bench::{quantile, run_scene, scene_config};
use mocapd::sim::{generate, Scenario};

/// (solver, iterations); None = the default config, the ratios' reference.
const VARIANTS: [(&str, Option<u32>); 4] = [
    ("gauss-newton", None),
    ("gradient", Some(6)),
    ("gradient", Some(30)),
    ("gradient", Some(100)),
];

fn main() {
    println!(
        "{:>7} {:<12} {:>5} {:>9} {:>9} {:>7} {:>6} {:>6}",
        "persons", "solver", "iters", "med us", "p99 us", "MPJPE", "count", "ratio"
    );
    for scenario in Scenario::CROWDS {
        let scene = generate(scenario, 1, 1.0);
        let mut reference = f64::NAN;
        for (solver, iterations) in VARIANTS {
            let fit = match iterations {
                None => "[fit]\n".to_string(),
                Some(it) => format!(
                    "[fit]\nsolver = \"{solver}\"\niterations = {it}\nbirth_iterations = {}\n",
                    it.max(30)
                ),
            };
            let cfg = scene_config(&scene, &fit);
            assert_eq!(cfg.fit.solver, solver);
            let run = run_scene(&cfg, &scene);
            let median = quantile(&run.ns_per_person, 0.5) / 1e3;
            if iterations.is_none() {
                reference = median;
            }
            println!(
                "{:>7} {:<12} {:>5} {:>9.1} {:>9.1} {:>7.1} {:>6.3} {:>6.2}",
                scenario.scripts().len(),
                solver,
                cfg.fit.iterations,
                median,
                quantile(&run.ns_per_person, 0.99) / 1e3,
                run.report.mpjpe_mm,
                run.report.count_accuracy,
                median / reference,
            );
        }
    }
}
