//! Tests of `sim::moves`: the moves stay inside the joint limits, the feet
//! stay planted where they stand, and each move does what it says.

use super::*;
use crate::body::skeleton::LIMITS;
use crate::camera::Floor;

fn floor() -> Floor {
    Floor::from_mounting(1.7, 12.0, 0.0)
}

fn mover(mv: Move, part: Part, seed: u64) -> Mover {
    let cue = Cue {
        mv,
        spot: (0.5, 4.0),
        yaw_deg: 20.0,
        start: 0.0,
    };
    Mover::new(cue, part, &floor(), &mut SmallRng::seed_from_u64(seed))
}

/// Every frame of `secs` seconds: (t, sites).
fn run(m: &mut Mover, secs: f64) -> Vec<(f64, [DVec3; K])> {
    let f = floor();
    let frames = (0..(secs * 30.0) as usize).map(|i| i as f64 / 30.0);
    frames.map(|t| (t, m.step(t, &f).unwrap())).collect()
}

const ANKLES: [usize; 2] = [coco::LEFT_ANKLE, coco::RIGHT_ANKLE];

/// The ankles' heights above the floor and their floor positions.
fn feet(s: &[DVec3; K]) -> [(f64, DVec3); 2] {
    let f = floor();
    ANKLES.map(|k| (f.height_of(s[k]), s[k] - f.up * f.height_of(s[k])))
}

