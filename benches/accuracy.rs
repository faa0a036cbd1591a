//! The accuracy benchmark. `cargo bench --bench accuracy [-- scripted|real|moves|tune]`.
//!
//! - scripted: every scripted scenario through the full method, the
//!   paper's two ablations (no skeleton personalisation, no initial
//!   localisation) and the paper's optimiser, one table row each;
//! - real: the scenes of real motion capture, their tuning part (seeds 1..)
//!   and their held-out part (other clips, cameras, stage; seeds 101..),
//!   with and without detector noise, then the errors of each motion class
//!   and each joint in both parts;
//! - moves: the scripted moves the clips lack (sitting, kicking, crouching,
//!   turning), the car cabin, the approach to a kiosk and the office (legs
//!   hidden by desks and a counter), both parts as the real ones, with the
//!   upper body's figures (head and arms at the shoulder centre, the
//!   shoulder centre's error) that matter where the legs are never seen.
//!
//! `-- tune` runs the tuning part of the real scenes, the moves and the
//! cabin alone, for tuning runs.
//! MOCAPD_BENCH_EXTRA appends TOML to every config (for tuning runs: tune
//! on the scripted scenes and the tuning part, never on the held-out one);
//! MOCAPD_BENCH_SEEDS sets how many seeds each row averages (default 6:
//! fewer let one person's depth-mirrored limb swing a row by several mm).

use mocapd::bench::{quantile, run_scene, scene_config};
use mocapd::coco::{BODY_JOINTS, NAMES};
use mocapd::sim::eval::MotionScore;
use mocapd::sim::{generate, Part, Report, Scenario};
use std::collections::BTreeMap;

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
    let only: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    const PARTS: [&str; 4] = ["scripted", "real", "moves", "tune"];
    if let Some(bad) = only.iter().find(|o| !PARTS.contains(&o.as_str())) {
        eprintln!("accuracy: unknown part \"{bad}\" (use scripted, real, moves or tune)");
        std::process::exit(64);
    }
    let wants = |part: &str| only.is_empty() || only.iter().any(|o| o == part);
    let tune = only.iter().any(|o| o == "tune");
    let tuning = |all: &[Scenario]| -> Vec<Scenario> {
        let part = |s: &&Scenario| !tune || s.part() == Some(Part::Tune);
        all.iter().filter(part).copied().collect()
    };
    if wants("scripted") {
        scripted(&extra, seeds);
    }
    if wants("real") || tune {
        let scenes = if wants("real") {
            Scenario::REAL.to_vec()
        } else {
            tuning(&Scenario::REAL)
        };
        parts("Real motion (CMU clips)", &extra, seeds, &scenes);
    }
    if wants("moves") || tune {
        let all = &Scenario::MOVES;
        let scenes = if wants("moves") {
            all.to_vec()
        } else {
            tuning(all)
        };
        parts("Scripted moves and the cabin", &extra, seeds, &scenes);
    }
}

const HEADER: [&str; 12] = [
    "count", "recall", "MPJPE", "PA-MPJ", "root m", "root%", "IDsw", "dup", "accel", "hgt m",
    "us/pers", "prec",
];

/// The table head: the row's name columns, then the metrics.
fn header(first: &str, second: &str) {
    println!(
        "{first:<13} {second:<19} {:>6} {:>6} {:>7} {:>7} {:>7} {:>6} {:>4} {:>4} {:>6} {:>6} {:>7} {:>6}",
        HEADER[0], HEADER[1], HEADER[2], HEADER[3], HEADER[4], HEADER[5], HEADER[6], HEADER[7],
        HEADER[8], HEADER[9], HEADER[10], HEADER[11],
    );
}

/// One row: the means over `rows` (a scene's seeds) and the median time.
fn row(first: &str, second: &str, rows: &[Report], times: &[f64]) {
    let mean = |f: fn(&Report) -> f64| rows.iter().map(f).sum::<f64>() / rows.len() as f64;
    println!(
        "{first:<13} {second:<19} {:>6.3} {:>6.3} {:>7.1} {:>7.1} {:>7.3} {:>6.2} {:>4} {:>4} {:>6.2} {:>6.3} {:>7.1} {:>6.3}",
        mean(|r| r.count_accuracy),
        mean(|r| r.recall),
        mean(|r| r.mpjpe_mm),
        mean(|r| r.pa_mpjpe_mm),
        mean(|r| r.root_err_m),
        mean(|r| r.root_err_pct),
        rows.iter().map(|r| r.id_switches).sum::<u32>(),
        rows.iter().map(|r| r.duplicates).sum::<usize>(),
        mean(|r| r.accel_err),
        mean(|r| r.height_err_m),
        quantile(times, 0.5) / 1e3,
        mean(|r| r.precision),
    );
}

