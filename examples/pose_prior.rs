//! Learns the pose prior (`data/pose_prior.tsv`) from the tuning part of the
//! bundled motion capture:
//! `cargo run --release --example pose_prior -- data/pose_prior.tsv`.
//!
//! Every tuning clip is played by three bodies (the scenes' spread of
//! statures and proportions) and by their mirror images (left and right
//! swapped), our skeleton of each body is fitted to every second frame in
//! 3D (`fit::ik`, warm-started from the frame before), and a mixture of
//! eight full-covariance Gaussians (as SMPLify learned from CMU) is learned
//! over the joint angles (`fit::learn`). The held-out clips are never
//! learned from; they are only reported (the skeleton's reach per class,
//! and how likely the prior finds them, also written into the file's
//! comments).

use glam::DVec3;
use mocapd::body::{BodyDims, NUM_DOFS};
use mocapd::coco::{MIRROR, NUM_KEYPOINTS};
use mocapd::fit::{ik, learn, prior};
use mocapd::sim::clips::{Class, CLIPS};
use mocapd::sim::Part;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

const BODIES: usize = 3;
const COMPONENTS: usize = 8;
const EM_ROUNDS: u32 = 80;
/// A floor of (0.03 rad)^2 on every angle's variance.
const REG: f64 = 0.03 * 0.03;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [out] = &args[..] else {
        eprintln!("usage: pose_prior OUT_FILE");
        std::process::exit(64);
    };
    let mut rng = SmallRng::seed_from_u64(2026);
    let tune = angles_of(Part::Tune, &mut rng);
    let held = angles_of(Part::Held, &mut rng);
    let mix = learn::learn(&tune, COMPONENTS, EM_ROUNDS, REG, 1);
    let (lt, lh) = (
        learn::mean_log_density(&mix, &tune),
        learn::mean_log_density(&mix, &held),
    );
    println!(
        "{} tuning samples; mean log-density: tuning {lt:.2}, held-out {lh:.2}",
        tune.len()
    );
    let comments = [
        "mocapd's learned pose prior: a Gaussian mixture over the joint angles".to_string(),
        "spine..right knee (skeleton DOFs 6..28, radians), see src/fit/prior.rs.".into(),
        "Learned from the tuning clips of data/mocap (CMU Graphics Lab Motion".into(),
        "Capture Database, mocap.cs.cmu.edu) by".into(),
        "cargo run --release --example pose_prior -- data/pose_prior.tsv".into(),
        format!(
            "{} samples, {COMPONENTS} components, {EM_ROUNDS} EM rounds, variance floor {REG}; \
             mean log-density: tuning {lt:.2}, held-out {lh:.2}",
            tune.len()
        ),
    ];
    std::fs::write(out, mix.write(&comments)).unwrap_or_else(|e| {
        eprintln!("pose_prior: {out}: {e}");
        std::process::exit(1);
    });
}

/// Joint angles of every second frame of `part`'s clips, three bodies each,
/// mirrored and not; prints how well the skeleton reaches each class.
fn angles_of(part: Part, rng: &mut SmallRng) -> Vec<prior::Angles> {
    let mut out = Vec::new();
    for class in Class::ALL {
        let mut rms = Vec::new();
        for clip in CLIPS.iter().filter(|c| c.class == class && c.part == part) {
            for _ in 0..BODIES {
                let f = [0.05, 0.05, 0.05, 0.05, 0.05, 0.07, 0.07, 0.07].map(|s: f64| {
                    let n: f64 = rng.sample(StandardNormal);
                    (1.0 + s * n).clamp(1.0 - 2.5 * s, 1.0 + 2.5 * s)
                });
                let dims = BodyDims::from_stature(rng.random_range(1.55..1.95)).scaled(&f);
                let m = clip.motion(dims.stature).with_body(&dims);
                let skel = ik::mocap_skeleton(dims);
                for mirror in [false, true] {
                    let mut q: Option<[f64; NUM_DOFS]> = None;
                    for frame in m.frames.iter().step_by(2) {
                        let target = if mirror { mirrored(frame) } else { *frame };
                        let (mut x, n) = match q {
                            Some(q) => (q, 30),
                            None => (ik::initial(&skel, &target), 80),
                        };
                        rms.push(ik::solve(&skel, &target, &mut x, n).rms);
                        out.push(prior::angles(&x));
                        q = Some(x);
                    }
                }
            }
        }
        rms.sort_by(f64::total_cmp);
        if let (Some(mid), Some(p95)) = (rms.get(rms.len() / 2), rms.get(rms.len() * 19 / 20)) {
            println!(
                "{:>6} {:>10}: {:5} frames, skeleton fit rms median {:.1} mm, 95th {:.1} mm",
                part.name(),
                class.name(),
                rms.len(),
                mid * 1e3,
                p95 * 1e3
            );
        }
    }
    out
}

/// The frame seen in a mirror: x negated, left and right swapped.
fn mirrored(f: &[DVec3; NUM_KEYPOINTS]) -> [DVec3; NUM_KEYPOINTS] {
    std::array::from_fn(|k| f[MIRROR[k]] * DVec3::new(-1.0, 1.0, 1.0))
}