#[test]
fn every_move_stays_inside_the_joint_limits() {
    for mv in [Move::Sit, Move::Kick, Move::Crouch, Move::Turn] {
        for part in [Part::Tune, Part::Held] {
            for seed in 1..=4 {
                let m = mover(mv, part, seed);
                for i in 0..900 {
                    let (q, _) = m.pose(i as f64 / 30.0);
                    for d in dof::YAW + 1..NUM_DOFS {
                        let (lo, hi) = LIMITS[d];
                        assert!(
                            q[d] >= lo - 1e-9 && q[d] <= hi + 1e-9,
                            "{mv:?} {part:?} seed {seed} frame {i}: dof {d} = {}",
                            q[d]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn a_sitter_sits_down_on_a_chair_and_stands_up_with_the_feet_planted() {
    for part in [Part::Tune, Part::Held] {
        for seed in 1..=3 {
            let mut m = mover(Move::Sit, part, seed);
            let d = m.skel.dims;
            let frames = run(&mut m, 20.0);
            let f = floor();
            let start = feet(&frames[0].1);
            let root = |s: &[DVec3; K]| f.height_of(coco::mid_hip(s));
            for (t, s) in &frames {
                for (i, (h, at)) in feet(s).into_iter().enumerate() {
                    assert!((h - d.ankle_height).abs() < 1e-9, "t {t}: ankle at {h}");
                    assert!(at.distance(start[i].1) < 1e-9, "t {t}: a foot slides");
                }
            }
            let heights: Vec<f64> = frames.iter().map(|(_, s)| root(s)).collect();
            let (low, high) = heights
                .iter()
                .fold((9.0f64, 0.0f64), |(a, b), &h| (a.min(h), b.max(h)));
            assert!(
                high > d.hip_height - 0.06,
                "stands: {high} of {}",
                d.hip_height
            );
            // On a chair's seat (0.35-0.52 m, the hip joints ~8 cm above it).
            assert!((0.42..0.62).contains(&low), "seated pelvis at {low}");
            assert!(high - low > 0.3, "{high} {low}");
            let at = |i: usize| frames[i].0;
            let seated = heights.iter().position(|&h| h < low + 0.005).unwrap();
            let (q, _) = m.pose(at(seated));
            assert!(
                (-1.65..-1.35).contains(&q[dof::L_HIP]),
                "hip {}",
                q[dof::L_HIP]
            );
            assert!(
                (1.5..1.72).contains(&q[dof::L_KNEE]),
                "knee {}",
                q[dof::L_KNEE]
            );
            // The pelvis went back from the feet, not only down.
            let back = |s: &[DVec3; K]| {
                let mid = (feet(s)[0].1 + feet(s)[1].1) / 2.0;
                let r = coco::mid_hip(s);
                (r - f.up * f.height_of(r)).distance(mid)
            };
            let top = heights.iter().position(|&h| h > high - 0.005).unwrap();
            let (b1, b0) = (back(&frames[seated].1), back(&frames[top].1));
            assert!(b1 > b0 + 0.25, "pelvis back {b0} -> {b1}");
            // The trunk leans forward while getting up or down, upright seated.
            let pitch: Vec<f64> = frames
                .iter()
                .map(|(t, _)| m.pose(*t).0[dof::PITCH])
                .collect();
            assert!(pitch.iter().cloned().fold(0.0, f64::max) > 0.3);
            assert!(pitch[seated].abs() < 0.2, "{}", pitch[seated]);
        }
    }
}

#[test]
fn a_squat_goes_deep_with_the_heels_down() {
    for part in [Part::Tune, Part::Held] {
        let mut m = mover(Move::Crouch, part, 5);
        let d = m.skel.dims;
        let frames = run(&mut m, 12.0);
        let start = feet(&frames[0].1);
        let mut deepest = 0.0f64;
        for (t, s) in &frames {
            for (i, (h, at)) in feet(s).into_iter().enumerate() {
                assert!((h - d.ankle_height).abs() < 1e-9 && at.distance(start[i].1) < 1e-9);
            }
            deepest = deepest.max(m.pose(*t).0[dof::R_KNEE]);
        }
        assert!(deepest > 2.0, "knees to {deepest}");
        let f = floor();
        let low = (frames.iter().map(|(_, s)| f.height_of(coco::mid_hip(s)))).fold(9.0, f64::min);
        assert!(low < d.hip_height - 0.4, "pelvis down to {low}");
    }
}

#[test]
fn a_kick_rises_high_on_a_planted_stance_foot() {
    for part in [Part::Tune, Part::Held] {
        let mut m = mover(Move::Kick, part, 2);
        let d = m.skel.dims;
        let frames = run(&mut m, 12.0);
        let mut last: [Option<DVec3>; 2] = [None, None];
        let (mut high, mut kicks) = (0.0f64, [false, false]);
        for (t, s) in &frames {
            let fs = feet(s);
            let low = fs[0].0.min(fs[1].0);
            assert!((low - d.ankle_height).abs() < 1e-9, "t {t}: no foot down");
            for i in 0..2 {
                let down = (fs[i].0 - d.ankle_height).abs() < 1e-9;
                if down {
                    // A foot on the floor does not slide until it lifts.
                    if let Some(p) = last[i] {
                        assert!(p.distance(fs[i].1) < 1e-9, "t {t}: foot {i} slides");
                    }
                    last[i] = Some(fs[i].1);
                } else {
                    last[i] = None;
                    high = high.max(fs[i].0);
                    kicks[i] |= fs[i].0 > 0.5;
                }
            }
        }
        assert!(high > 0.6, "kick height {high}");
        assert_eq!(kicks, [true, true], "both legs kick");
    }
}

#[test]
fn a_turn_on_the_spot_goes_round_in_steps() {
    for part in [Part::Tune, Part::Held] {
        let mut m = mover(Move::Turn, part, 3);
        let d = m.skel.dims;
        let frames = run(&mut m, 12.0);
        let f = floor();
        let yaw: Vec<f64> = frames.iter().map(|(t, _)| m.pose(*t).0[dof::YAW]).collect();
        let turned =
            (yaw.iter().cloned().fold(-99.0, f64::max)) - yaw.iter().cloned().fold(99.0, f64::min);
        assert!(turned > TAU, "turned {turned}");
        let root0 = coco::mid_hip(&frames[0].1);
        let mut lifted = 0.0f64;
        for (t, s) in &frames {
            let fs = feet(s);
            assert!(
                (fs[0].0.min(fs[1].0) - d.ankle_height).abs() < 1e-9,
                "t {t}"
            );
            lifted = lifted.max(fs[0].0.max(fs[1].0) - d.ankle_height);
            let r = coco::mid_hip(s);
            let drift = (r - root0) - f.up * f.up.dot(r - root0);
            assert!(
                drift.length() < 0.3,
                "t {t}: {} m from the spot",
                drift.length()
            );
        }
        assert!(lifted > 0.05, "steps lift the feet {lifted}");
    }
}

#[test]
fn held_out_moves_are_drawn_from_other_ranges() {
    for mv in [Move::Sit, Move::Kick, Move::Crouch, Move::Turn] {
        let tune: Vec<f64> = (1..=5)
            .map(|s| mover(mv, Part::Tune, s).style.dur)
            .collect();
        let held: Vec<f64> = (1..=5)
            .map(|s| mover(mv, Part::Held, s).style.dur)
            .collect();
        let (t_max, h_min) = (
            tune.iter().cloned().fold(0.0, f64::max),
            held.iter().cloned().fold(9.0, f64::min),
        );
        let (t_min, h_max) = (
            tune.iter().cloned().fold(9.0, f64::min),
            held.iter().cloned().fold(0.0, f64::max),
        );
        assert!(
            t_max <= h_min || h_max <= t_min,
            "{mv:?}: {tune:?} {held:?}"
        );
    }
}
