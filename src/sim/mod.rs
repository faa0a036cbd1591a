//! Benchmark simulation. This file owns the scenario catalogue: for every
//! [`Scenario`], its name, duration, camera (as `[camera]` TOML text, so a
//! scene uses exactly what `mocapd fit` will) and cast (its [`Script`]s, one
//! per person; `scripts` holds the choreography: the scripts and the gait and
//! gesture joint angles people move with). `scene` turns a scenario into
//! ground truth and noisy detections; `eval` scores poses against the truth;
//! `bvh` reads motion capture files, `mocap` turns a clip into COCO
//! keypoints of a person of a given stature, `clips` holds the bundled
//! clips (keypoint tracks, their classes, tuning and held-out parts), and
//! `performer` places one in a scene (for scenes of real motion), `cast`
//! draws a scene's performers and keeps them from walking through one
//! another; `moves` scripts what the clips lack (sitting, kicking,
//! crouching, turning on the spot) and `cabin` the car's occupants, seats
//! and occluders.

pub mod bvh;
mod cabin;
mod cast;
pub mod clips;
pub mod eval;
pub mod mocap;
mod moves;
mod occluders;
mod office;
pub mod performer;
pub mod scene;
mod scripts;

pub use clips::Part;
pub use eval::{evaluate, Report};
pub use scene::{generate, Scene, TruthFrame, TruthPerson};
pub(crate) use scripts::angles;
pub use scripts::{Act, Script};

/// Frame rate of every scenario.
pub const FPS: f64 = 30.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scenario {
    /// 20 s, 5 people (1 to 3 at once) entering, walking, gesturing, leaving.
    Walk,
    /// The `Walk` story re-staged for a wide-angle lens with strong distortion.
    Distorted,
    /// 10 s, two people walking past each other; the nearer occludes the other.
    Crossing,
    /// 10 s, `n` people (1..=6; clamped to that range) in view all the time,
    /// walking back and forth or standing and gesturing, never crossing: the
    /// fitting speed benchmark's load. Not in [`Scenario::ALL`].
    Crowd(u8),
    /// 12 s of real motion (CMU clips), the walk camera: a walker, a runner,
    /// a jumper, a basketball player at 4 to 12 m. Held out: other clips, a
    /// lower and wider camera, the stage mirrored.
    Street(Part),
    /// 12 s of real motion before a wide-angle kiosk camera at 2.5 to 4.5
    /// m: striking, dancing behind the striker, bending and lifting. Held
    /// out as `Street`'s.
    Kiosk(Part),
    /// 12 s of scripted moves the clips lack, 2.5 to 7 m away: sitting
    /// down on a chair (working at a desk) and standing up, front kicks,
    /// squats, stepping turns on the spot. Held out: other timings and
    /// amplitudes, another camera, the stage mirrored.
    Moves(Part),
    /// 12 s in a car from the rear-view mirror through a 106 degree lens:
    /// four seated occupants at 0.85 to 1.75 m (one getting in late),
    /// their legs and hips hidden by the dashboard, laps and seats. Held
    /// out: another car and lens, driven on the other side.
    Cabin(Part),
    /// 12 s before a kiosk's camera: people who come up to it until their
    /// knees and feet leave the image (one walking up from 6 m, one stepping
    /// in from the side never showing their feet), and a passer-by behind
    /// them. Held out: another camera and the story mirrored, re-timed.
    Approach(Part),
    /// 12 s of an office from a sensor high on the wall, the floor in view:
    /// two people at desks (one seated throughout, one standing up and
    /// sitting down again) and one standing behind a counter, at 2.8 to
    /// 5.2 m, their legs (the counter's: hips too) hidden by the furniture.
    /// Held out: another camera, other draws, the stage mirrored.
    Office(Part),
}

