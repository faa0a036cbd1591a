//! The accuracy benchmark: every scenario through the full method and the
//! paper's two ablations (no skeleton personalisation, no initial
//! localisation), one table row each. `cargo bench --bench accuracy`.
//! MOCAPD_BENCH_EXTRA appends TOML to every config (for tuning runs);
//! MOCAPD_BENCH_SEEDS sets how many seeds each row averages (default 6:
//! fewer let one person's depth-mirrored limb swing a row by several mm).

use mocapd::bench::{quantile, run_scene, scene_config};
use mocapd::sim::{generate, Report, Scenario};

/// The paper's optimiser: plain gradient steps, fixed narrow kernel.
macro_rules! paper_optimiser {
    () => {
        "[fit]\nsolver = \"gradient\"\niterations = 30\nbirth_iterations = 100\nanneal = 1.0\nbirth_anneal = 1.0\n"
    };
}
const PAPER_OPTIMISER: &str = paper_optimiser!();

fn main() {
    let extra = std::env::var("MOCAPD_BENCH_EXTRA")
        .unwrap_or_default()
        .replace("\\n", "\n");
    let seeds: u64 = std::env::var("MOCAPD_BENCH_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(6);
    let variants = [
        ("full method", ""),
        (
            "no personalisation",
            "[tracking]\npersonalize_skeleton = false\n",
        ),
        ("no localisation", "[tracking]\nlocalize_init = false\n"),
        ("paper optimiser", PAPER_OPTIMISER),
        (
            "paper opt, no loc.",
            concat!("[tracking]\nlocalize_init = false\n", paper_optimiser!()),
        ),
    ];
    println!(
        "{:<10} {:<19} {:>6} {:>6} {:>7} {:>7} {:>7} {:>6} {:>4} {:>6} {:>6} {:>7}",
        "scenario",
        "variant",
        "count",
        "recall",
        "MPJPE",
        "PA-MPJ",
        "root m",
        "root%",
        "IDsw",
        "accel",
        "hgt m",
        "us/pers"
    );
    for scenario in Scenario::ALL {
        for (name, variant) in variants {
            let mut rows: Vec<Report> = Vec::new();
            let mut times = Vec::new();
            for seed in 1..=seeds {
                let scene = generate(scenario, seed, 1.0);
                let cfg = scene_config(&scene, &merge(variant, &extra));
                let run = run_scene(&cfg, &scene);
                times.extend(run.ns_per_person);
                rows.push(run.report);
            }
            let mean = |f: fn(&Report) -> f64| rows.iter().map(f).sum::<f64>() / rows.len() as f64;
            println!(
                "{:<10} {:<19} {:>6.3} {:>6.3} {:>7.1} {:>7.1} {:>7.3} {:>6.2} {:>4} {:>6.2} {:>6.3} {:>7.1}",
                scenario.name(),
                name,
                mean(|r| r.count_accuracy),
                mean(|r| r.recall),
                mean(|r| r.mpjpe_mm),
                mean(|r| r.pa_mpjpe_mm),
                mean(|r| r.root_err_m),
                mean(|r| r.root_err_pct),
                rows.iter().map(|r| r.id_switches).sum::<u32>(),
                mean(|r| r.accel_err),
                mean(|r| r.height_err_m),
                quantile(&times, 0.5) / 1e3,
            );
        }
    }
}

/// Joins two TOML snippets section by section; keys of `b` override `a`'s.
fn merge(a: &str, b: &str) -> String {
    let mut out: toml::Table = a.parse().expect("variant TOML");
    let extra: toml::Table = b.parse().expect("MOCAPD_BENCH_EXTRA is not valid TOML");
    for (section, v) in extra {
        match (out.get_mut(&section), v) {
            (Some(toml::Value::Table(t)), toml::Value::Table(add)) => t.extend(add),
            (_, v) => {
                out.insert(section, v);
            }
        }
    }
    toml::to_string(&out).expect("TOML")
}
