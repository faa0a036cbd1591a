//! The tracker's tests (those of occlusion and re-identification are in
//! `occlusion_tests.rs`) and the helpers both share: the radial speed cap,
//! the depth's share of the acceleration weight, a birth's raised arm, the
//! learned prior's keypoint gate, a squatter's hidden feet, seated
//! occupants' unseen legs, a sitter's seen ones, someone whose feet the
//! image cuts off measured from hips and eyes, a track facing about and one
//! in the depth mirror of its person, a person moving aside from their
//! facing, a person first seen sitting down measured standing, and a
//! squat's knees kept bent.

use super::*;
use crate::sim::{generate, Part, Scenario};

#[test]
fn only_the_roots_speed_along_the_line_of_sight_is_capped() {
    let mut q = [0.0; NUM_DOFS];
    q[dof::TX..=dof::TZ].copy_from_slice(&[0.0, 0.0, 4.0]);
    let mut vel = [0.0; NUM_DOFS];
    vel[dof::TX..=dof::TZ].copy_from_slice(&[2.0, 0.5, -9.0]);
    vel[dof::L_KNEE] = 7.0;
    cap_radial_speed(&mut vel, &q);
    assert_eq!(&vel[dof::TX..=dof::TZ], &[2.0, 0.5, -MAX_RADIAL_SPEED]);
    assert_eq!(vel[dof::L_KNEE], 7.0, "angles untouched");
    // Off-axis: the component along the ray is capped, the rest kept.
    q[dof::TX..=dof::TZ].copy_from_slice(&[3.0, 0.0, 4.0]);
    vel[dof::TX..=dof::TZ].copy_from_slice(&[6.0, 1.0, 8.0]);
    cap_radial_speed(&mut vel, &q);
    let v = root(&vel);
    let ray = DVec3::new(0.6, 0.0, 0.8);
    assert!((v.dot(ray) - MAX_RADIAL_SPEED).abs() < 1e-12, "{v}");
    assert!((v - ray * v.dot(ray) - DVec3::new(0.0, 1.0, 0.0)).length() < 1e-12);
    // A walker's speed is left alone.
    vel[dof::TX..=dof::TZ].copy_from_slice(&[1.2, 0.0, 1.0]);
    cap_radial_speed(&mut vel, &q);
    assert_eq!(&vel[dof::TX..=dof::TZ], &[1.2, 0.0, 1.0]);
}

/// A person 8 m away seen whole, the frame's prediction 0.4 m too far
/// along the optical axis: one frame's fit at the tracker's default
/// weights but `fit.accel_depth = 1` moves the root 7 % of the way back
/// (depth is seen only through the image's size, and the acceleration
/// prior then holds it as firmly as the lateral position); at 0.12, 37 %.
#[test]
fn accel_depth_lets_the_image_pull_a_wrong_depth_back() {
    let skel = Skeleton::new(BodyDims::from_stature(1.8));
    let cam = Camera::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0);
    let mut truth = [0.0; NUM_DOFS];
    truth[dof::TZ] = 8.0;
    let obs = Observation::perfect(&skel, &cam, &truth, 0.9);
    let mut q_pred = truth;
    q_pred[dof::TZ] += 0.4;
    // The torso's 2D length at 8 m, which sizes the kernel.
    let torso_px = 600.0 * skel.dims.torso / 8.0;
    let back = |accel_depth: f64| {
        let f = FitConfig {
            accel_depth,
            ..FitConfig::default()
        };
        let prob = Problem {
            skel: &skel,
            cam: &cam,
            obs: &obs,
            q_pred: &q_pred,
            use_accel: true,
            w: Weights {
                w_prior: 0.0,
                ..weights(&f, torso_px, REF_DT, Posture::Standing)
            },
            floor: None,
        };
        let mut q = q_pred;
        fit_by(&prob, &f, &mut q);
        (q_pred[dof::TZ] - q[dof::TZ]) / 0.4
    };
    let (firm, loose) = (back(1.0), back(0.12));
    assert!(
        firm < 0.1 && loose > 0.3,
        "moved {firm:.2} and {loose:.2} of the way back"
    );
}