impl Scenario {
    /// The accuracy benchmark's scenarios.
    pub const ALL: [Scenario; 3] = [Scenario::Walk, Scenario::Distorted, Scenario::Crossing];
    /// The scenes of real motion, tuning part first.
    pub const REAL: [Scenario; 4] = [
        Scenario::Street(Part::Tune),
        Scenario::Kiosk(Part::Tune),
        Scenario::Street(Part::Held),
        Scenario::Kiosk(Part::Held),
    ];
    /// The scripted moves, the cabin, the approach and the office, tuning
    /// part first.
    pub const MOVES: [Scenario; 8] = [
        Scenario::Moves(Part::Tune),
        Scenario::Cabin(Part::Tune),
        Scenario::Approach(Part::Tune),
        Scenario::Office(Part::Tune),
        Scenario::Moves(Part::Held),
        Scenario::Cabin(Part::Held),
        Scenario::Approach(Part::Held),
        Scenario::Office(Part::Held),
    ];
    /// Every scenario `mocapd sim` knows: the accuracy bench's, the
    /// crowds, the real ones and [`Scenario::MOVES`].
    pub fn every() -> impl Iterator<Item = Scenario> + Clone {
        (Scenario::ALL.into_iter())
            .chain(Scenario::CROWDS)
            .chain(Scenario::REAL)
            .chain(Scenario::MOVES)
    }

    /// Length of a cabin scene, s.
    const CABIN_S: f64 = 12.0;

    /// The largest crowd.
    pub const MAX_CROWD: u8 = 6;
    /// `Crowd(1)` to `Crowd(MAX_CROWD)`.
    pub const CROWDS: [Scenario; 6] = [
        Scenario::Crowd(1),
        Scenario::Crowd(2),
        Scenario::Crowd(3),
        Scenario::Crowd(4),
        Scenario::Crowd(5),
        Scenario::Crowd(6),
    ];

