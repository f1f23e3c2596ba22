//! The one place that decides whether two renders are the same picture: a pixel differs when
//! any channel is off by more than `CHANNEL_TOLERANCE`, and the images match while at most
//! `PIXEL_FRACTION` of the pixels differ (room for rounding in a different LLVM build of the
//! software rasteriser, not for a moved line).

use std::path::PathBuf;

pub const CHANNEL_TOLERANCE: u8 = 40;
pub const PIXEL_FRACTION: f64 = 0.001;

pub fn differing_fraction(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    if a.dimensions() != b.dimensions() {
        return 1.0;
    }
    let differing = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| {
            p.0.iter()
                .zip(q.0.iter())
                .any(|(x, y)| x.abs_diff(*y) > CHANNEL_TOLERANCE)
        })
        .count();
    differing as f64 / (a.width() * a.height()) as f64
}

pub fn matches(a: &image::RgbaImage, b: &image::RgbaImage) -> bool {
    differing_fraction(a, b) <= PIXEL_FRACTION
}

pub fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("screenshots/golden")
        .join(format!("{name}.png"))
}

/// Compares with `screenshots/golden/<name>.png`; `HEXACAL_UPDATE_GOLDENS=1` rewrites it.
pub fn check(name: &str, image: &image::RgbaImage) {
    let path = path(name);
    if std::env::var_os("HEXACAL_UPDATE_GOLDENS").is_some() {
        hexacal::snapshot::write_png(image, &path).expect("write golden");
        return;
    }
    let expected = image::open(&path)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e} (run with HEXACAL_UPDATE_GOLDENS=1 to create it)",
                path.display()
            )
        })
        .to_rgba8();
    if !matches(image, &expected) {
        let actual = path.with_extension("actual.png");
        let _ = hexacal::snapshot::write_png(image, &actual);
        panic!(
            "{name}: {:.3} % of pixels differ from {} (tolerance {:.3} %); the render is in {}",
            100.0 * differing_fraction(image, &expected),
            path.display(),
            100.0 * PIXEL_FRACTION,
            actual.display()
        );
    }
}