/// The waver at the wide-angle edge of the distorted scene (seed 1)
/// holds his left arm out sideways; the depth-mirrored arm, pointing at
/// the camera, projects almost the same. The track born from his first
/// detection must have the arm where it is (the annealed birth fit alone
/// left it mirrored, elbow 0.5 m off, for the whole track).
#[test]
fn birth_keeps_a_raised_arm_out_of_its_depth_mirror() {
    let scene = generate(Scenario::Distorted, 1, 1.0);
    let cfg = Config::from_toml(&scene.camera_toml, "scene").unwrap();
    let mut tracker = Tracker::new(&cfg);
    tracker.step(scene.detections[0].t, &scene.detections[0].persons);
    let truth = scene.truth[0]
        .persons
        .iter()
        .find(|p| p.gt_id == 1)
        .unwrap();
    let root = DVec3::from_array(truth.root);
    let track = tracker
        .tracks
        .iter()
        .filter(|t| t.active)
        .min_by(|a, b| {
            let d = |t: &Track| coco::mid_hip(&t.sites).distance(root);
            d(a).total_cmp(&d(b))
        })
        .expect("a track was started");
    let (sho, elb) = (coco::LEFT_SHOULDER, coco::LEFT_ELBOW);
    let upper_arm = |s: &[DVec3]| s[elb] - s[sho];
    let truth_sites: Vec<DVec3> = truth
        .keypoints3d
        .iter()
        .map(|p| DVec3::from_array(*p))
        .collect();
    let err = upper_arm(&track.sites).distance(upper_arm(&truth_sites));
    assert!(err < 0.12, "upper arm off by {err:.3} m");
}

/// The learned prior weighs the fits of people whose legs show, seen from
/// PRIOR_MIN_KEYPOINTS or more, and leaves the others exactly as without
/// it: without knees and ankles (13 keypoints, as behind someone nearer
/// or a seat) or from 11 keypoints, it moves nothing; seen whole, or with
/// the face turned away (no nose, eyes or ears: 12), it does.
#[test]
fn the_learned_prior_weighs_only_people_whose_legs_show() {
    let scene = generate(Scenario::Walk, 1, 1.0);
    let face = [
        coco::NOSE,
        coco::LEFT_EYE,
        coco::RIGHT_EYE,
        coco::LEFT_EAR,
        coco::RIGHT_EAR,
    ];
    let sites = |w_prior: f64, cut: &[usize]| {
        let text = format!("{}\n[fit]\nw_prior = {w_prior:?}\n", scene.camera_toml);
        let cfg = Config::from_toml(&text, "scene").unwrap();
        let mut tracker = Tracker::new(&cfg);
        for frame in &scene.detections[..60] {
            let mut persons = frame.persons.clone();
            for p in &mut persons {
                for &k in cut {
                    p.keypoints[k][2] = 0.0;
                }
            }
            tracker.step(frame.t, &persons);
        }
        let out: Vec<DVec3> = (tracker.confirmed()).flat_map(|t| t.sites).collect();
        assert!(!out.is_empty(), "someone is tracked");
        out
    };
    let moved = |cut: &[usize]| {
        let (a, b) = (sites(0.05, cut), sites(0.0, cut));
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(&b)
            .map(|(p, q)| p.distance(*q))
            .fold(0.0, f64::max)
    };
    let whole = moved(&[]);
    assert!(whole > 1e-3, "the prior moved a whole person by {whole} m");
    let turned = moved(&face);
    assert!(
        turned > 1e-3,
        "the prior moved a face turned away by {turned} m"
    );
    assert_eq!(moved(&coco::KNEES_AND_ANKLES), 0.0, "legs unseen");
    let eleven = [face.as_slice(), &[coco::LEFT_WRIST]].concat();
    assert_eq!(moved(&eleven), 0.0, "11 keypoints");
}

