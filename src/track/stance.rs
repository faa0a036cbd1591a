//! Foot contact from a foot's own motion. A foot in stance stands still on
//! the floor, so its ankle keypoint stays put in the image of a fixed
//! camera, while a swinging foot (or both, in a run's or a jump's flight)
//! moves at several body heights a second. Owns the short memory of each
//! track's seen ankles and the stance test over it. While both feet are
//! seen swinging (a run's or a jump's flight) the fit has no floor term and
//! the height estimate takes no sample; otherwise both hold the lower foot
//! on the floor, as before. (Holding only a foot seen still was tried: a
//! walker's standing ankle read as moving by the detector's jitter then
//! handed the floor to the swinging foot, and walking got worse.) For a foot
//! out of view ([`out_of_view`]) the fit's floor term is robust: a person
//! whose legs are hidden may be crouching.

use crate::coco::{LEFT_ANKLE, RIGHT_ANKLE};
use crate::fit::energy::Observation;
use glam::DVec2;

/// A foot moving slower than this, in 2D torso lengths a second, may be in
/// stance: three times the frame-to-frame jitter of a detector's ankle
/// (1.2 % of the body's height per keypoint) over `BASELINE_S`; a walker's
/// swinging foot moves at about five.
pub const STANCE_SPEED: f64 = 1.7;
/// The shortest span the speed is measured over, seconds: long enough to
/// average the jitter, short against a run's 0.2 s stance.
const BASELINE_S: f64 = 0.09;
/// Ankles older than this are forgotten, seconds.
const MEMORY_S: f64 = 0.25;
/// Frames remembered: MEMORY_S at up to 128 fps.
const N: usize = 32;

/// What is known of one foot's contact this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contact {
    /// Seen and still: it may be on the floor.
    Stance,
    /// Seen and moving: it is not on the floor.
    Swing,
    /// Not seen now, or not long enough to tell.
    Unknown,
}

impl Contact {
    /// Whether the floor may hold this foot.
    pub fn may_touch(self) -> bool {
        self != Contact::Swing
    }
}

/// An ankle scored at least this is in view; below it the detector
/// guesses where a hidden ankle is. The decision boundary of a sigmoid
/// visibility score, not tuned (the benchmark's hidden keypoints score
/// 0.1-0.3, its seen ones 0.55-0.98: any value between gives the same).
pub const IN_VIEW_CONF: f64 = 0.5;

/// Which ankles (left, right) of `obs` are out of view ([`IN_VIEW_CONF`]).
pub fn out_of_view(obs: &Observation) -> [bool; 2] {
    [LEFT_ANKLE, RIGHT_ANKLE].map(|k| obs.conf[k] < IN_VIEW_CONF)
}

/// The last seen positions of a track's two ankles (ideal pixels), with
/// their stream times.
#[derive(Clone, Debug, Default)]
pub struct Feet {
    seen: [[Option<(f64, DVec2)>; N]; 2],
    next: usize,
}

impl Feet {
    pub fn reset(&mut self) {
        *self = Feet::default();
    }

    /// Each foot's contact at time `t` from observation `obs` of a person
    /// whose 2D torso is `torso_px` long, and remembers `obs`'s ankles.
    pub fn update(&mut self, t: f64, obs: &Observation, torso_px: f64) -> [Contact; 2] {
        let mut out = [Contact::Unknown; 2];
        for (foot, k) in [LEFT_ANKLE, RIGHT_ANKLE].into_iter().enumerate() {
            let now = (obs.conf[k] > 0.0).then_some(obs.uv[k]);
            if let Some(uv) = now {
                // The most recent sighting at least a baseline ago.
                let then = (self.seen[foot].iter().flatten())
                    .filter(|(s, _)| t - s >= BASELINE_S - 1e-9 && t - s <= MEMORY_S)
                    .max_by(|a, b| a.0.total_cmp(&b.0));
                if let Some(&(s, old)) = then {
                    let speed = uv.distance(old) / (t - s) / torso_px.max(1.0);
                    out[foot] = if speed < STANCE_SPEED {
                        Contact::Stance
                    } else {
                        Contact::Swing
                    };
                }
            }
            self.seen[foot][self.next] = now.map(|uv| (t, uv));
        }
        self.next = (self.next + 1) % N;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(l: Option<DVec2>, r: Option<DVec2>) -> Observation {
        let mut o = Observation::default();
        for (k, p) in [(LEFT_ANKLE, l), (RIGHT_ANKLE, r)] {
            if let Some(p) = p {
                o.uv[k] = p;
                o.conf[k] = 0.9;
            }
        }
        o
    }

    #[test]
    fn a_still_foot_stands_a_moving_one_swings_and_a_new_one_is_unknown() {
        let mut feet = Feet::default();
        let dt = 1.0 / 30.0;
        // Torso 100 px: the left foot still (1 px jitter), the right moving
        // 20 px a frame (6 torsos a second).
        let mut last = [Contact::Unknown; 2];
        for f in 0..6 {
            let jitter = if f % 2 == 0 { 1.0 } else { -1.0 };
            let l = DVec2::new(300.0 + jitter, 400.0);
            let r = DVec2::new(200.0 + 20.0 * f as f64, 390.0);
            last = feet.update(f as f64 * dt, &obs(Some(l), Some(r)), 100.0);
            if f < 3 {
                assert_eq!(last, [Contact::Unknown; 2], "frame {f}: too soon to tell");
            }
        }
        assert_eq!(last, [Contact::Stance, Contact::Swing]);
        // Unseen now: unknown, and it may touch; a swinging one may not.
        let c = feet.update(6.0 * dt, &obs(None, Some(DVec2::new(320.0, 390.0))), 100.0);
        assert_eq!(c, [Contact::Unknown, Contact::Swing]);
        assert!(c[0].may_touch() && !c[1].may_touch());
        // Both in flight: both swing.
        let mut feet = Feet::default();
        for f in 0..5 {
            let y = 400.0 - 15.0 * f as f64;
            let o = obs(Some(DVec2::new(300.0, y)), Some(DVec2::new(340.0, y)));
            last = feet.update(f as f64 * dt, &o, 100.0);
        }
        assert_eq!(last, [Contact::Swing; 2]);
        // Forgotten after MEMORY_S, and after a reset.
        let o = obs(Some(DVec2::new(300.0, 340.0)), None);
        assert_eq!(feet.update(2.0, &o, 100.0)[0], Contact::Unknown);
        feet.reset();
        assert_eq!(feet.update(2.1, &o, 100.0)[0], Contact::Unknown);
    }
}