/// Runs `scenario` over `seeds` under `toml`: the reports and the
/// per-person step times.
fn runs(
    scenario: Scenario,
    seeds: impl Iterator<Item = u64>,
    noise: f64,
    toml: &str,
) -> (Vec<Report>, Vec<f64>) {
    let mut rows: Vec<Report> = Vec::new();
    let mut times = Vec::new();
    for seed in seeds {
        let scene = generate(scenario, seed, noise);
        let cfg = scene_config(&scene, toml);
        let run = run_scene(&cfg, &scene);
        times.extend(run.ns_per_person);
        rows.push(run.report);
    }
    (rows, times)
}

/// Scenes of a tuning and a held-out part: a row a scene and noise level,
/// then per motion class and per joint, pooled over scenes and seeds; for
/// seated scenes the upper body's figures too.
fn parts(title: &str, extra: &str, seeds: u64, scenes: &[Scenario]) {
    let held = scenes.iter().any(|s| s.part() == Some(Part::Held));
    let parts = match held {
        true => format!(
            "tuning part seeds 1..={seeds}, held-out part seeds 101..={}",
            100 + seeds
        ),
        false => format!("tuning part alone, seeds 1..={seeds}"),
    };
    println!("\n{title}; {parts}");
    header("scene", "detections");
    // (part, motion) -> (persons in view, matched, sums of matched-weighted metrics)
    let mut pooled: BTreeMap<(Part, String), Pool> = BTreeMap::new();
    for &scenario in scenes {
        let part = scenario.part().expect("the scene has a part");
        let first = if part == Part::Tune { 1 } else { 101 };
        let mut pool = Vec::new();
        for (label, noise) in [("noisy (default)", 1.0), ("exact keypoints", 0.0)] {
            let (rows, times) = runs(scenario, first..first + seeds, noise, extra);
            row(scenario.name(), label, &rows, &times);
            if noise > 0.0 {
                pool = rows;
            }
        }
        if scenario.seated() {
            // What configs/in-car-can.toml tells a cabin user to set, and
            // what the motion classes of seated people pool.
            let toml = merge(&mocapd::sim::in_car_keys(), extra);
            let (rows, times) = runs(scenario, first..first + seeds, 1.0, &toml);
            row(scenario.name(), "noisy, in-car cfg", &rows, &times);
            pool = rows;
        }
        for m in pool.iter().flat_map(|r| r.per_motion.iter()) {
            let key = (part, m.motion.clone());
            pooled.entry(key).or_default().add(m);
        }
    }
    println!(
        "\nPer motion class (noisy detections, pooled over scenes and seeds; seated scenes with the in-car config)"
    );
    println!(
        "{:<11} {:<9} {:>7} {:>6} {:>7} {:>7} {:>7} {:>6} {:>6}",
        "motion", "part", "persons", "recall", "MPJPE", "PA-MPJ", "root m", "root%", "hgt m"
    );
    let mut joints: BTreeMap<Part, Pool> = BTreeMap::new();
    for ((part, motion), p) in &pooled {
        let s = p.means();
        println!(
            "{motion:<11} {:<9} {:>7} {:>6.3} {:>7.1} {:>7.1} {:>7.3} {:>6.2} {:>6.3}",
            part.name(),
            p.persons,
            p.matched as f64 / p.persons as f64,
            s[0],
            s[1],
            s[2],
            s[3],
            s[4],
        );
        joints.entry(*part).or_default().merge(p);
    }
    println!("\nPer joint, root-aligned mm (noisy detections, all motions)");
    joint_table("part", joints.iter().map(|(part, p)| (part.name(), p)));
    if !scenes.iter().any(|s| s.seated()) {
        return;
    }
    println!(
        "\nUpper body: head and arms aligned at the shoulder centre, the shoulder centre's error\n\
         (noisy detections, pooled over scenes and seeds)"
    );
    println!(
        "{:<11} {:<9} {:>7} {:>6} {:>7} {:>7} {:>6}",
        "motion", "part", "persons", "recall", "upper", "shou m", "shou%"
    );
    for ((part, motion), p) in &pooled {
        let u = p.upper.map(|s| s / p.matched as f64);
        println!(
            "{motion:<11} {:<9} {:>7} {:>6.3} {:>7.1} {:>7.3} {:>6.2}",
            part.name(),
            p.persons,
            p.matched as f64 / p.persons as f64,
            u[0],
            u[1],
            u[2],
        );
    }
}