/// Kiosk seed 20 (tuning part): the bender, seen whole, bends trunk, hips
/// and knees further than the full pull to the neutral posture let the
/// fit follow (bend 139.7 mm); with the pull halved for people seen
/// whole (POSE_SHARE_SEEN_WHOLE) it follows them (106.3 mm), and the
/// others in view stay counted.
#[test]
fn a_bender_seen_whole_is_fitted_as_far_as_they_bend() {
    let (r, _) = kiosk(20, "");
    let bender = scored(&r, "bend");
    assert!(bender.mpjpe_mm < 120.0, "{r}");
    assert!(r.count_accuracy >= 0.97, "{r}");
    assert_eq!((r.id_switches, r.duplicates), (0, 0), "{r}");
}

/// Moves seed 4 (tuning part): the squatter at 5.9 m behind the sitter
/// shows head and shoulders, the ankles only as the detector's guesses.
/// The fit held the hidden feet on the floor, and a standing model held
/// there explains a squat by coming nearer: the squatter's first fit,
/// placed at 5.8 m by the shoulders' width, ended at 2.8 m, the track
/// stood at 3.4-4.1 m and a second track was born on the squatter (34
/// duplicate person-frames; the squatter's recall 0.903, root 17.6 % of
/// depth off). With the floor term robust for a foot out of view, one
/// track keeps the squatter (recall 0.997, root 10.6 %).
#[test]
fn a_squatter_whose_feet_are_hidden_is_not_pulled_nearer() {
    let (r, _) = run(Scenario::Moves(Part::Tune), 4, "");
    assert_eq!(r.duplicates, 0, "{r}");
    assert_eq!(r.id_switches, 0, "{r}");
    assert!(r.count_accuracy >= 0.99, "{r}");
    let squat = scored(&r, "crouch");
    assert!(squat.recall >= 0.99 && squat.root_err_pct < 13.0, "{r}");
}

/// Moves seed 1 (tuning part): the sitter is first seen sitting down, and
/// each frame's eye height, taken for a standing person's, made them 1.0-1.27
/// m tall: the stature froze at the 1.40 m clamp (truth 1.525) for the
/// whole clip (height error 0.125 m). Frames whose last fit holds the
/// eyes low give no sample and do not count towards the freeze: measured
/// once they stand, 1.49 m (error over the clip 0.054 m).
#[test]
fn a_person_first_seen_sitting_down_is_measured_standing() {
    let (r, _) = run(Scenario::Moves(Part::Tune), 1, "");
    let sitter = scored(&r, "sit");
    assert!(sitter.height_err_m < 0.08, "{}: {r}", sitter.height_err_m);
}

/// Approach seeds 7 and 9 (tuning part): the person stepping in from the
/// side at 1.2 m never shows a foot, so the floor gave no height sample and
/// they kept the default 1.70 m (truth 1.51 and 1.96 m): the root 5.2 and
/// 6.8 % of depth off for both people at the camera (theirs 7.3 and 10.8
/// %), height error 0.09 and 0.12 m. From the hips and eyes (1.48 and
/// 1.95 m): 1.9 and 2.0 %, 0.03 and 0.02 m.
#[test]
fn a_person_whose_feet_the_image_cuts_off_is_measured_from_hips_and_eyes() {
    for seed in [7, 9] {
        let (r, _) = run(Scenario::Approach(Part::Tune), seed, "");
        let close = scored(&r, "approach");
        assert!(close.root_err_pct < 2.5, "{seed}: {r}");
        assert!(close.height_err_m < 0.05, "{seed}: {r}");
    }
}

