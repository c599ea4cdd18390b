//! What `tangent scene run` draws: GIF timing and content, PNG frames, video.

use super::*;
use image::AnimationDecoder;

/// `tangent scene run SCENE --out OUT EXTRA…`.
fn scene_run(scene: &str, out: &str, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec!["scene", "run", scene, "--out", out];
    args.extend_from_slice(extra);
    tangent(&args)
}

fn rope_scene(dir: &std::path::Path, extra: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string("scenes/rope.toml").unwrap();
    write_file(dir, "rope.toml", &format!("{text}\n{extra}"))
}

/// The rope scene run into scratch folder `name` with `--gif` and `extra`: the folder,
/// the GIF and the run directory.
fn rope_gif(
    name: &str, extra: &[&str],
) -> (std::path::PathBuf, std::path::PathBuf, std::path::PathBuf) {
    let dir = scratch(name);
    let scene = rope_scene(&dir, "");
    let (gif, out) = (dir.join("rope.gif"), dir.join("run"));
    let mut args = vec!["--gif", gif.to_str().unwrap()];
    args.extend_from_slice(extra);
    let (code, _, err) = scene_run(scene.to_str().unwrap(), out.to_str().unwrap(), &args);
    assert_eq!(code, 0, "{err}");
    (dir, gif, out)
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
    let (dir, gif, _) = rope_gif("frames-gif", &[]);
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
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn png_frames_share_the_gif_s_camera_and_colour_scale() {
    // Drawn frame by frame, each PNG would fit its own camera and speed scale (the
    // rope starts at rest: its first frame's colour bar would end at 0). Drawn from
    // the run's spool, the colour bar right of the particles is the same in every
    // frame, and a frame's pixels are the GIF's to its palette's resolution.
    let (dir, gif, out) = rope_gif("frames-png", &["--png"]);
    let png = |k: usize| {
        image::open(out.join(format!("frames/frame_{k:05}.png")))
            .unwrap()
            .to_rgb8()
    };
    let (first, last) = (png(0), png(180));
    assert_eq!(first.dimensions(), (480, 480));
    let bar = |img: &image::RgbImage| -> Vec<u8> {
        (0..480u32)
            .flat_map(|y| (400..480u32).map(move |x| (x, y)))
            .flat_map(|(x, y)| img.get_pixel(x, y).0)
            .collect()
    };
    let ink = bar(&first).iter().filter(|&&v| v < 128).count();
    assert!(ink > 200, "a colour bar with ticks: {ink} dark values");
    assert!(
        bar(&first) == bar(&last),
        "the colour bar changed between frames"
    );
    let frames = frames_of(&gif);
    let g = frames[60].buffer();
    let p = png(60);
    // The GIF's fixed palette: colours off its greys and viridis steps go to a
    // 5 × 6 × 5 cube (51 apart) through a 32³ table, so a channel may move by up to
    // about 48; a different camera would move whole discs (by up to 255).
    let (mut worst, mut total) = (0, 0u64);
    for (x, y, q) in p.enumerate_pixels() {
        let r = g.get_pixel(x, y).0;
        let d = (0..3)
            .map(|c| (i32::from(q.0[c]) - i32::from(r[c])).abs())
            .max()
            .unwrap();
        worst = worst.max(d);
        total += d as u64;
    }
    let mean = total as f64 / f64::from(480 * 480);
    assert!(
        worst <= 48 && mean < 1.0,
        "frame 60: PNG and GIF differ by {worst} at most, {mean} on average"
    );
    let _ = std::fs::remove_dir_all(dir);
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
    let (code, _, err) = scene_run(
        scene.to_str().unwrap(),
        png_dir.to_str().unwrap(),
        &["--png"],
    );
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
    let (code, _, err) = scene_run(
        scene.to_str().unwrap(),
        out.to_str().unwrap(),
        &["--video", bad.to_str().unwrap()],
    );
    assert_eq!(code, 2);
    assert!(err.contains(".mp4 or .webm"), "{err}");
    let mp4 = dir.join("rope.mp4");
    let (code, _, err) = scene_run(
        scene.to_str().unwrap(),
        out.to_str().unwrap(),
        &["--video", mp4.to_str().unwrap()],
    );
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
    let (code, _, err) = scene_run(
        scene.to_str().unwrap(),
        out.to_str().unwrap(),
        &["--video", mp4.to_str().unwrap()],
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read(&mp4).unwrap(),
        first,
        "the same run, the same bytes"
    );
}

/// The values of a VTK XML binary array: base64 of a UInt64 byte count and the data.
fn vtk_bytes(node: roxmltree::Node) -> Vec<u8> {
    use base64::Engine as _;
    assert_eq!(node.attribute("format"), Some("binary"));
    let raw = base64::engine::general_purpose::STANDARD
        .decode(node.text().unwrap().trim())
        .unwrap();
    let n = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
    assert_eq!(raw.len(), 8 + n, "the header counts the bytes that follow");
    raw[8..].to_vec()
}

fn vtk_f64(node: roxmltree::Node) -> Vec<f64> {
    assert_eq!(node.attribute("type"), Some("Float64"));
    vtk_bytes(node)
        .chunks(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn vtk_i64(node: roxmltree::Node) -> Vec<i64> {
    assert_eq!(node.attribute("type"), Some("Int64"));
    vtk_bytes(node)
        .chunks(8)
        .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// Rows of particles.csv for one frame, by column name.
fn csv_frame(csv: &str, frame: usize) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = csv.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .filter(|r| r[0] == frame as f64)
        .collect();
    (header, rows)
}

#[test]
fn vtk_and_ply_files_read_back_to_the_particle_table() {
    let dir = scratch("frames-vtk");
    for (scene, springs) in [
        ("scenes/rope.toml", 5usize),
        ("scenes/bouncing-ball.toml", 0),
    ] {
        let out = dir.join(
            scene
                .trim_start_matches("scenes/")
                .trim_end_matches(".toml"),
        );
        let (code, _, err) = scene_run(scene, out.to_str().unwrap(), &["--vtk", "--ply"]);
        assert_eq!(code, 0, "{err}");
        let csv = std::fs::read_to_string(out.join("particles.csv")).unwrap();
        let nframes = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse::<usize>().unwrap())
            .max()
            .unwrap()
            + 1;
        // The index: every frame with its time, in order.
        let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
        let doc = roxmltree::Document::parse(&pvd).unwrap();
        let root = doc.root_element();
        assert_eq!(
            (root.tag_name().name(), root.attribute("type")),
            ("VTKFile", Some("Collection"))
        );
        let sets: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("DataSet"))
            .collect();
        assert_eq!(sets.len(), nframes);
        let frame = nframes / 3;
        let (header, rows) = csv_frame(&csv, frame);
        let t: f64 = sets[frame].attribute("timestep").unwrap().parse().unwrap();
        assert_eq!(t, rows[0][1], "frame {frame}'s time");
        let file = sets[frame].attribute("file").unwrap();
        assert_eq!(file, format!("frames/frame_{frame:05}.vtu"));
        // The frame: points, every column, vertex and line cells.
        let vtu = std::fs::read_to_string(out.join(file)).unwrap();
        let doc = roxmltree::Document::parse(&vtu).unwrap();
        let root = doc.root_element();
        assert_eq!(root.attribute("type"), Some("UnstructuredGrid"));
        assert_eq!(root.attribute("header_type"), Some("UInt64"));
        let piece = doc.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
        let n = rows.len();
        assert_eq!(
            piece.attribute("NumberOfPoints"),
            Some(n.to_string().as_str())
        );
        assert_eq!(
            piece.attribute("NumberOfCells"),
            Some((n + springs).to_string().as_str())
        );
        let col = |name: &str| header.iter().position(|h| h == name).unwrap();
        let arrays: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("DataArray"))
            .collect();
        let named = |name: &str| {
            *arrays
                .iter()
                .find(|a| a.attribute("Name") == Some(name))
                .unwrap_or_else(|| panic!("no array {name}"))
        };
        let time = named("TimeValue");
        assert_eq!(time.text().unwrap().trim().parse::<f64>().unwrap(), t);
        let points = doc
            .descendants()
            .find(|n| n.has_tag_name("Points"))
            .unwrap()
            .children()
            .find(|n| n.is_element())
            .unwrap();
        let p = vtk_f64(points);
        let v = vtk_f64(named("velocity"));
        let ids = vtk_i64(named("id"));
        for (i, r) in rows.iter().enumerate() {
            for k in 0..3 {
                assert_eq!(p[3 * i + k], r[col(["x", "y", "z"][k])], "particle {i}");
                assert_eq!(v[3 * i + k], r[col(["vx", "vy", "vz"][k])], "particle {i}");
            }
            assert_eq!(ids[i] as f64, r[col("id")]);
        }
        // Every attribute column is a point array; colour also as bytes.
        for name in header.iter().skip(9) {
            if ["r", "g", "b"].contains(&name.as_str()) {
                continue;
            }
            let a = vtk_f64(named(name));
            assert_eq!(
                a,
                rows.iter().map(|r| r[col(name)]).collect::<Vec<_>>(),
                "{name}"
            );
        }
        if header.iter().any(|h| h == "r") {
            let c = vtk_bytes(named("colour"));
            for (i, r) in rows.iter().enumerate() {
                for (k, ch) in ["r", "g", "b"].iter().enumerate() {
                    assert_eq!(c[3 * i + k], (255.0 * r[col(ch)]).round() as u8);
                }
            }
        }
        let conn = vtk_i64(named("connectivity"));
        let offsets = vtk_i64(named("offsets"));
        let types = vtk_bytes(named("types"));
        assert_eq!(types.len(), n + springs);
        assert!(types[..n].iter().all(|&t| t == 1) && types[n..].iter().all(|&t| t == 3));
        assert_eq!(*offsets.last().unwrap() as usize, conn.len());
        assert_eq!(&conn[..n], (0..n as i64).collect::<Vec<_>>().as_slice());
        if springs > 0 {
            // The rope's springs join neighbours.
            let lines: Vec<(i64, i64)> = conn[n..].chunks(2).map(|c| (c[0], c[1])).collect();
            assert_eq!(lines, (0..5).map(|k| (k, k + 1)).collect::<Vec<_>>());
        }
        // PLY: the same particles, with their ids (and colour as bytes).
        let ply =
            std::fs::read_to_string(out.join(format!("frames/frame_{frame:05}.ply"))).unwrap();
        let (head, body) = ply.split_once("end_header\n").unwrap();
        let props: Vec<&str> = head
            .lines()
            .filter_map(|l| l.strip_prefix("property "))
            .map(|l| l.rsplit(' ').next().unwrap())
            .collect();
        assert_eq!(&props[..7], ["x", "y", "z", "vx", "vy", "vz", "id"]);
        assert_eq!(header.iter().any(|h| h == "r"), props.contains(&"red"));
        for (line, r) in body.lines().zip(&rows) {
            let vals: Vec<f64> = line.split(' ').map(|v| v.parse().unwrap()).collect();
            assert_eq!(vals.len(), props.len());
            for (k, name) in ["x", "y", "z", "vx", "vy", "vz"].iter().enumerate() {
                assert_eq!(vals[k] as f32, r[col(name)] as f32, "{name}");
            }
            assert_eq!(vals[6], r[col("id")]);
        }
        assert_eq!(body.lines().count(), n);
    }
}

