//! `mocapd render` on real footage: PNG snapshots with the fitted skeleton
//! drawn in its id's colour, the detections and the floor grid; a config
//! whose size does not match the frames is refused naming both sizes. The
//! same frames as one Y4M stream, to a file or stdout, read back with our
//! own reader; an output file in a missing folder is refused naming it.

use std::path::{Path, PathBuf};

mod common;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// A fresh scratch folder, a carphone camera config in it, and the clip.
fn scratch(name: &str) -> (PathBuf, PathBuf, String) {
    let d = std::env::temp_dir().join(format!("mocapd-render-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let cfg = d.join("cam.toml");
    std::fs::write(
        &cfg,
        "[camera]\nwidth = 176\nheight = 144\nhfov_deg = 55.0\nheight_m = 1.2\npitch_deg = 10.0\n",
    )
    .unwrap();
    let clip = Path::new(ROOT).join("target/clips/carphone_pristine.y4m");
    (d, cfg, format!("y4m:{}", clip.display()))
}

#[test]
fn render_draws_the_tracked_man_and_the_floor_grid() {
    let (d, cfg, clip) = scratch("png");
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

#[test]
fn render_streams_y4m_to_a_file_and_to_stdout() {
    use mocapd::source::{y4m::Y4mSource, Frame, FrameSource};
    let (d, cfg, clip) = scratch("y4m");
    let render = |out: &str| {
        let cfg = cfg.display().to_string();
        let args = [
            "render", "--config", &cfg, "--source", &clip, "--out", out, "--every", "10",
        ];
        common::run_mocapd(&args, b"", Some(Path::new(ROOT)))
    };

    let file = d.join("render.y4m");
    let o = render(&file.display().to_string());
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{stderr}");
    assert!(stdout.contains("12 frame(s) drawn"), "{stdout}");
    let bytes = std::fs::read(&file).unwrap();
    // carphone is F30000:1001; every 10th frame is a tenth of that.
    let header = b"YUV4MPEG2 W176 H144 F3000:1001 Ip A1:1 C444\n";
    assert!(
        bytes.starts_with(header),
        "{:?}",
        String::from_utf8_lossy(&bytes[..60])
    );
    let mut src = Y4mSource::new(&bytes[..], "y4m:render.y4m").unwrap();
    assert_eq!(src.size(), (176, 144));
    let (id1, mut f, mut with_id1) = (mocapd::render::colour(1), Frame::default(), Vec::new());
    let mut frames = 0;
    let near = |p: &[u8], c: [u8; 3]| p.iter().zip(c).all(|(&a, b)| a.abs_diff(b) <= 4);
    while src.next_frame(&mut f).unwrap() {
        let skeleton = f.rgb.chunks_exact(3).filter(|p| near(p, id1)).count();
        if skeleton > 100 {
            with_id1.push(f.index);
        }
        frames += 1;
    }
    assert_eq!(frames, 12, "frames in the stream");
    // The PNG test's frames 30, 60 and 90 are the stream's 3, 6 and 9.
    for n in [3, 6, 9] {
        assert!(
            with_id1.contains(&n),
            "person 1 drawn in frames {with_id1:?}"
        );
    }

    // `-`: the same bytes on stdout, the summary on stderr.
    let o = render("-");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("<stdout>: 12 frame(s) drawn"), "{stderr}");
    assert!(o.stdout == bytes, "stdout differs from the file");

    // A file in a folder that does not exist: an I/O error naming it.
    let missing = d.join("no-such-dir/render.y4m");
    let o = render(&missing.display().to_string());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(74), "{err}");
    assert!(err.contains(&missing.display().to_string()), "{err}");
    assert!(o.stdout.is_empty());
}