/// A squat seen whole (perfect keypoints, 3.5 m before a kiosk-like
/// camera, feet on the floor) and predicted where it is, fitted with the
/// tracker's default weights: the knees keep their bend, the trunk its
/// lean and the depth within 2.5 %. With a quadratic knee prior the fit
/// gave knees of 1.0 / 1.8 / 2.2 rad 0.72 / 1.24 / 1.45: its pull
/// outweighed the saturating image term of the bent legs. With a
/// quadratic trunk prior (and hips' common mode) leans of 0.3 / 0.5 / 0.7
/// rad were fitted at 0.19 / 0.32 / 0.50 and the squat put 2.2 / 3.8 /
/// 3.9 % too far (now 0.23 / 0.45 / 0.68, 1.7 / 1.7 / 1.1 %).
#[test]
fn a_squat_seen_whole_keeps_its_bend_and_depth() {
    use crate::camera::Floor;
    use crate::fit::Ground;
    let mut cam = Camera::pinhole(640, 480, 420.0, 420.0, 320.0, 240.0);
    let floor = Floor::from_mounting(1.3, 12.0, 0.0);
    cam.floor = Some(floor);
    let mut skel = Skeleton::new(BodyDims::from_stature(1.75));
    skel.base = Skeleton::base_for_up(floor.up);
    let mut pose = crate::body::Pose::default();
    // Root 3.5 m ahead, moved up or down the floor's normal until the
    // lower ankle is at ankle height (a translation: once is exact).
    let mut on_floor = |q: &mut [f64; NUM_DOFS]| {
        let ahead = skel.base * DVec3::Z * 3.5 - floor.up * floor.camera_height;
        skel.forward(q, &mut pose);
        let sites = std::array::from_fn(|k| skel.site(&pose, k) - root(q) + ahead);
        let lift = floor.up * (skel.dims.ankle_height - floor.lower_ankle_height(&sites));
        q[dof::TX..=dof::TZ].copy_from_slice(&(ahead + lift).to_array());
    };
    let cfg = FitConfig::default();
    for (hip, knee, lean) in [(-0.6, 1.0, 0.3), (-1.2, 1.8, 0.5), (-1.6, 2.2, 0.7)] {
        let mut squat = fit::Posture::Standing.pose();
        squat[dof::YAW] = std::f64::consts::PI;
        for (h, k) in [(dof::L_HIP, dof::L_KNEE), (dof::R_HIP, dof::R_KNEE)] {
            (squat[h], squat[k]) = (hip, knee);
        }
        squat[dof::SPINE] = lean;
        on_floor(&mut squat);
        let obs = Observation::perfect(&skel, &cam, &squat, 0.9);
        let size = obs.torso_2d().unwrap();
        let prob = Problem {
            skel: &skel,
            cam: &cam,
            obs: &obs,
            q_pred: &squat,
            use_accel: true,
            w: weights(&cfg, size, REF_DT, fit::Posture::Standing),
            floor: Some(Ground {
                floor,
                ankle_height: skel.dims.ankle_height,
                touch: [true; 2],
                hidden: [false; 2],
            }),
        };
        let mut q = squat;
        fit_by(&prob, &cfg, &mut q);
        for k in [dof::L_KNEE, dof::R_KNEE] {
            assert!((q[k] - knee).abs() < 0.1 * knee, "knee {knee}: {}", q[k]);
        }
        let spine = q[dof::SPINE];
        assert!(
            (spine - lean).abs() < 0.1 * lean + 0.05,
            "lean {lean}: {spine}"
        );
        let depth = q[dof::TZ] / squat[dof::TZ] - 1.0;
        assert!(depth.abs() < 0.025, "lean {lean}: depth off by {depth}");
    }
}