/// Each pool's mean error per body joint, a row each.
fn joint_table<'a>(first: &str, rows: impl Iterator<Item = (&'a str, &'a Pool)>) {
    let names: Vec<String> = BODY_JOINTS.iter().map(|&k| short(NAMES[k])).collect();
    println!(
        "{first:<11} {}",
        names.iter().map(|n| format!("{n:>7}")).collect::<String>()
    );
    for (name, p) in rows {
        let v: String = (p.joints.iter())
            .map(|s| format!("{:>7.0}", s / p.matched as f64))
            .collect();
        println!("{name:<11} {v}");
    }
}

/// Motion scores pooled over runs: persons, matched pairs, and the sums of
/// the mean errors weighted by matched pairs (MPJPE, PA-MPJPE, root m,
/// root %, height m; and each joint's).
#[derive(Default)]
struct Pool {
    persons: usize,
    matched: usize,
    sums: [f64; 5],
    joints: [f64; 12],
    /// Upper-body MPJPE, shoulder centre m and %.
    upper: [f64; 3],
}

impl Pool {
    fn add(&mut self, m: &MotionScore) {
        let w = m.matched as f64;
        self.persons += m.truth_persons;
        self.matched += m.matched;
        let v = [
            m.mpjpe_mm,
            m.pa_mpjpe_mm,
            m.root_err_m,
            m.root_err_pct,
            m.height_err_m,
        ];
        // A motion with no match has NaN means and adds nothing.
        if m.matched > 0 {
            self.sums.iter_mut().zip(v).for_each(|(s, x)| *s += w * x);
            let j = self.joints.iter_mut().zip(m.joint_err_mm);
            j.for_each(|(s, x)| *s += w * x);
            let u = [m.upper_mpjpe_mm, m.shoulder_err_m, m.shoulder_err_pct];
            self.upper.iter_mut().zip(u).for_each(|(s, x)| *s += w * x);
        }
    }

    fn merge(&mut self, o: &Pool) {
        self.persons += o.persons;
        self.matched += o.matched;
        self.sums.iter_mut().zip(o.sums).for_each(|(s, x)| *s += x);
        self.joints
            .iter_mut()
            .zip(o.joints)
            .for_each(|(s, x)| *s += x);
        self.upper
            .iter_mut()
            .zip(o.upper)
            .for_each(|(s, x)| *s += x);
    }

    fn means(&self) -> [f64; 5] {
        self.sums.map(|s| s / self.matched as f64)
    }
}

/// "left_shoulder" as "l_shou".
fn short(name: &str) -> String {
    match name.split_once('_') {
        Some((side, joint)) => format!("{}_{}", &side[..1], &joint[..joint.len().min(4)]),
        None => name.chars().take(6).collect(),
    }
}

/// The scripted scenes through the full method, the ablations and the
/// paper's optimiser.
fn scripted(extra: &str, seeds: u64) {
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
    header("scenario", "variant");
    let mut joints: Vec<(&str, Pool)> = Vec::new();
    for scenario in Scenario::ALL {
        for (name, variant) in variants {
            let (rows, times) = runs(scenario, 1..=seeds, 1.0, &merge(variant, extra));
            row(scenario.name(), name, &rows, &times);
            if variant.is_empty() {
                let mut pool = Pool::default();
                rows.iter()
                    .flat_map(|r| &r.per_motion)
                    .for_each(|m| pool.add(m));
                joints.push((scenario.name(), pool));
            }
        }
    }
    println!("\nPer joint, root-aligned mm (full method)");
    joint_table("scenario", joints.iter().map(|(n, p)| (*n, p)));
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
