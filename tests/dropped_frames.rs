//! Dropped frames: a daemon that cannot keep up processes every other frame
//! (or every third). The tracker takes the frame time (velocities per
//! second, the acceleration prior scaled to the interval, the lifecycle in
//! seconds), so fitting a subsampled scene must stay close to fitting all of
//! it: the same counts, no ID switches, and MPJPE within 10 mm of the
//! full-rate fit (with per-frame velocities, every other frame measured
//! 86 mm against 58 on `walk`).

use mocapd::bench::{run_frames, scene_config};
use mocapd::sim::{generate, Scenario};

#[test]
fn subsampled_frames_stay_close_to_the_full_rate_fit() {
    const SEEDS: u64 = 2;
    for scenario in [Scenario::Walk, Scenario::Crossing] {
        // Mean MPJPE over the seeds: every frame, every 2nd, every 3rd.
        let mut mpjpe = [0.0; 3];
        for seed in 1..=SEEDS {
            let scene = generate(scenario, seed, 1.0);
            let cfg = scene_config(&scene, "");
            let full = run_frames(&cfg, &scene, |_| true).report;
            for (k, step) in [1, 2, 3].into_iter().enumerate() {
                let r = run_frames(&cfg, &scene, |i| i % step == 0).report;
                eprintln!(
                    "{scenario:?} seed {seed}, every {step}: MPJPE {:.1} mm, count accuracy {:.3}, ID switches {}",
                    r.mpjpe_mm, r.count_accuracy, r.id_switches
                );
                mpjpe[k] += r.mpjpe_mm / SEEDS as f64;
                // Two matched frames confirm a birth, so at a lower rate
                // each person entering is counted a processed frame later:
                // crossing seed 1 at every 3rd frame counts 0.960 against
                // 0.993 at full rate (against 0.977 at birth_score 0.5,
                // whose full-rate births waited for a good score; the
                // subsampled fit is the same at both).
                assert!(
                    r.count_accuracy >= full.count_accuracy - 0.04,
                    "{scenario:?} seed {seed} every {step}: count accuracy {:.3} against {:.3}",
                    r.count_accuracy,
                    full.count_accuracy
                );
                assert_eq!(r.id_switches, 0, "{scenario:?} seed {seed} every {step}");
            }
        }
        for (k, step) in [(1, 2), (2, 3)] {
            assert!(
                mpjpe[k] <= mpjpe[0] + 10.0,
                "{scenario:?} every {step}: MPJPE {:.1} mm against {:.1} at full rate",
                mpjpe[k],
                mpjpe[0]
            );
        }
    }
}