/// The car's occupants are seen from the chest up, so their legs are
/// posed by the prior alone: standing, it hung them straight under the
/// hips; seated (`fit.posture`), on the seat. Cabin seed 1 with the in-car
/// config, standing -> seated: knees 504 / 497 -> 72 / 71 mm, ankles 639 /
/// 631 -> 117 / 119; the arms no longer pulled to hang, the upper body
/// 111.1 -> 99.0 mm and the shoulder centre 9.27 -> 7.95 % of depth.
#[test]
fn seated_occupants_unseen_legs_are_posed_on_the_seat() {
    use crate::coco::{BODY_JOINTS, LEFT_ANKLE, LEFT_KNEE, RIGHT_ANKLE, RIGHT_KNEE};
    let seated = crate::sim::in_car_keys();
    assert!(seated.contains("posture = \"seated\""), "{seated}");
    let standing = seated.replace("\"seated\"", "\"standing\"");
    let cabin = Scenario::Cabin(Part::Tune);
    let (sit, _) = run(cabin, 1, &seated);
    let (stand, _) = run(cabin, 1, &standing);
    let err = |r: &crate::sim::Report, k: usize| {
        let j = BODY_JOINTS.iter().position(|&b| b == k).unwrap();
        r.joint_err_mm[j]
    };
    for k in [LEFT_KNEE, RIGHT_KNEE, LEFT_ANKLE, RIGHT_ANKLE] {
        let (a, b) = (err(&sit, k), err(&stand, k));
        assert!(
            a < 0.3 * b,
            "keypoint {k}: seated {a:.1} mm, standing {b:.1}"
        );
    }
    assert!(sit.upper_mpjpe_mm < stand.upper_mpjpe_mm, "{sit}\n{stand}");
    assert!(
        sit.shoulder_err_pct < stand.shoulder_err_pct,
        "{sit}\n{stand}"
    );
    assert!(
        sit.count_accuracy >= stand.count_accuracy - 0.005,
        "{sit}\n{stand}"
    );
}

/// A sitter seen whole, standing prior: the thighs, towards the camera,
/// were fitted at most 39 degrees forward of the trunk (true about 86):
/// past the robust kernel's width the prior outweighs the knees' and
/// ankles' keypoints. `auto` holds a person seated while both knees lie
/// about level with the hips in the image. Moves seed 1, standing ->
/// auto: the sitter 171.5 -> 116.2 mm, root 7.96 -> 4.39 % of depth; the
/// squatter 252.0 -> 220.4 mm; the kicker and the turner unchanged.
#[test]
fn a_sitter_seen_whole_is_held_seated_by_their_legs() {
    let moves = Scenario::Moves(Part::Tune);
    let (auto, _) = run(moves, 1, "");
    let (stand, _) = run(moves, 1, "[fit]\nposture = \"standing\"\n");
    let motion = |r: &crate::sim::Report, m: &str| {
        let s = scored(r, m);
        (s.mpjpe_mm, s.root_err_pct)
    };
    let (sit, sit0) = (motion(&auto, "sit"), motion(&stand, "sit"));
    assert!(sit.0 < 0.8 * sit0.0 && sit.1 < sit0.1, "{auto}\n{stand}");
    let (squat, squat0) = (motion(&auto, "crouch"), motion(&stand, "crouch"));
    assert!(squat.0 < squat0.0, "{auto}\n{stand}");
    for m in ["kick", "turn"] {
        let (a, b) = (motion(&auto, m), motion(&stand, m));
        assert!((a.0 - b.0).abs() < 1.0, "{m}: {auto}\n{stand}");
    }
    assert!(
        auto.count_accuracy >= stand.count_accuracy,
        "{auto}\n{stand}"
    );
}

/// Fits `q` from where it is, as the tracker does with config `f` (its
/// iterations and annealing, Gauss-Newton).
fn fit_by(prob: &Problem, f: &FitConfig, q: &mut [f64; NUM_DOFS]) {
    let schedule = Schedule {
        iterations: f.iterations,
        anneal: f.anneal,
    };
    fit::fit(
        prob,
        q,
        schedule,
        Solver::GaussNewton,
        &mut Workspace::default(),
    );
}

/// The report's scores of motion class `motion` (which it must hold).
pub(super) fn scored<'a>(
    r: &'a crate::sim::Report,
    motion: &str,
) -> &'a crate::sim::eval::MotionScore {
    let found = r.per_motion.iter().find(|m| m.motion == motion);
    found.unwrap_or_else(|| panic!("no {motion} in {r}"))
}

/// [`run`] on kiosk seed `seed` (tuning part).
pub(super) fn kiosk(seed: u64, extra: &str) -> (crate::sim::Report, TrackerStats) {
    run(Scenario::Kiosk(Part::Tune), seed, extra)
}

