//! The `office` scenes: a smart-space sensor high on an office wall,
//! looking at people whose legs its furniture hides: one working at a
//! desk throughout (typing, a reach forward, a lean back), one at a
//! high-sided desk who stands up and sits down again, and one standing
//! behind a counter working at it (the counter hides the hips too). The
//! floor is in view and in the camera config, so `fit.posture = "auto"`
//! meets people whose hips stand low and whose legs it never sees: the
//! case a squat behind someone nearer also makes (`track::lowered`).
//!
//! Owns the stage (where each person works and the box before them), the
//! held-out stage (mirrored, other draws), and the scene's occluders. The
//! people are `moves::Mover`s; the furniture is `occluders::Block`s in
//! stage coordinates.

use super::clips::Part;
use super::moves::{Cue, Move, Mover};
use super::occluders::{Block, Occluders};
use super::scene::Figure;
use crate::camera::Floor;
use rand::rngs::SmallRng;
use rand::SeedableRng;

/// One person of the office and the furniture in front of them: a box
/// `half_width` either side of the spot, from the floor up to `top`, from
/// `near` to `far` metres along the floor from the spot (negative: nearer
/// the camera).
#[derive(Clone, Copy, Debug)]
struct Station {
    cue: Cue,
    class: &'static str,
    half_width: f64,
    top: f64,
    near: f64,
    far: f64,
}

/// The tuning stage (the held-out stage is it mirrored). The desk worker
/// sits with the hips over the spot, knees and feet under the desk before
/// them; the one who stands up stands with the feet on the spot, the desk
/// reaching over the knees; the counter is a reception desk's 1.05 m, near the body.
const STATIONS: [Station; 3] = [
    Station {
        cue: Cue {
            mv: Move::Desk,
            spot: (-0.9, 2.8),
            yaw_deg: 10.0,
            start: 0.0,
        },
        class: "desk",
        half_width: 0.75,
        top: 0.72,
        near: -0.95,
        far: -0.3,
    },
    Station {
        cue: Cue {
            mv: Move::Sit,
            spot: (1.2, 3.9),
            yaw_deg: -20.0,
            start: 0.0,
        },
        class: "desk-up",
        half_width: 0.75,
        top: 0.72,
        near: -0.5,
        far: 0.15,
    },
    Station {
        cue: Cue {
            mv: Move::Counter,
            spot: (-0.1, 5.2),
            yaw_deg: 0.0,
            start: 0.0,
        },
        class: "counter",
        half_width: 0.9,
        top: 1.05,
        near: -0.75,
        far: -0.15,
    },
];

/// The stage of `part`: the tuning one, or it mirrored left to right.
fn stations(part: Part) -> impl Iterator<Item = Station> {
    STATIONS.into_iter().map(move |s| Station {
        cue: s.cue.on(part),
        ..s
    })
}

/// The cast of an `office` scene of `part`: bodies and timings from their
/// own random stream of `seed`.
pub(super) fn cast(part: Part, floor: &Floor, seed: u64) -> Vec<Box<dyn Figure>> {
    let salt = 0x6f66_6669_6365_5f31 ^ (u64::from(part == Part::Held) << 40);
    let mut rng = SmallRng::seed_from_u64(seed ^ salt);
    let people = stations(part).map(|s| {
        let f: Box<dyn Figure> =
            Box::new(Mover::new(s.cue, part, floor, &mut rng).classed(s.class));
        f
    });
    people.collect()
}

/// The desks and the counter of `part` on `floor`.
pub(super) fn occluders(part: Part, floor: &Floor) -> Occluders {
    let blocks = stations(part).map(|s| {
        let (a, b) = s.cue.spot;
        Block::new(
            (a - s.half_width, a + s.half_width),
            (0.0, s.top),
            (b + s.near, b + s.far),
        )
    });
    Occluders::new(*floor, blocks.collect())
}

#[cfg(test)]
mod tests {
    use super::super::scene::TruthPerson;
    use super::super::{generate, Scenario};
    use super::*;
    use crate::coco;
    use glam::DVec3;

    #[test]
    fn the_furniture_hides_legs_the_counter_hips_never_the_head() {
        for part in [Part::Tune, Part::Held] {
            let scenes: Vec<_> = (1..=4)
                .map(|s| generate(Scenario::Office(part), s, 0.0))
                .collect();
            let floor = scenes[0].camera().floor.expect("the office has a floor");
            let persons = |class: &str| -> Vec<TruthPerson> {
                let all = scenes.iter().flat_map(|s| s.truth.iter());
                let all = all.flat_map(|t| t.persons.iter());
                all.filter(|p| p.motion == class).cloned().collect()
            };
            let hips = |p: &TruthPerson| floor.height_of(DVec3::from_array(p.root));
            let share = |ps: &[TruthPerson], k: usize| {
                ps.iter().filter(|p| p.hidden.contains(&k)).count() as f64 / ps.len() as f64
            };
            let (desk, up, counter) = (persons("desk"), persons("desk-up"), persons("counter"));
            for ps in [&desk, &up, &counter] {
                let class = &ps[0].motion;
                assert_eq!(ps.len(), 4 * scenes[0].truth.len(), "{part:?} {class}");
                assert_eq!(
                    share(ps, coco::RIGHT_ANKLE),
                    1.0,
                    "{part:?} {class}: a foot seen"
                );
                let knee = share(ps, coco::LEFT_KNEE);
                assert!(knee > 0.95, "{part:?} {class}: knees hidden {knee:.3}");
                assert_eq!(
                    share(ps, coco::NOSE),
                    0.0,
                    "{part:?} {class}: a head hidden"
                );
                assert_eq!(share(ps, coco::LEFT_SHOULDER), 0.0, "{part:?} {class}");
            }
            // Seated throughout; at both heights; standing throughout.
            assert!(desk.iter().all(|p| hips(p) < 0.7), "{part:?}");
            assert!(up.iter().any(|p| hips(p) < 0.6) && up.iter().any(|p| hips(p) > 0.8));
            assert!(counter.iter().all(|p| hips(p) > 0.75), "{part:?}");
            let h = share(&counter, coco::LEFT_HIP);
            assert!(h > 0.7, "{part:?}: the counter hides hips {h:.2}");
            // The hands work above the desk and the counter, mostly seen.
            for ps in [&desk, &counter] {
                let w = share(ps, coco::LEFT_WRIST).max(share(ps, coco::RIGHT_WRIST));
                assert!(w < 0.4, "{part:?} {}: wrists hidden {w:.2}", ps[0].motion);
            }
        }
    }
}