    pub fn name(self) -> &'static str {
        const CROWD_NAMES: [&str; 6] = ["crowd1", "crowd2", "crowd3", "crowd4", "crowd5", "crowd6"];
        match self {
            Scenario::Walk => "walk",
            Scenario::Distorted => "distorted",
            Scenario::Crossing => "crossing",
            Scenario::Crowd(n) => CROWD_NAMES[crowd_size(n) - 1],
            Scenario::Street(Part::Tune) => "street",
            Scenario::Street(Part::Held) => "street-held",
            Scenario::Kiosk(Part::Tune) => "kiosk",
            Scenario::Kiosk(Part::Held) => "kiosk-held",
            Scenario::Moves(Part::Tune) => "moves",
            Scenario::Moves(Part::Held) => "moves-held",
            Scenario::Cabin(Part::Tune) => "cabin",
            Scenario::Cabin(Part::Held) => "cabin-held",
            Scenario::Approach(Part::Tune) => "approach",
            Scenario::Approach(Part::Held) => "approach-held",
            Scenario::Office(Part::Tune) => "office",
            Scenario::Office(Part::Held) => "office-held",
        }
    }

    /// The benchmark part of a scene of real motion, the moves or the cabin.
    pub fn part(self) -> Option<Part> {
        match self {
            Scenario::Street(p)
            | Scenario::Kiosk(p)
            | Scenario::Moves(p)
            | Scenario::Cabin(p)
            | Scenario::Approach(p)
            | Scenario::Office(p) => Some(p),
            _ => None,
        }
    }

    /// Whether only the upper body is ever seen (the cabin's occupants).
    pub fn seated(self) -> bool {
        matches!(self, Scenario::Cabin(_))
    }

    /// The floor people are placed on when the camera config has none
    /// (a car's: its config, like a real in-car one, has no floor plane).
    pub(super) fn stage_floor(self) -> Option<crate::camera::Floor> {
        match self {
            Scenario::Cabin(p) => Some(cabin::mounting(p)),
            _ => None,
        }
    }

    /// What hides keypoints besides nearer people (the cabin's seats, the
    /// office's desks) on the scene's `floor`.
    pub(super) fn occluders(self, floor: &crate::camera::Floor) -> Option<occluders::Occluders> {
        match self {
            Scenario::Cabin(p) => Some(cabin::occluders(p, floor)),
            Scenario::Office(p) => Some(office::occluders(p, floor)),
            _ => None,
        }
    }

    /// The scripted figures of the moves and cabin scenes, from their own
    /// random streams of `seed` (the other scenes' draws do not move).
    pub(super) fn figures(
        self,
        floor: &crate::camera::Floor,
        seed: u64,
    ) -> Vec<Box<dyn scene::Figure>> {
        match self {
            Scenario::Moves(p) => moves::cast(p, floor, seed),
            Scenario::Cabin(p) => cabin::cast(p, seed),
            Scenario::Office(p) => office::cast(p, floor, seed),
            _ => Vec::new(),
        }
    }

    /// Length of the scenario in seconds.
    pub fn duration(self) -> f64 {
        match self {
            Scenario::Walk | Scenario::Distorted => 20.0,
            Scenario::Crossing | Scenario::Crowd(_) => 10.0,
            Scenario::Street(_)
            | Scenario::Kiosk(_)
            | Scenario::Moves(_)
            | Scenario::Approach(_)
            | Scenario::Office(_) => 12.0,
            Scenario::Cabin(_) => Scenario::CABIN_S,
        }
    }

    pub fn scripts(self) -> &'static [Script] {
        match self {
            Scenario::Walk => &scripts::WALK,
            Scenario::Distorted => &scripts::DISTORTED,
            Scenario::Crossing => &scripts::CROSSING,
            Scenario::Crowd(n) => &scripts::CROWD[..crowd_size(n)],
            Scenario::Approach(Part::Tune) => &scripts::APPROACH,
            Scenario::Approach(Part::Held) => &scripts::APPROACH_HELD,
            _ => &[],
        }
    }

    /// The performers of real motion; a held-out scene's stage is the
    /// tuning one mirrored left to right.
    pub fn acts(self) -> Vec<Act> {
        let (acts, part): (&[Act], _) = match self {
            Scenario::Street(p) => (&scripts::STREET, p),
            Scenario::Kiosk(p) => (&scripts::KIOSK, p),
            _ => return Vec::new(),
        };
        let mirror = |a: &Act| match part {
            Part::Tune => *a,
            Part::Held => Act {
                spot: (-a.spot.0, a.spot.1),
                yaw_deg: -a.yaw_deg,
                ..*a
            },
        };
        acts.iter().map(mirror).collect()
    }

    /// A complete `[camera]` table: 640x480 mounted 1.6 m high looking 10 deg
    /// down. `Distorted` is a ~110 deg wide-angle lens with OpenCV radial and
    /// tangential distortion (k3 = 0 keeps the radial map monotonic across the
    /// whole image; a negative k3 would fold back before the raw corners).
    /// `Street` uses the walk camera, `Kiosk` a 93 degree lens 1.8 m high
    /// pitched 15 degrees; their held-out cameras differ: the street's
    /// lower, less pitched (5 degrees) and wider (f = 500), the kiosk's
    /// with stronger and decentred distortion, lower and less pitched.
    /// `Moves`: 1.7 m high pitched 12 degrees, f = 560; held out 1.35 m,
    /// 6 degrees, f = 480 with mild barrel distortion. `Cabin`: the mirror's
    /// 106 degree lens (f = 350, strong barrel distortion) and no floor;
    /// held out a 110 degree one, stronger and decentred. `Approach`: 1.75
    /// m high pitched 15 degrees, f = 380; held out 1.5 m, 8 degrees, f =
    /// 340 with mild barrel distortion. `Office`: 2.4 m high pitched 22
    /// degrees, f = 400; held out 2.1 m, 15 degrees, f = 360 with mild
    /// barrel distortion.
    pub fn camera_toml(self) -> String {
        let opencv = |f: f64, k: &str| {
            format!(
                "fx = {f:.1}\nfy = {f:.1}\ndistortion = {{ model = \"opencv\", coeffs = [{k}] }}\n"
            )
        };
        let (lens, mount) = match self {
            Scenario::Walk
            | Scenario::Crossing
            | Scenario::Crowd(_)
            | Scenario::Street(Part::Tune) => ("fx = 600.0\nfy = 600.0\n".to_string(), (1.6, 10.0)),
            Scenario::Distorted => (
                opencv(270.0, "-0.28, 0.08, 0.0005, -0.0003, 0.0"),
                (1.6, 10.0),
            ),
            Scenario::Street(Part::Held) => ("fx = 500.0\nfy = 500.0\n".to_string(), (1.3, 5.0)),
            Scenario::Kiosk(Part::Tune) => {
                (opencv(300.0, "-0.25, 0.06, 0.0, 0.0, 0.0"), (1.8, 15.0))
            }
            Scenario::Kiosk(Part::Held) => (
                opencv(330.0, "-0.32, 0.1, 0.0008, -0.0005, 0.0"),
                (1.6, 10.0),
            ),
            Scenario::Moves(Part::Tune) => ("fx = 560.0\nfy = 560.0\n".to_string(), (1.7, 12.0)),
            Scenario::Approach(Part::Tune) => {
                ("fx = 380.0\nfy = 380.0\n".to_string(), (1.75, 15.0))
            }
            Scenario::Approach(Part::Held) => {
                (opencv(340.0, "-0.1, 0.015, 0.0, 0.0, 0.0"), (1.5, 8.0))
            }
            Scenario::Moves(Part::Held) => {
                (opencv(480.0, "-0.08, 0.01, 0.0, 0.0, 0.0"), (1.35, 6.0))
            }
            Scenario::Office(Part::Tune) => ("fx = 400.0\nfy = 400.0\n".to_string(), (2.4, 22.0)),
            Scenario::Office(Part::Held) => {
                (opencv(360.0, "-0.12, 0.02, 0.0, 0.0, 0.0"), (2.1, 15.0))
            }
            Scenario::Cabin(p) => {
                let (lens, centre) = match p {
                    Part::Tune => (opencv(350.0, "-0.3, 0.07, 0.0, 0.0, 0.0"), (320.0, 240.0)),
                    Part::Held => (
                        opencv(335.0, "-0.34, 0.085, 0.0007, -0.0005, 0.0"),
                        (327.0, 236.0),
                    ),
                };
                return format!(
                    "[camera]\nwidth = 640\nheight = 480\n{lens}cx = {:?}\ncy = {:?}\n",
                    centre.0, centre.1
                );
            }
        };
        format!(
            "[camera]\nwidth = 640\nheight = 480\n{lens}cx = 320.0\ncy = 240.0\n\
             height_m = {:?}\npitch_deg = {:?}\n",
            mount.0, mount.1
        )
    }
}

