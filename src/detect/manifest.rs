//! The model manifest: `sha256sum` format (`<hex digest>  <file name>` per
//! line, `#` comments), so `sha256sum -c MANIFEST` checks it too. A model is
//! loaded only if the manifest lists it and its digest matches.

use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::Path;

/// The sha256 of a file, lower-case hex.
pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    let mut f = std::fs::File::open(path)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// The digest the manifest text lists for `name`.
pub fn lookup(manifest: &str, name: &str) -> Option<String> {
    manifest
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .filter_map(|l| {
            let (hash, file) = l.split_once(char::is_whitespace)?;
            let file = file.trim_start().trim_start_matches('*');
            (file == name).then(|| hash.to_ascii_lowercase())
        })
        .next()
}

/// Checks `model` against the manifest at `manifest`; the error says why not.
pub fn verify(model: &Path, manifest: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(manifest)
        .map_err(|e| format!("cannot read its manifest {}: {e}", manifest.display()))?;
    let name = model
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or_default();
    let want = lookup(&text, name)
        .ok_or_else(|| format!("not listed in the manifest {}", manifest.display()))?;
    let got = sha256_file(model).map_err(|e| format!("cannot read: {e}"))?;
    if got != want {
        return Err(format!(
            "checksum mismatch: sha256 {got}, the manifest {} says {want} (a corrupt or different model)",
            manifest.display()
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verifies_listed_models_and_refuses_the_rest() {
        let dir = std::env::temp_dir().join(format!("mocapd-manifest-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let model = dir.join("m.onnx");
        std::fs::write(&model, b"abc").unwrap();
        // sha256("abc"), a well-known test vector.
        let abc = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";
        assert_eq!(sha256_file(&model).unwrap(), abc);
        let manifest = dir.join("MANIFEST");
        std::fs::write(
            &manifest,
            format!("# models\n{abc}  m.onnx\n{}  other.onnx\n", "0".repeat(64)),
        )
        .unwrap();
        verify(&model, &manifest).unwrap();
        std::fs::write(&model, b"abd").unwrap();
        let e = verify(&model, &manifest).unwrap_err();
        assert!(e.contains("checksum mismatch"), "{e}");
        let e = verify(&dir.join("x.onnx"), &manifest).unwrap_err();
        assert!(e.contains("not listed"), "{e}");
        let e = verify(&model, &dir.join("NOPE")).unwrap_err();
        assert!(e.contains("cannot read its manifest"), "{e}");
    }
}
