//! What `tangent scene run` draws: GIF timing and content, PNG frames, video.

use super::*;
use image::AnimationDecoder;

fn rope_scene(dir: &std::path::Path, extra: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string("scenes/rope.toml").unwrap();
    write_file(dir, "rope.toml", &format!("{text}\n{extra}"))
}

fn frames_of(gif: &std::path::Path) -> Vec<image::Frame> {
    let dec = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(gif).unwrap(),
    ))
    .unwrap();
    dec.into_frames().collect_frames().unwrap()
}

/// Pixels that are neither paper nor grey: particles drawn in a colour.
fn coloured(f: &image::RgbaImage) -> usize {
    f.pixels()
        .filter(|p| {
            let [r, g, b, _] = p.0.map(i32::from);
            (r - g).abs().max((g - b).abs()).max((r - b).abs()) > 40
        })
        .count()
}

#[test]
fn a_gif_plays_at_the_scene_s_frame_rate_and_draws_springs_and_particles() {
    let dir = scratch("frames-gif");
    let scene = rope_scene(&dir, "");
    let (gif, out) = (dir.join("rope.gif"), dir.join("run"));
    let (code, _, err) = tangent(&[
        "scene",
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--gif",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let frames = frames_of(&gif);
    // 6 s at 30 fps: 181 frames, and the delays (3 or 4 hundredths) add up to the
    // frame times exactly: 181 frames last 181/30 s to the nearest hundredth.
    assert_eq!(frames.len(), 181);
    let total_ms: u32 = frames
        .iter()
        .map(|f| {
            let (n, d) = f.delay().numer_denom_ms();
            n / d
        })
        .sum();
    assert_eq!(total_ms, 6030);
    let f = frames[60].buffer();
    assert_eq!(f.dimensions(), (480, 480));
    // The rope's six particles are coloured discs (of 3 px radius: 28 px each at
    // least); the springs between them are checked where they are drawn
    // (particles::render's tests).
    assert!(coloured(f) > 6 * 20, "{} coloured pixels", coloured(f));
}

#[test]
fn resolution_trails_and_headings_are_drawn_as_the_scene_asks() {
    let dir = scratch("frames-render");
    let scene = rope_scene(
        &dir,
        "[render]\nresolution = [1080, 720]\ntrail = 30\nheading = true\n",
    );
    let (code, out, err) = tangent(&["scene", "check", scene.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("1080×720, trails of 30 frames, headings"),
        "{out}"
    );
    let png_dir = dir.join("big");
    let (code, _, err) = tangent(&[
        "scene",
        "run",
        scene.to_str().unwrap(),
        "--out",
        png_dir.to_str().unwrap(),
        "--png",
    ]);
    assert_eq!(code, 0, "{err}");
    let img = image::open(png_dir.join("frames/frame_00090.png"))
        .unwrap()
        .to_rgba8();
    assert_eq!(img.dimensions(), (1080, 720));
    // Refused by key: odd sizes (video encoders take pixels in pairs), absurd trails.
    for (bad, key) in [
        ("[render]\nresolution = [481, 480]\n", "render.resolution"),
        ("[render]\nresolution = [8, 8]\n", "render.resolution"),
        ("[render]\ntrail = -1\n", "render.trail"),
    ] {
        let s = write_file(
            &dir,
            "bad.toml",
            &format!("[simulation]\nduration = 1\nfps = 10\n{bad}"),
        );
        let (code, _, err) = tangent(&["scene", "check", s.to_str().unwrap()]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains(key), "{err}");
    }
}

#[test]
fn video_goes_through_ffmpeg_or_is_refused_before_the_run() {
    let dir = scratch("frames-video");
    let scene = rope_scene(&dir, "");
    let out = dir.join("run");
    let have = std::process::Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success());
    let bad = dir.join("x.avi");
    let (code, _, err) = tangent(&[
        "scene",
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--video",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains(".mp4 or .webm"), "{err}");
    let mp4 = dir.join("rope.mp4");
    let (code, _, err) = tangent(&[
        "scene",
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--video",
        mp4.to_str().unwrap(),
    ]);
    if !have {
        assert_eq!(code, 2);
        assert!(err.contains("ffmpeg"), "{err}");
        assert!(
            !out.join("particles.csv").exists(),
            "refused before the run"
        );
        return;
    }
    assert_eq!(code, 0, "{err}");
    // ffprobe counts the frames and reads the rate back: 181 frames at 30 fps.
    let probe = std::process::Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-select_streams",
            "v:0",
            "-count_frames",
            "-show_entries",
        ])
        .args([
            "stream=nb_read_frames,r_frame_rate,width,height,codec_name",
            "-of",
            "csv=p=0",
        ])
        .arg(&mp4)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&probe.stdout).trim().to_string();
    assert_eq!(said, "h264,480,480,30/1,181", "{said}");
    let first = std::fs::read(&mp4).unwrap();
    let (code, _, err) = tangent(&[
        "scene",
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--video",
        mp4.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read(&mp4).unwrap(),
        first,
        "the same run, the same bytes"
    );
}
