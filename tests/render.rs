//! `mocapd render` on real footage: PNG snapshots with the fitted skeleton
//! drawn in its id's colour, the detections and the floor grid; a config
//! whose size does not match the frames is refused naming both sizes.

use std::path::Path;

mod common;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

#[test]
fn render_draws_the_tracked_man_and_the_floor_grid() {
    let d = std::env::temp_dir().join(format!("mocapd-render-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let cfg = d.join("cam.toml");
    std::fs::write(
        &cfg,
        "[camera]\nwidth = 176\nheight = 144\nhfov_deg = 55.0\nheight_m = 1.2\npitch_deg = 10.0\n",
    )
    .unwrap();
    let clip = format!(
        "y4m:{}",
        Path::new(ROOT)
            .join("target/clips/carphone_pristine.y4m")
            .display()
    );
    let out = d.join("png");
    let render = |every: &str| {
        let (cfg, out) = (cfg.display().to_string(), out.display().to_string());
        let args = [
            "render", "--config", &cfg, "--source", &clip, "--out", &out, "--every", every,
        ];
        common::run_mocapd(&args, b"", Some(Path::new(ROOT)))
    };
    let o = render("30");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{stderr}");
    assert!(stdout.contains("4 frame(s) drawn"), "{stdout}");
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "frame_000000.png",
            "frame_000030.png",
            "frame_000060.png",
            "frame_000090.png"
        ]
    );
    let id1 = mocapd::render::colour(1);
    for name in &names[1..] {
        let img = image::open(out.join(name)).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (176, 144));
        let skeleton = img.pixels().filter(|p| p.0 == id1).count();
        let grid = img.pixels().filter(|p| p.0 == [150, 150, 150]).count();
        assert!(
            skeleton > 100,
            "{name}: {skeleton} pixels of person 1's colour"
        );
        assert!(grid > 100, "{name}: {grid} grid pixels");
    }

    // The frames are 176x144: a 640x480 camera is refused.
    std::fs::write(
        &cfg,
        "[camera]\nwidth = 640\nheight = 480\nhfov_deg = 55.0\n",
    )
    .unwrap();
    let o = render("1");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(78), "{err}");
    assert!(err.contains("176x144") && err.contains("640x480"), "{err}");
}