/// `scenario`'s scene `seed` through the stage with `extra` TOML appended
/// to its camera config: the evaluation and the tracker's stats.
pub(super) fn run(
    scenario: Scenario,
    seed: u64,
    extra: &str,
) -> (crate::sim::Report, TrackerStats) {
    run_at(scenario, seed, 1.0, extra)
}

/// [`run`] at detector noise `noise` (0: exact keypoints).
pub(super) fn run_at(
    scenario: Scenario,
    seed: u64,
    noise: f64,
    extra: &str,
) -> (crate::sim::Report, TrackerStats) {
    use crate::formats::PoseFrame;
    use crate::sim::evaluate;
    let scene = generate(scenario, seed, noise);
    let text = format!("{}\n{extra}", scene.camera_toml);
    let cfg = Config::from_toml(&text, "scene").unwrap();
    let mut stage = crate::stage::Stage::new(&cfg);
    let poses: Vec<PoseFrame> = (scene.detections.iter())
        .map(|f| stage.process(f.frame, f.t, &f.persons).clone())
        .collect();
    let stats = stage.tracker().stats;
    (evaluate(&scene.camera(), &scene.truth, &poses), stats)
}

/// A person standing 5 m before a floorless pinhole camera, facing it
/// (`yaw` 0) or turned about (`PI`), as a detector sees them; `swap`
/// swaps left and right, as a detector sometimes does.
fn standing(cam: &Camera, yaw: f64, swap: bool) -> DetPerson {
    let mut q = fit::Posture::Standing.pose();
    q[dof::TZ] = 5.0;
    q[dof::YAW] = yaw;
    detected(cam, &q, swap)
}

/// A 1.7 m person at `q` as a detector sees them (every keypoint scored
/// 0.9, raw pixels), left and right swapped if `swap`.
pub(super) fn detected(cam: &Camera, q: &[f64; NUM_DOFS], swap: bool) -> DetPerson {
    let skel = Skeleton::new(BodyDims::from_stature(1.7));
    let obs = Observation::perfect(&skel, cam, q, 0.9);
    let at = |k: usize| {
        let p = cam.distort(obs.uv[k]);
        [p.x, p.y, 0.9]
    };
    DetPerson {
        score: 0.9,
        keypoints: std::array::from_fn(|k| at(if swap { MIRROR[k] } else { k })),
    }
}

/// Whether the track's left shoulder is on the image's right: facing the camera.
fn faces_the_camera(t: &Track) -> bool {
    t.sites[coco::LEFT_SHOULDER].x > t.sites[coco::RIGHT_SHOULDER].x
}

/// A tracker on a floorless 640x480 pinhole camera (f = 600 px), fed one
/// detection a frame at 30 fps.
pub(super) struct Feed {
    pub(super) tracker: Tracker,
    pub(super) cam: Camera,
    pub(super) t: f64,
}

impl Feed {
    pub(super) fn new() -> Feed {
        let toml =
            "[camera]\nwidth = 640\nheight = 480\nfx = 600.0\nfy = 600.0\ncx = 320.0\ncy = 240.0\n";
        let tracker = Tracker::new(&Config::from_toml(toml, "test").unwrap());
        let cam = tracker.camera().clone();
        Feed {
            tracker,
            cam,
            t: 0.0,
        }
    }

    /// One frame showing `standing(yaw, swap)`.
    pub(super) fn step(&mut self, yaw: f64, swap: bool) {
        let det = standing(&self.cam, yaw, swap);
        self.frame(&[det]);
    }

    /// One frame showing `dets`.
    pub(super) fn frame(&mut self, dets: &[DetPerson]) {
        self.tracker.step(self.t, dets);
        self.t += REF_DT;
    }

    /// The one live track.
    pub(super) fn live(&self) -> Track {
        let mut live = self.tracker.tracks.iter().filter(|t| t.active);
        let track = live.next().unwrap().clone();
        assert!(live.next().is_none(), "one track");
        track
    }
}

