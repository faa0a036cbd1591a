//! The tracking/fitting path performs no heap allocation per frame after
//! warm-up: a counting global allocator watches `Tracker::step` over frames
//! with two moving people (births, fits, association, a swap and a death),
//! and then the daemon's whole worker loop around it (latest-frame slot,
//! a scripted detector in place of ONNX Runtime, the stage, the sink queue
//! and its consumer, the stats).

use glam::DVec3;
use mocapd::body::skeleton::dof;
use mocapd::body::{BodyDims, Pose, Skeleton, NUM_DOFS};
use mocapd::camera::Camera;
use mocapd::config::Config;
use mocapd::formats::DetPerson;
use mocapd::track::Tracker;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

struct Counting;
static COUNT: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    /// Armed on the test's own thread only: the test harness's threads
    /// (reporting another test's result, capturing output) allocate at
    /// any time, and counting them made these tests flaky.
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

fn armed() -> bool {
    ARMED.try_with(Cell::get).unwrap_or(false)
}

fn arm(on: bool) {
    ARMED.with(|a| a.set(on));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if armed() {
            COUNT.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if armed() {
            COUNT.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;
/// The counter is process-wide: the tests take turns.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

const CONFIG: &str =
    "[camera]\nwidth = 640\nheight = 480\nfx = 600.0\nfy = 600.0\ncx = 320.0\ncy = 240.0\n\
                      height_m = 1.6\npitch_deg = 10.0\n";

/// Frame `n` of a scene: person A walks sideways, person B stands and waves,
/// and leaves the scene (stops being detected) at frame 60.
fn frame(cam: &Camera, n: usize) -> Vec<DetPerson> {
    let floor = cam.floor.unwrap();
    let mut out = Vec::new();
    for (who, h, x0, z) in [(0, 1.8, -1.0, 4.0), (1, 1.6, 1.2, 5.5)] {
        if who == 1 && n >= 60 {
            continue;
        }
        let mut skel = Skeleton::new(BodyDims::from_stature(h));
        skel.base = Skeleton::base_for_up(floor.up);
        let t = n as f64 / 30.0;
        let ground = -floor.up * floor.camera_height
            + skel.base * DVec3::new(x0 + if who == 0 { 0.5 * t } else { 0.0 }, 0.0, z);
        let root = ground + floor.up * skel.dims.hip_height;
        let mut q = [0.0; NUM_DOFS];
        q[dof::TX] = root.x;
        q[dof::TY] = root.y;
        q[dof::TZ] = root.z;
        q[dof::L_SHOULDER + 1] = -0.5 - 0.5 * (t * 3.0).sin();
        q[dof::L_ELBOW] = -0.5;
        let mut pose = Pose::default();
        skel.forward(&q, &mut pose);
        let mut keypoints: [[f64; 3]; 17] = std::array::from_fn(|k| {
            let uv = cam.project_raw(skel.site(&pose, k));
            [uv.x, uv.y, 0.9]
        });
        if n % 17 == 5 {
            keypoints.swap(5, 6); // a partial left/right confusion
        }
        out.push(DetPerson {
            score: 0.85,
            keypoints,
        });
    }
    out
}

/// At the defaults, the learned pose prior on (its file is parsed once, in
/// the warm-up).
#[test]
fn tracker_step_does_not_allocate_after_warm_up() {
    two_people_tracked_without_allocating(CONFIG);
}

/// The same with the learned pose prior off.
#[test]
fn without_the_learned_prior_either() {
    two_people_tracked_without_allocating(&format!("{CONFIG}\n[fit]\nw_prior = 0.0\n"));
}

fn two_people_tracked_without_allocating(config: &str) {
    let cfg = Config::from_toml(config, "alloc.toml").unwrap();
    let cam = Camera::from_config(&cfg.camera);
    let frames: Vec<Vec<DetPerson>> = (0..120).map(|n| frame(&cam, n)).collect();
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut tracker = Tracker::new(&cfg);
    for (n, f) in frames[..10].iter().enumerate() {
        tracker.step(n as f64 / 30.0, f);
    }
    assert_eq!(
        tracker.confirmed().count(),
        2,
        "both people tracked after warm-up"
    );
    COUNT.store(0, Ordering::SeqCst);
    arm(true);
    let mut counts = [0usize; 2];
    for (i, f) in frames[10..].iter().enumerate() {
        tracker.step((i + 10) as f64 / 30.0, f);
        counts[usize::from(i >= 50)] =
            counts[usize::from(i >= 50)].max(tracker.confirmed().count());
    }
    arm(false);
    let allocations = COUNT.load(Ordering::SeqCst);
    assert_eq!(counts[0], 2);
    assert_eq!(
        tracker.confirmed().count(),
        1,
        "person B was deleted after leaving"
    );
    assert_eq!(allocations, 0, "heap allocations during 110 tracked frames");
}

/// People hidden behind nearer ones and taken back by the second chance
/// (the kiosk scene, seed 16; seed 6 gave none since the trunk's robust
/// prior) cost no allocation either.
#[test]
fn hidden_people_and_second_chances_do_not_allocate() {
    use mocapd::sim::{generate, Part, Scenario};
    let scene = generate(Scenario::Kiosk(Part::Tune), 16, 1.0);
    let cfg = Config::from_toml(&scene.camera_toml, "kiosk.toml").unwrap();
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut tracker = Tracker::new(&cfg);
    for f in &scene.detections[..30] {
        tracker.step(f.t, &f.persons);
    }
    let before = tracker.stats;
    COUNT.store(0, Ordering::SeqCst);
    arm(true);
    for f in &scene.detections[30..] {
        tracker.step(f.t, &f.persons);
    }
    arm(false);
    let allocations = COUNT.load(Ordering::SeqCst);
    let s = tracker.stats;
    assert!(
        s.hidden > before.hidden && s.second_chances > before.second_chances,
        "the scene hides someone and gives a second chance: {s:?}"
    );
    assert_eq!(allocations, 0, "heap allocations during 330 tracked frames");
}

/// Replays the scene's detections, as the real detector would fill `out`.
struct Scripted(Vec<Vec<DetPerson>>);

impl mocapd::detect::PersonDetector for Scripted {
    fn detect(
        &mut self,
        frame: &mocapd::source::Frame,
        out: &mut Vec<DetPerson>,
    ) -> Result<mocapd::detect::Timing, mocapd::detect::DetectError> {
        out.extend_from_slice(&self.0[frame.index as usize % self.0.len()]);
        Ok(mocapd::detect::Timing::default())
    }
}

#[test]
fn the_worker_loop_does_not_allocate_after_warm_up() {
    use mocapd::pipeline::queue::DropQueue;
    use mocapd::pipeline::slot::{Captured, Policy, Slot, Take};
    use mocapd::pipeline::stats::Stats;
    use mocapd::pipeline::worker::Worker;
    use mocapd::sink::Output;
    use std::time::Duration;

    let cfg = Config::from_toml(CONFIG, "alloc.toml").unwrap();
    let cam = Camera::from_config(&cfg.camera);
    let frames: Vec<Vec<DetPerson>> = (0..120).map(|n| frame(&cam, n)).collect();
    let stats = Arc::new(Stats::new(&["q"]));
    let queue = Arc::new(DropQueue::new(4, || Output::with_capacity(8)));
    let slot = Slot::new(Policy::Overwrite);
    let mut worker = Worker::new(
        Box::new(Scripted(frames)),
        mocapd::stage::Stage::new(&cfg),
        vec![queue.clone()],
        stats.clone(),
        (640, 480),
    );
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (mut capture, mut current) = (Captured::default(), Captured::default());
    let mut step = |n: u64| {
        // The three buffers circulate: each comes back to capture in turn.
        (capture.frame.width, capture.frame.height) = (640, 480);
        capture.frame.index = n;
        capture.frame.t = n as f64 / 30.0;
        slot.put(&mut capture).unwrap();
        assert_eq!(slot.take(&mut current, Duration::ZERO), Take::Frame);
        worker.process(&current).unwrap();
        // The sink's side: pop, publish, recycle.
        let out = queue.pop(Duration::ZERO).expect("an output per frame");
        stats.published(out.captured.elapsed());
        let count = out.poses.count;
        queue.recycle(out);
        count
    };
    for n in 0..10 {
        step(n);
    }
    COUNT.store(0, Ordering::SeqCst);
    arm(true);
    let mut max_count = 0;
    for n in 10..120 {
        max_count = max_count.max(step(n));
    }
    arm(false);
    let allocations = COUNT.load(Ordering::SeqCst);
    assert_eq!(max_count, 2, "both people published");
    assert_eq!(stats.snapshot().frames_processed, 120);
    assert_eq!(
        allocations, 0,
        "heap allocations during 110 worker-loop frames"
    );
}