/// The `[tracking]` and `[fit]` tables of `configs/in-car-can.toml` (what
/// the README tells a cabin user to set), as TOML: the accuracy bench's and
/// the tests' in-car runs take them from the shipped file itself.
pub fn in_car_keys() -> String {
    let file: toml::Table = include_str!("../../configs/in-car-can.toml")
        .parse()
        .expect("configs/in-car-can.toml is TOML");
    let engine = file
        .into_iter()
        .filter(|(table, _)| table == "tracking" || table == "fit")
        .collect::<toml::Table>();
    toml::to_string(&engine).expect("TOML tables")
}

/// A crowd's head count, clamped to 1..=MAX_CROWD.
fn crowd_size(n: u8) -> usize {
    n.clamp(1, Scenario::MAX_CROWD) as usize
}

impl std::fmt::Display for Scenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Scenario {
    type Err = String;
    fn from_str(s: &str) -> Result<Scenario, String> {
        Scenario::every()
            .find(|c| c.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| {
                let names: Vec<_> = Scenario::every().map(|c| c.name()).collect();
                format!(
                    "unknown scenario \"{s}\" (use one of: {})",
                    names.join(", ")
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coco;
    use crate::formats::DetPerson;
    use glam::{DVec2, DVec3};

    #[test]
    fn names_round_trip_and_cameras_parse() {
        for s in Scenario::every() {
            assert_eq!(s.name().parse::<Scenario>(), Ok(s));
            let cfg = crate::config::Config::from_toml(&s.camera_toml(), s.name()).unwrap();
            assert_eq!((cfg.camera.width, cfg.camera.height), (640, 480));
            for p in s.scripts() {
                assert!(p.keys.windows(2).all(|w| w[1].0 > w[0].0), "{s}");
                assert!(p.keys[p.keys.len() - 1].0 <= s.duration());
            }
        }
        assert!("nope".parse::<Scenario>().unwrap_err().contains("walk"));
        assert_eq!("Crowd4".parse::<Scenario>(), Ok(Scenario::Crowd(4)));
        assert!("crowd7".parse::<Scenario>().is_err());
        assert_eq!(Scenario::Crowd(9).name(), "crowd6");
        assert!(!Scenario::ALL
            .iter()
            .any(|s| matches!(s, Scenario::Crowd(_))));
    }

    /// Per frame, the in-view truth persons as (gt_id, raw u of the root).
    fn in_view_u(scene: &Scene) -> Vec<Vec<(u32, f64)>> {
        let cam = scene.camera();
        let u = |p: &TruthPerson| cam.project_raw(DVec3::from_array(p.root)).x;
        let frames = scene.truth.iter().map(|t| {
            let live = t.persons.iter().filter(|p| p.in_view);
            live.map(|p| (p.gt_id, u(p))).collect()
        });
        frames.collect()
    }

    #[test]
    fn people_come_and_go_without_crossing() {
        for sc in Scenario::ALL {
            let scene = generate(sc, 3, 1.0);
            let frames = in_view_u(&scene);
            let counts: Vec<usize> = frames.iter().map(Vec::len).collect();
            let heights = scene
                .truth
                .iter()
                .flat_map(|t| t.persons.iter().map(|p| p.height_m));
            assert!(
                heights.into_iter().all(|h| (1.45..2.05).contains(&h)),
                "{sc}"
            );
            // Left/right order of each pair while both are in view.
            let mut order = std::collections::HashMap::new();
            let mut swaps = 0;
            for f in &frames {
                for &(a, ua) in f {
                    for &(b, ub) in f.iter().filter(|(b, _)| *b > a) {
                        let prev = order.insert((a, b), ua < ub);
                        swaps += usize::from(prev.is_some_and(|o| o != (ua < ub)));
                    }
                }
            }
            let max = *counts.iter().max().unwrap();
            if sc == Scenario::Crossing {
                assert_eq!((swaps, max), (1, 2));
                assert_eq!((counts[0], counts[150], counts[299]), (0, 2, 0));
                continue;
            }
            assert_eq!(swaps, 0, "{sc}: people cross in the image");
            assert!(
                max == 3 && counts.iter().all(|&c| c >= 1),
                "{sc}: {counts:?}"
            );
            // Everyone is in view at some point; people both enter and leave.
            for id in 1..=5 {
                let seen: Vec<bool> = (frames.iter())
                    .map(|f| f.iter().any(|(g, _)| *g == id))
                    .collect();
                assert!(seen.iter().any(|&s| s), "{sc}: person {id} never in view");
            }
            let changes = counts.windows(2).filter(|w| w[0] != w[1]).count();
            assert!(changes >= 4, "{sc}: {changes} count changes");
        }
    }

    #[test]
    fn a_crowd_of_n_is_n_people_in_view_apart() {
        for sc in Scenario::CROWDS {
            let Scenario::Crowd(n) = sc else {
                unreachable!()
            };
            let scene = generate(sc, 1, 1.0);
            let frames = in_view_u(&scene);
            assert_eq!(frames.len(), 300, "{sc}");
            let exact = frames.iter().filter(|f| f.len() == n as usize).count();
            assert!(exact * 100 >= frames.len() * 98, "{sc}: {exact} of 300");
            // Left to right in the image in lane order, in every frame.
            for f in &frames {
                let mut by_u = f.clone();
                by_u.sort_by(|x, y| x.1.total_cmp(&y.1));
                let u: Vec<f64> = by_u.iter().map(|p| p.1).collect();
                assert!(u.windows(2).all(|w| w[1] - w[0] > 50.0), "{sc}: {u:?}");
                let ids: Vec<u32> = by_u.iter().map(|p| p.0).collect();
                let lane = |id: u32| [2, 3, 1, 4, 0, 5][id as usize - 1];
                assert!(ids.windows(2).all(|w| lane(w[0]) < lane(w[1])), "{sc}");
            }
            let depths = scene.truth.iter().flat_map(|t| t.persons.iter());
            assert!(depths.map(|p| p.root[2]).all(|z| (3.0..9.2).contains(&z)));
        }
    }

    #[test]
    fn real_motion_scenes_keep_their_performers_on_stage() {
        use std::collections::BTreeSet;
        for sc in Scenario::REAL {
            let scene = generate(sc, 2, 1.0);
            let want: BTreeSet<&str> = match sc {
                Scenario::Street(_) => ["walk", "run", "jump", "basketball"].into(),
                _ => ["strike", "dance", "bend"].into(),
            };
            let persons = || scene.truth.iter().flat_map(|t| t.persons.iter());
            let got: BTreeSet<&str> = persons().map(|p| p.motion.as_str()).collect();
            assert_eq!(got, want, "{sc}");
            let cam = scene.camera();
            let floor = cam.floor.unwrap();
            for id in 1..=want.len() as u32 {
                let me: Vec<&TruthPerson> = persons().filter(|p| p.gt_id == id).collect();
                let seen = me.iter().filter(|p| p.in_view).count();
                assert!(
                    seen * 2 > me.len(),
                    "{sc}: person {id} in view {seen} of {}",
                    me.len()
                );
                // On the floor: the lower ankle near ankle height but in
                // flight (a jumper's quarter of the time) or on tiptoe.
                let low = |p: &&TruthPerson| {
                    let h = |k: usize| floor.height_of(DVec3::from_array(p.keypoints3d[k]));
                    h(15).min(h(16))
                };
                let grounded = me.iter().filter(|p| (low(p) - 0.08).abs() < 0.08).count();
                assert!(grounded * 10 > me.len() * 6, "{sc}: person {id} afloat");
                assert!(me.iter().all(|p| low(p) > 0.05), "{sc}: person {id} sinks");
                let depth = me.iter().map(|p| p.root[2]);
                assert!(depth.clone().all(|z| z > 1.5 && z < 13.0), "{sc}");
            }
        }
        // The held-out scene is another: other clips, camera and stage.
        let (a, b) = (
            generate(Scenario::Street(Part::Tune), 2, 1.0),
            generate(Scenario::Street(Part::Held), 2, 1.0),
        );
        assert_ne!(a.camera_toml, b.camera_toml);
        let x = |s: &Scene| s.truth[0].persons[0].root[0];
        assert!(x(&a) < 0.0 && x(&b) > 0.0, "mirrored: {} {}", x(&a), x(&b));
        let again = generate(Scenario::Street(Part::Tune), 2, 1.0);
        assert_eq!(again.detections, a.detections);
    }

    #[test]
    fn moves_and_cabin_scenes_carry_their_classes_and_hold_out_their_draws() {
        use std::collections::BTreeSet;
        for sc in Scenario::MOVES {
            let scene = generate(sc, 2, 1.0);
            let persons = || scene.truth.iter().flat_map(|t| t.persons.iter());
            let got: BTreeSet<&str> = persons().map(|p| p.motion.as_str()).collect();
            let want: BTreeSet<&str> = match sc {
                Scenario::Moves(_) => ["sit", "kick", "crouch", "turn"].into(),
                Scenario::Approach(_) => ["approach", "scripted"].into(),
                Scenario::Office(_) => ["desk", "desk-up", "counter"].into(),
                _ => ["driver", "passenger"].into(),
            };
            assert_eq!(got, want, "{sc}");
            assert_eq!(sc.seated(), matches!(sc, Scenario::Cabin(_)));
            let depth = |p: &TruthPerson| DVec3::from_array(p.root).length();
            let (near, far) = match sc {
                Scenario::Moves(_) => (2.5, 7.5),
                Scenario::Approach(_) => (1.0, 8.0),
                Scenario::Office(_) => (2.5, 6.0),
                _ => (0.85, 1.8),
            };
            assert!(persons().all(|p| (near..far).contains(&depth(p))), "{sc}");
            // Those who walk up to the camera also leave its view.
            let share = if matches!(sc, Scenario::Approach(_)) {
                8
            } else {
                9
            };
            let in_view = persons().filter(|p| p.in_view).count();
            assert!(in_view * 10 > persons().count() * share, "{sc}: {in_view}");
            assert_eq!(generate(sc, 2, 1.0).detections, scene.detections);
        }
        // Held out: another camera, other draws, the stage mirrored.
        for (tune, held) in [
            (Scenario::Moves(Part::Tune), Scenario::Moves(Part::Held)),
            (Scenario::Cabin(Part::Tune), Scenario::Cabin(Part::Held)),
            (Scenario::Office(Part::Tune), Scenario::Office(Part::Held)),
        ] {
            let (a, b) = (generate(tune, 2, 0.0), generate(held, 2, 0.0));
            assert_ne!(a.camera_toml, b.camera_toml);
            let x = |s: &Scene| s.truth[0].persons[0].root[0];
            assert!(x(&a) * x(&b) < 0.0, "{tune}: mirrored {} {}", x(&a), x(&b));
            let h = |s: &Scene| s.truth[0].persons[0].height_m;
            assert_ne!(h(&a), h(&b), "{tune}: other draws");
        }
    }

    #[test]
    fn the_approach_shows_people_whose_legs_the_image_cuts_off() {
        for (sc, side) in [
            (Scenario::Approach(Part::Tune), 2),
            (Scenario::Approach(Part::Held), 1),
        ] {
            let scene = generate(sc, 1, 0.0);
            let cam = scene.camera();
            // In the image as the simulated detector sees it.
            let seen = |p: &TruthPerson, k: usize| {
                scene::visible(&cam, DVec3::from_array(p.keypoints3d[k])).is_some()
            };
            let foot = |p: &TruthPerson| seen(p, coco::LEFT_ANKLE) || seen(p, coco::RIGHT_ANKLE);
            let cut = |p: &TruthPerson| {
                let upper = [
                    coco::LEFT_EYE,
                    coco::RIGHT_EYE,
                    coco::LEFT_HIP,
                    coco::RIGHT_HIP,
                ];
                p.in_view && upper.iter().all(|&k| seen(p, k)) && !foot(p)
            };
            // Both people at the camera stand for seconds with their eyes and
            // hips in view and their feet out of it.
            for id in [1, 2] {
                let frames = (scene.truth.iter())
                    .filter(|t| t.persons.iter().any(|p| p.gt_id == id && cut(p)))
                    .count();
                assert!(frames as f64 > 4.0 * FPS, "{sc} person {id}: {frames}");
            }
            // The one stepping in from the side shows no foot for 3 s.
            let side_on: Vec<&TruthPerson> = (scene.truth.iter())
                .flat_map(|t| t.persons.iter().filter(|p| p.gt_id == side && p.in_view))
                .take(90)
                .collect();
            assert_eq!(side_on.len(), 90, "{sc}");
            let shown = side_on.iter().filter(|p| foot(p)).count();
            assert_eq!(shown, 0, "{sc}: a foot in view");
        }
    }

    #[test]
    fn detections_pass_the_reader() {
        use crate::formats::{DetectionReader, ImageSize};
        for sc in Scenario::ALL {
            for noise in [1.0, 2.5] {
                let scene = generate(sc, 9, noise);
                let text: Vec<String> = (scene.detections.iter())
                    .map(|f| serde_json::to_string(f).unwrap())
                    .collect();
                let text = text.join("\n");
                let size = Some(ImageSize {
                    width: 640,
                    height: 480,
                });
                let mut reader = DetectionReader::new(text.as_bytes(), sc.name(), size);
                let mut n = 0;
                while let Some(f) = reader.next_frame().unwrap() {
                    assert_eq!(f.persons.len(), scene.detections[n].persons.len());
                    n += 1;
                }
                assert_eq!(n, scene.detections.len());
            }
        }
    }

    #[test]
    fn the_nearer_person_occludes_the_farther() {
        let scene = generate(Scenario::Crossing, 4, 0.0);
        let cam = scene.camera();
        // Frame 150 (t = 5 s): both in the image centre; person 2 is behind.
        let confident = |frame: usize, id: u32| {
            let t = scene.truth[frame]
                .persons
                .iter()
                .find(|p| p.gt_id == id)
                .unwrap();
            let raw = t
                .keypoints3d
                .iter()
                .map(|k| cam.project_raw(DVec3::from_array(*k)));
            let raw: Vec<_> = raw.collect();
            let det = scene.detections[frame].persons.iter().find(|d| {
                d.keypoints
                    .iter()
                    .zip(&raw)
                    .any(|(k, r)| k[2] > 0.0 && k[0] == r.x && k[1] == r.y)
            });
            det.map_or(0, |d| d.keypoints.iter().filter(|k| k[2] >= 0.55).count())
        };
        assert_eq!((confident(100, 2), confident(150, 1)), (17, 17));
        assert!(confident(150, 2) <= 6, "{}", confident(150, 2));
    }

    #[test]
    fn a_face_turned_away_is_guessed_not_seen() {
        let scene = generate(Scenario::Street(Part::Tune), 1, 0.0);
        let cam = scene.camera();
        let (mut away, mut toward, mut toward_seen) = (0, 0, 0);
        for (d, t) in scene.detections.iter().zip(&scene.truth) {
            for p in t.persons.iter().filter(|p| p.in_view) {
                let sites: [DVec3; coco::NUM_KEYPOINTS] =
                    std::array::from_fn(|k| DVec3::from_array(p.keypoints3d[k]));
                let s = scene::away_cosine(&sites);
                // Its detection: an ear where it projects (exact at noise 0).
                let ear = cam.project_raw(sites[coco::LEFT_EAR]);
                let Some(det) = d.persons.iter().find(|det| {
                    let k = det.keypoints[coco::LEFT_EAR];
                    k[2] > 0.0 && k[0] == ear.x && k[1] == ear.y
                }) else {
                    continue;
                };
                let face = [coco::NOSE, coco::LEFT_EYE, coco::RIGHT_EYE];
                if s > 0.35 {
                    away += 1;
                    for k in face {
                        assert!(det.keypoints[k][2] <= 0.3, "frame {} {k}", t.frame);
                    }
                } else if s < -0.3 {
                    toward += 1;
                    toward_seen += usize::from(det.keypoints[coco::NOSE][2] >= 0.55);
                }
            }
        }
        assert!(away > 100 && toward > 100, "{away} {toward}");
        assert!(
            toward_seen as f64 > 0.8 * toward as f64,
            "{toward_seen}/{toward}"
        );
    }

    #[test]
    fn deterministic_and_truth_independent_of_noise() {
        let a = generate(Scenario::Walk, 11, 1.0);
        let b = generate(Scenario::Walk, 11, 1.0);
        let c = generate(Scenario::Walk, 12, 1.0);
        let json = |s: &Scene| serde_json::to_string(&s.truth).unwrap();
        assert_eq!(a.detections, b.detections);
        assert_eq!(json(&a), json(&b));
        assert_ne!(a.detections, c.detections);
        assert_eq!(json(&a), json(&generate(Scenario::Walk, 11, 2.0)));
        assert_eq!((a.truth.len(), a.fps), (600, 30.0));
        for (i, (d, t)) in a.detections.iter().zip(&a.truth).enumerate() {
            assert!(d.frame == i as u64 && t.frame == i as u64 && d.t == t.t);
            assert_eq!((d.image.width, d.image.height), (640, 480));
        }
    }

    #[test]
    fn zero_noise_detections_are_exact_projections() {
        for sc in Scenario::ALL {
            let s = generate(sc, 5, 0.0);
            let cam = s.camera();
            for (d, t) in s.detections.iter().zip(&s.truth) {
                for p in t.persons.iter().filter(|p| p.in_view) {
                    let raw: Vec<DVec2> = p
                        .keypoints3d
                        .iter()
                        .map(|k| cam.project_raw(DVec3::from_array(*k)))
                        .collect();
                    let exact = |det: &DetPerson| {
                        let shown: Vec<_> = det
                            .keypoints
                            .iter()
                            .zip(&raw)
                            .filter(|(k, _)| k[2] > 0.0)
                            .collect();
                        shown.len() >= 4 && shown.iter().all(|(k, r)| k[0] == r.x && k[1] == r.y)
                    };
                    assert!(
                        d.persons.iter().any(exact),
                        "{sc} frame {} person {}",
                        t.frame,
                        p.gt_id
                    );
                }
                let live = t.persons.iter().filter(|p| p.in_view).count();
                assert!(
                    d.persons.len() >= live,
                    "no ghosts or drops can hide a person"
                );
            }
        }
    }

    #[test]
    fn truth_replayed_as_poses_scores_perfectly() {
        use crate::formats::{PoseFrame, PosePerson};
        let scene = generate(Scenario::Distorted, 2, 1.0);
        let frame = |t: &TruthFrame| {
            let live = t.persons.iter().filter(|p| p.in_view);
            let persons: Vec<PosePerson> = live.map(|p| p.as_pose(p.gt_id + 10)).collect();
            PoseFrame {
                frame: t.frame,
                t: t.t,
                count: persons.len(),
                persons,
            }
        };
        let poses: Vec<PoseFrame> = scene.truth.iter().map(frame).collect();
        let r = evaluate(&scene.camera(), &scene.truth, &poses);
        assert!(
            r.recall == 1.0 && r.precision == 1.0 && r.count_accuracy == 1.0,
            "{r}"
        );
        assert!(
            r.mpjpe_mm < 1e-9 && r.accel_err < 1e-6 && r.id_switches == 0,
            "{r}"
        );
    }
}
