//! The scene viewer in a real browser: headless Chromium opens the page of the fountain
//! and of the rope at `#frame=0` and `#frame=60` and screenshots it. Run by
//! `tools/viewer-test.sh` (which installs Debian's chromium when missing):
//! `cargo test --workspace --profile ci --test cli browser -- --ignored`.

use super::*;

fn chromium() -> String {
    std::env::var("TANGENT_CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into())
}

/// Screenshots `page#frame=N` at 800×600; returns the picture and what the page logged.
fn shoot(
    page: &std::path::Path, frame: usize, png: &std::path::Path,
) -> (image::RgbaImage, String) {
    let profile = png.with_extension("profile");
    let _ = std::fs::remove_dir_all(&profile);
    let out = std::process::Command::new("timeout")
        .arg("120")
        .arg(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
        ])
        .args([
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
        ])
        .args([
            "--enable-logging=stderr",
            "--v=0",
            "--hide-scrollbars",
            "--window-size=800,600",
            "--virtual-time-budget=10000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", png.display()))
        .arg(format!("file://{}#frame={frame}", page.display()))
        .output()
        .expect("chromium runs (tools/viewer-test.sh installs it)");
    let log: String = String::from_utf8_lossy(&out.stderr)
        .lines()
        .filter(|l| l.contains("CONSOLE"))
        .collect::<Vec<_>>()
        .join("\n");
    (
        image::open(png)
            .unwrap_or_else(|e| panic!("{}: {e}\n{log}", png.display()))
            .to_rgba8(),
        log,
    )
}

/// Pixels of the drawing area (without the caption, the colour bar and the controls)
/// that are not the white paper, and those of them that are the springs' grey.
fn ink(img: &image::RgbaImage) -> (f64, usize) {
    let (w, h) = img.dimensions();
    let (mut inked, mut grey, mut all) = (0usize, 0usize, 0usize);
    for y in 30..h - 45 {
        for x in 0..w - 110 {
            let [r, g, b, _] = img.get_pixel(x, y).0.map(i32::from);
            all += 1;
            if r.min(g).min(b) < 245 {
                inked += 1;
            }
            if (r - g).abs() <= 4 && (g - b).abs() <= 4 && (85..=135).contains(&r) {
                grey += 1;
            }
        }
    }
    (inked as f64 / all as f64, grey)
}

#[test]
#[ignore = "needs Chromium: tools/viewer-test.sh"]
fn browser_plays_the_fountain_and_the_rope_at_the_frame_the_url_names() {
    let dir = scratch("browser");
    // (scene, least fraction of the drawing area inked, springs drawn)
    for (scene, least, springs) in [("fountain", 0.005, false), ("rope", 0.0005, true)] {
        let out = dir.join(scene);
        let path = format!("scenes/{scene}.toml");
        let (code, _, err) = tangent(&["scene", "run", &path, "--out", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let (code, _, err) = tangent(&["scene", "view", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let page = std::fs::canonicalize(out.join("view.html")).unwrap();
        let mut shots = Vec::new();
        for frame in [0, 60] {
            let (img, log) = shoot(&page, frame, &dir.join(format!("{scene}-{frame}.png")));
            assert!(
                log.contains(&format!("tangent-viewer: frame {frame} drawn")),
                "{scene} #{frame}:\n{log}"
            );
            for bad in [
                "tangent-viewer error",
                "Uncaught",
                "WebGL: INVALID",
                "GL_INVALID",
            ] {
                assert!(!log.contains(bad), "{scene} #{frame} logged {bad}:\n{log}");
            }
            let (inked, grey) = ink(&img);
            eprintln!(
                "{scene} #frame={frame}: {:.3}% inked, {grey} spring-grey pixels",
                100.0 * inked
            );
            // The fountain's first frame is empty (no particle born yet).
            if frame == 60 || scene == "rope" {
                assert!(inked > least, "{scene} #{frame}: {inked} of the area inked");
            }
            if frame == 60 {
                assert_eq!(grey > 40, springs, "{scene}: {grey} spring-grey pixels");
            }
            shots.push(img);
        }
        let differ = shots[0]
            .pixels()
            .zip(shots[1].pixels())
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            differ > 200,
            "{scene}: frames 0 and 60 differ in {differ} pixels"
        );
    }
}