/// The viewer page's metadata and its frames decoded as the page decodes them:
/// (meta, per frame (positions as 16-bit fractions, columns as bytes)).
type Frame = (Vec<[u16; 3]>, Vec<Vec<u8>>);
type Decoded = (serde_json::Value, Vec<Frame>);

fn decode_page(html: &str) -> Decoded {
    use base64::Engine as _;
    use std::io::Read;
    let meta_at = html
        .find("<script type=\"application/json\" id=\"meta\">")
        .unwrap();
    let rest = &html[meta_at..];
    let json = &rest[rest.find('>').unwrap() + 1..rest.find("</script>").unwrap()];
    let meta: serde_json::Value = serde_json::from_str(&json.replace("<\\/", "</")).unwrap();
    let counts: Vec<usize> = meta["counts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_u64().unwrap() as usize)
        .collect();
    let ncol = meta["columns"].as_array().unwrap().len();
    let mut frames: Vec<Frame> = Vec::new();
    let mut rest = html;
    while let Some(at) = rest.find("<script type=\"application/octet-stream\"") {
        rest = &rest[at..];
        let tag_end = rest.find('>').unwrap();
        let attr = |name: &str| -> usize {
            let tag = &rest[..tag_end];
            let i = tag.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
            tag[i..].split('"').next().unwrap().parse().unwrap()
        };
        let (first, n_frames) = (attr("data-first"), attr("data-frames"));
        assert_eq!(first, frames.len(), "blocks in order");
        let end = rest.find("</script>").unwrap();
        let packed = base64::engine::general_purpose::STANDARD
            .decode(&rest[tag_end + 1..end])
            .unwrap();
        let mut buf = Vec::new();
        flate2::read::ZlibDecoder::new(&packed[..])
            .read_to_end(&mut buf)
            .unwrap();
        let mut o = 0;
        for f in first..first + n_frames {
            let n = counts[f];
            // Predicted as the page predicts: from the frames before, across blocks.
            let prev = (f > 0)
                .then(|| frames[f - 1].clone())
                .filter(|p| p.0.len() == n);
            let before = (f > 1 && prev.is_some())
                .then(|| frames[f - 2].clone())
                .filter(|p| p.0.len() == n);
            let mut pos = vec![[0u16; 3]; n];
            for a in 0..3 {
                for i in 0..n {
                    let mut q = u16::from(buf[o + i]) | (u16::from(buf[o + n + i]) << 8);
                    match (&prev, &before) {
                        (Some(p), Some(b)) => {
                            q = q.wrapping_add(p.0[i][a].wrapping_mul(2).wrapping_sub(b.0[i][a]))
                        }
                        (Some(p), None) => q = q.wrapping_add(p.0[i][a]),
                        _ => {}
                    }
                    pos[i][a] = q;
                }
                o += 2 * n;
            }
            let mut cols = Vec::new();
            for c in 0..ncol {
                let mut col = buf[o..o + n].to_vec();
                if let Some(p) = &prev {
                    col.iter_mut()
                        .zip(&p.1[c])
                        .for_each(|(v, q)| *v = v.wrapping_add(*q));
                }
                cols.push(col);
                o += n;
            }
            frames.push((pos, cols));
        }
        assert_eq!(o, buf.len(), "a block holds its frames and nothing else");
        rest = &rest[end..];
    }
    assert_eq!(frames.len(), counts.len());
    (meta, frames)
}

#[test]
fn the_viewer_page_holds_every_frame_to_its_quantisation() {
    let dir = scratch("frames-view");
    for scene in ["scenes/rope.toml", "scenes/fountain.toml"] {
        let out = dir.join(
            scene
                .trim_start_matches("scenes/")
                .trim_end_matches(".toml"),
        );
        let (code, _, err) = tangent(&["scene", "run", scene, "--out", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let (code, _, err) = tangent(&["scene", "view", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let html = std::fs::read_to_string(out.join("view.html")).unwrap();
        assert!(
            !html.contains("http://") && !html.contains("https://"),
            "nothing from the network"
        );
        let (meta, frames) = decode_page(&html);
        let csv = std::fs::read_to_string(out.join("particles.csv")).unwrap();
        let lo: Vec<f64> = meta["bbox"][0]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let hi: Vec<f64> = meta["bbox"][1]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let cols = meta["columns"].as_array().unwrap();
        let mut worst = [0.0f64; 2];
        for (f, (pos, colv)) in frames.iter().enumerate() {
            let (header, rows) = csv_frame(&csv, f);
            assert_eq!(pos.len(), rows.len(), "frame {f}");
            let at = |n: &str| header.iter().position(|h| h == n).unwrap();
            for (i, r) in rows.iter().enumerate() {
                for k in 0..3 {
                    let x = lo[k] + f64::from(pos[i][k]) / 65534.0 * (hi[k] - lo[k]);
                    let err = (x - r[at(["x", "y", "z"][k])]).abs() / (hi[k] - lo[k]).max(1e-300);
                    worst[0] = worst[0].max(err);
                }
                for (c, col) in cols.iter().enumerate() {
                    let name = col["name"].as_str().unwrap();
                    let want = if name == "speed" {
                        (r[at("vx")].powi(2) + r[at("vy")].powi(2) + r[at("vz")].powi(2)).sqrt()
                    } else {
                        r[at(name)]
                    };
                    let (a, b) = (col["min"].as_f64().unwrap(), col["max"].as_f64().unwrap());
                    if b > a {
                        let got = a + f64::from(colv[c][i]) / 255.0 * (b - a);
                        worst[1] = worst[1].max((got - want).abs() / (b - a));
                    }
                }
            }
        }
        // Half a step of each quantisation: 1/65534 of the box, 1/255 of a range.
        assert!(
            worst[0] <= 0.5 / 65534.0 + 1e-12,
            "{scene}: positions off by {:e} of the box",
            worst[0]
        );
        assert!(
            worst[1] <= 0.5 / 255.0 + 1e-12,
            "{scene}: columns off by {:e} of their range",
            worst[1]
        );
        assert_eq!(
            meta["stable"],
            serde_json::json!(scene.contains("rope")),
            "{scene}: ids the same in every frame"
        );
        let links = meta["render"]["links"].as_array().unwrap().len();
        assert_eq!(links, if scene.contains("rope") { 5 } else { 0 });
    }
    // Fewer columns: only those (and a column the run lacks refused by name).
    let rope = dir.join("rope");
    let (code, _, err) = tangent(&[
        "scene",
        "view",
        rope.to_str().unwrap(),
        "--columns",
        "speed",
    ]);
    assert_eq!(code, 0, "{err}");
    let (meta, _) = decode_page(&std::fs::read_to_string(rope.join("view.html")).unwrap());
    assert_eq!(meta["columns"].as_array().unwrap().len(), 1);
    let (code, _, err) = tangent(&[
        "scene",
        "view",
        rope.to_str().unwrap(),
        "--columns",
        "speed,age",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("no column age in this run (it has id, vx, vy, vz, pinned, speed)"),
        "{err}"
    );
    // Not a run directory: refused by name.
    let (code, _, err) = tangent(&["scene", "view", dir.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("no particles.csv"), "{err}");
}
