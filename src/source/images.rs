//! A folder of JPEG and PNG images as a frame stream, in file-name order;
//! frame n has t = n / fps. Decoding by the `image` crate (JPEG and PNG
//! features only).

use super::{Frame, FrameSource, SourceError};
use std::path::{Path, PathBuf};

#[derive(Debug)]
pub struct ImageFolder {
    files: Vec<PathBuf>,
    next: usize,
    fps: f64,
    uri: String,
}

fn is_image(p: &Path) -> bool {
    let ext = p
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    matches!(ext.as_str(), "jpg" | "jpeg" | "png")
}

impl ImageFolder {
    pub fn new(dir: &Path, fps: f64, uri: &str) -> Result<Self, SourceError> {
        let io = |source| SourceError::Io {
            uri: uri.to_string(),
            source,
        };
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(io)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && is_image(p))
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(SourceError::BadData {
                uri: uri.to_string(),
                message: "the folder holds no .jpg, .jpeg or .png files".into(),
            });
        }
        Ok(ImageFolder {
            files,
            next: 0,
            fps,
            uri: uri.to_string(),
        })
    }

    pub fn len(&self) -> usize {
        self.files.len()
    }

    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }
}

impl FrameSource for ImageFolder {
    fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, SourceError> {
        let Some(path) = self.files.get(self.next) else {
            return Ok(false);
        };
        let img = image::open(path).map_err(|e| SourceError::BadData {
            uri: self.uri.clone(),
            message: format!(
                "frame {} ({}): cannot decode: {e}",
                self.next,
                path.display()
            ),
        })?;
        let rgb = img.into_rgb8();
        frame.index = self.next as u64;
        frame.t = self.next as f64 / self.fps;
        frame.width = rgb.width();
        frame.height = rgb.height();
        frame.rgb.clear();
        frame.rgb.extend_from_slice(rgb.as_raw());
        self.next += 1;
        Ok(true)
    }

    fn rate(&self) -> Option<(u64, u64)> {
        Some(super::rate_of(self.fps))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_images_in_name_order_and_names_a_bad_one() {
        let dir = std::env::temp_dir().join(format!("mocapd-images-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (name, v) in [("b.png", 200u8), ("a.png", 10)] {
            image::RgbImage::from_pixel(3, 2, image::Rgb([v, v, v]))
                .save(dir.join(name))
                .unwrap();
        }
        std::fs::write(dir.join("notes.txt"), "ignored").unwrap();
        std::fs::write(dir.join("c.jpg"), "not a jpeg").unwrap();
        let mut src = ImageFolder::new(&dir, 10.0, "images:test").unwrap();
        assert_eq!(src.len(), 3);
        let mut f = Frame::default();
        assert!(src.next_frame(&mut f).unwrap());
        assert_eq!((f.width, f.height, f.rgb[0], f.t), (3, 2, 10, 0.0));
        assert!(src.next_frame(&mut f).unwrap());
        assert_eq!((f.rgb[0], f.t), (200, 0.1));
        let e = src.next_frame(&mut f).unwrap_err().to_string();
        assert!(
            e.contains("frame 2") && e.contains("c.jpg") && e.contains("cannot decode"),
            "{e}"
        );
        let empty = std::env::temp_dir().join(format!("mocapd-empty-{}", std::process::id()));
        std::fs::create_dir_all(&empty).unwrap();
        assert!(ImageFolder::new(&empty, 30.0, "images:e")
            .unwrap_err()
            .to_string()
            .contains("no .jpg"));
    }
}