/// A person who turns about (here at once) is seen with left and right on
/// the other sides; the association takes that as the detector's swap and
/// fits the mirrored labels, so the track went on facing the camera. After
/// FLIP_AFTER_SWAPS such matches it is started again as labelled, under its
/// id; a detector's swap for fewer frames turns nothing.
#[test]
fn a_track_matched_swapped_frame_after_frame_turns_about() {
    let mut feed = Feed::new();
    for _ in 0..10 {
        feed.step(0.0, false);
    }
    let id = feed.live().life.id();
    assert!(id.is_some() && faces_the_camera(&feed.live()));
    // The detector's swap, FLIP_AFTER_SWAPS - 1 frames long.
    for _ in 1..FLIP_AFTER_SWAPS {
        feed.step(0.0, true);
    }
    for _ in 0..5 {
        feed.step(0.0, false);
    }
    assert!(feed.tracker.stats.swaps_fixed >= u64::from(FLIP_AFTER_SWAPS - 1));
    assert_eq!(
        feed.tracker.stats.turned_about, 0,
        "{:?}",
        feed.tracker.stats
    );
    assert!(faces_the_camera(&feed.live()));
    // Turned about.
    for n in 1..=FLIP_AFTER_SWAPS + 2 {
        feed.step(std::f64::consts::PI, false);
        let track = feed.live();
        assert_eq!(faces_the_camera(&track), n < FLIP_AFTER_SWAPS, "frame {n}");
        assert_eq!(track.life.id(), id);
    }
    assert_eq!(
        feed.tracker.stats.turned_about, 1,
        "{:?}",
        feed.tracker.stats
    );
}

/// Street seed 6 (tuning part): the runner turns 120 degrees within 0.3 s
/// (frames 68-78); the track fitted the swapped labels and faced away
/// over frames 74-164 (the runner's MPJPE 270.1 mm). Turned about after
/// FLIP_AFTER_SWAPS swapped matches, 183.5 mm. Since the knees' robust
/// prior seed 6's track follows the turn by itself (147.1 mm, no turn
/// about); seed 43's was turned about five times (159.3 mm, without 210.7
/// and 5 ID switches) until performers were kept apart; seed 9's is
/// turned about three times: 160.6 mm, without (FLIP_AFTER_SWAPS 4000)
/// 294.7.
#[test]
fn a_runner_turning_about_is_not_tracked_facing_away() {
    let (r, stats) = run(Scenario::Street(Part::Tune), 9, "");
    assert!(stats.turned_about >= 1, "{stats:?}");
    let runner = scored(&r, "run");
    assert!(runner.mpjpe_mm < 185.0, "{r}");
    // Seed 6 had 2 duplicate person-frames before the scene hid the faces
    // of heads turned away (2026-12-20), 6 since, and 7 switches with the
    // joints' acceleration prior at half its weight; seed 9 has 0 and 1.
    assert!(r.duplicates <= 6 && r.id_switches <= 7, "{r}");
}

/// A person turned 70 degrees one way (`yaw` 1.2) and one turned as far
/// the other way (-1.2) project shoulders, hips and limbs within a few
/// pixels; their noses lie on either side of the ears. A track standing in
/// the depth mirror of its person fits the body all the same and stays
/// there (checked: with MIRROR_AFTER at 2000 it kept the mirror for 1999
/// frames). After MIRROR_AFTER matches whose nose lies clearly on
/// the other side it is started again from the detection, under its id.
#[test]
fn a_track_in_the_depth_mirror_of_its_person_is_turned_by_the_face() {
    let mut feed = Feed::new();
    for _ in 0..10 {
        feed.step(1.2, false);
    }
    let id = feed.live().life.id();
    assert!(id.is_some());
    // The side the track's nose lies on in the image, from its sites.
    let cam = feed.cam.clone();
    let side = |t: &Track| {
        let uv = |k: usize| cam.project(t.sites[k]);
        facing::nose_aside(uv(coco::NOSE), uv(coco::LEFT_EAR), uv(coco::RIGHT_EAR))
    };
    let first = side(&feed.live());
    assert!(first.abs() > 5.0, "{first}");
    for n in 1..=MIRROR_AFTER + 2 {
        feed.step(-1.2, false);
        let track = feed.live();
        let turned = side(&track) * first < 0.0;
        assert_eq!(turned, n >= MIRROR_AFTER, "frame {n}: {}", side(&track));
        assert_eq!(track.life.id(), id);
    }
    assert_eq!(feed.tracker.stats.unmirrored, 1, "{:?}", feed.tracker.stats);
}

/// A restart by the face or by swaps that is refused (its depth not
/// believable) leaves the track as it was. It left the track as new, with
/// no acceleration prior on its next fit: kiosk tuning seeds 107 and 189
/// (since people in place are hidden at any speed), a dancer's track fitted
/// from 12 keypoints to 1 km away, the dancer uncounted and born again
/// (107: count 0.47, the dancer's root 253 % of depth; 189: 217 %).
#[test]
fn a_refused_restart_leaves_the_track_as_it_was() {
    for seed in [107, 189] {
        let (r, _) = kiosk(seed, "");
        assert!(r.count_accuracy >= 0.98, "seed {seed}: {r}");
        let dancer = scored(&r, "dance");
        assert!(dancer.root_err_pct < 8.0, "seed {seed}: {r}");
    }
}

/// Street seed 5 (tuning part): the basketball player, seen from behind,
/// turns from facing away to a profile; the track turned the other way
/// round (the depth mirror, the face hidden) and stayed there, 100-180
/// degrees off over frames 120-235, once the face was seen again too (the
/// player's MPJPE 202.5 mm). Started again by the face after MIRROR_AFTER
/// matches, it faces right from frame 200 on: 165.4 mm (154.3 mm, 6
/// switches and 3 duplicate person-frames since a track and a detection
/// left apart cost one gate in the assignment, not two: 1 before; 154.5
/// mm, 3 switches and 4 duplicates since the trunk's lean was held half
/// as firmly). Since the limbs' robust acceleration prior seed 5's player
/// is no longer mirrored; seed 46's was (104.4 mm, 158.9 without), and
/// since the walkers' floors were levelled seed 15's is: started again
/// by the face, 110.1 mm (135.9 without).
#[test]
fn a_player_tracked_in_their_depth_mirror_turns_back_by_their_face() {
    let (r, stats) = run(Scenario::Street(Part::Tune), 15, "");
    assert!(stats.unmirrored >= 1, "{stats:?}");
    let player = scored(&r, "basketball");
    assert!(player.mpjpe_mm < 130.0, "{r}");
    assert!(r.duplicates <= 4 && r.id_switches <= 6, "{r}");
}

/// A person facing the camera who moves at 2 m/s from 6 m away, not
/// where they face: straight across (90 degrees from their facing) and
/// diagonally towards the camera (60 degrees). `heading` must leave them
/// alone: with its gate at 120 degrees instead of 45 the fit was drawn
/// 0.32 and 0.17 m off in range (0.045 and 0.068 m without the rule, as
/// now).
#[test]
fn a_person_moving_aside_from_their_facing_keeps_their_range() {
    for deg in [90.0f64, 120.0] {
        // Motion direction (x, z): 90 degrees is +x, 120 turns it
        // towards the camera.
        let (sin, cos) = deg.to_radians().sin_cos();
        let at = |f: usize| {
            let d = 2.0 * REF_DT * f as f64;
            DVec3::new(-2.0 + d * sin, 0.0, 6.0 + d * cos)
        };
        let mut feed = Feed::new();
        let mut worst: f64 = 0.0;
        for f in 0..70 {
            let p = at(f);
            let mut q = fit::Posture::Standing.pose();
            (q[dof::TX], q[dof::TZ]) = (p.x, p.z);
            let det = detected(&feed.cam, &q, false);
            feed.frame(&[det]);
            let t = feed.live();
            let range = |v: DVec3| v.with_y(0.0).length();
            worst = worst.max((range(root(&t.q)) - range(p)).abs());
        }
        assert!(worst < 0.1, "{deg} degrees: range off by {worst} m");
    }
}
