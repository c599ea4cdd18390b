//! `tangent scene view DIR`: one self-contained HTML file that plays a run in WebGL,
//! with no server and no network (everything inlined).
//!
//! The frames travel quantised and compressed: positions as 16-bit fractions of the
//! run's bounding box, every other column (and the speed) as 8-bit fractions of its
//! range, each frame stored as its difference from the frame before (smooth motion
//! makes small numbers), 16-bit values split into low and high byte planes, and groups
//! of frames deflated and base64-encoded into their own `<script>` blocks. The page
//! decodes each block as the browser's parser reaches it (`DecompressionStream`), so
//! the first frames play while the rest of a large file is still loading.

use crate::output;
use crate::Outcome;
use base64::Engine as _;
use clap::Args;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

/// Arguments of `tangent scene view`.
#[derive(Args)]
pub struct ViewArgs {
    /// A run directory written by `tangent scene run` (particles.csv, render.json).
    pub dir: PathBuf,
    /// Where to write the page (default: DIR/view.html).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The columns the page can colour by (default: every column of particles.csv and
    /// the speed; `colour` is the scene's r, g, b). Each costs a byte a particle a frame.
    #[arg(long, value_delimiter = ',')]
    pub columns: Option<Vec<String>>,
}

/// The scene's drawing settings as `render.json` holds them.
pub fn render_json(sc: &particles::scene::Scene) -> serde_json::Value {
    use particles::view::View;
    let r = &sc.render;
    let view = match &r.view {
        View::Front => serde_json::json!({"kind": "front"}),
        View::Top => serde_json::json!({"kind": "top"}),
        View::Side => serde_json::json!({"kind": "side"}),
        View::Perspective {
            eye,
            target,
            fov_degrees,
        } => {
            serde_json::json!({"kind": "perspective", "eye": eye, "target": target, "fov_degrees": fov_degrees})
        }
    };
    serde_json::json!({
        "fps": sc.fps,
        "view": view,
        "point_size": r.point_size,
        "resolution": [r.size.0, r.size.1],
        "trail": r.trail,
        "heading": r.heading,
        "links": r.links.iter().map(|&(a, b)| [a, b]).collect::<Vec<_>>(),
    })
}

const TEMPLATE: &str = include_str!("viewer.html");

/// Particle-frames per compressed block: a few megabytes of quantised values.
const BLOCK: usize = 1 << 18;

/// What the first pass over particles.csv learns.
struct Survey {
    columns: Vec<String>,
    times: Vec<f64>,
    counts: Vec<usize>,
    lo: [f64; 3],
    hi: [f64; 3],
    /// Per colour column (every column but frame, t, x, y, z; then speed): range.
    ranges: Vec<(f64, f64)>,
    /// Whether every frame holds the same ids in the same order (trails by index).
    stable: bool,
    /// The colour columns (name, index into a row; speed last).
    cols: Vec<(String, usize)>,
}

fn bad(dir: &Path, m: impl std::fmt::Display) -> Outcome {
    Outcome::BadInput(format!("{}: {m}", dir.display()))
}

/// A CSV's header and its rows of numbers, read one by one.
type Rows = (
    Vec<String>,
    Box<dyn Iterator<Item = Result<Vec<f64>, String>>>,
);

fn rows(path: &Path) -> Result<Rows, String> {
    let f = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = std::io::BufReader::new(f).lines();
    let header = match lines.next() {
        Some(Ok(h)) => h.split(',').map(String::from).collect::<Vec<_>>(),
        _ => return Err(format!("{}: empty", path.display())),
    };
    let want = header.len();
    let name = path.display().to_string();
    let it = lines.enumerate().map(move |(k, l)| {
        let l = l.map_err(|e| format!("{name}: {e}"))?;
        let v: Result<Vec<f64>, _> = l.split(',').map(str::parse::<f64>).collect();
        match v {
            Ok(v) if v.len() == want => Ok(v),
            _ => Err(format!("{name} line {}: not {want} numbers", k + 2)),
        }
    });
    Ok((header, Box::new(it)))
}

/// Colour columns: indices into a row, and "speed" (usize::MAX) last; only those in
/// `keep` when given ("colour" keeps r, g and b).
fn colour_columns(
    columns: &[String], keep: Option<&[String]>,
) -> Result<Vec<(String, usize)>, String> {
    let mut c: Vec<(String, usize)> = columns
        .iter()
        .enumerate()
        .filter(|(_, n)| !matches!(n.as_str(), "frame" | "t" | "x" | "y" | "z"))
        .map(|(i, n)| (n.clone(), i))
        .collect();
    c.push(("speed".into(), usize::MAX));
    let Some(keep) = keep else { return Ok(c) };
    let wanted = |n: &str| {
        keep.iter()
            .any(|k| k == n || (k == "colour" && ["r", "g", "b"].contains(&n)))
    };
    if let Some(k) = keep
        .iter()
        .find(|k| *k != "colour" && !c.iter().any(|(n, _)| n == *k))
    {
        let names: Vec<&str> = c
            .iter()
            .map(|(n, _)| n.as_str())
            .filter(|n| !["r", "g", "b"].contains(n))
            .collect();
        let colour = if columns.iter().any(|n| n == "r") {
            ", colour"
        } else {
            ""
        };
        return Err(format!(
            "--columns: no column {k} in this run (it has {}{colour})",
            names.join(", ")
        ));
    }
    c.retain(|(n, _)| wanted(n));
    Ok(c)
}

fn value(row: &[f64], i: usize, v: [usize; 3]) -> f64 {
    if i == usize::MAX {
        (row[v[0]].powi(2) + row[v[1]].powi(2) + row[v[2]].powi(2)).sqrt()
    } else {
        row[i]
    }
}

fn survey(csv: &Path, diagnostics: &Path, keep: Option<&[String]>) -> Result<Survey, String> {
    // Frames and their counts from diagnostics.csv: a frame without particles has no
    // rows in particles.csv.
    let (dh, dr) = rows(diagnostics)?;
    let dcol = |n: &str| {
        dh.iter()
            .position(|c| c == n)
            .ok_or(format!("{}: no column {n}", diagnostics.display()))
    };
    let (dt, dc) = (dcol("t")?, dcol("count")?);
    let (mut times, mut counts) = (Vec::new(), Vec::new());
    for r in dr {
        let r = r?;
        times.push(r[dt]);
        counts.push(r[dc] as usize);
    }
    if counts.is_empty() {
        return Err(format!("{}: no frames", diagnostics.display()));
    }
    let (columns, it) = rows(csv)?;
    let at = |n: &str| {
        columns
            .iter()
            .position(|c| c == n)
            .ok_or(format!("{}: no column {n}", csv.display()))
    };
    let (fi, idi) = (at("frame")?, at("id")?);
    let p = [at("x")?, at("y")?, at("z")?];
    let v = [at("vx")?, at("vy")?, at("vz")?];
    let cols = colour_columns(&columns, keep)?;
    let mut s = Survey {
        cols: cols.clone(),
        times,
        counts,
        lo: [f64::INFINITY; 3],
        hi: [f64::NEG_INFINITY; 3],
        ranges: vec![(f64::INFINITY, f64::NEG_INFINITY); cols.len()],
        stable: true,
        columns: columns.clone(),
    };
    let mut seen = vec![0usize; s.counts.len()];
    let (mut first_ids, mut ids, mut current) = (Vec::new(), Vec::new(), 0usize);
    for row in it {
        let row = row?;
        let frame = row[fi] as usize;
        if frame < current || frame >= s.counts.len() {
            return Err(format!(
                "{}: frame {frame} out of order or beyond diagnostics.csv's {}",
                csv.display(),
                s.counts.len()
            ));
        }
        if frame != current {
            if current == 0 {
                first_ids = std::mem::take(&mut ids);
            } else {
                s.stable &= ids == first_ids;
                ids.clear();
            }
            // Frames skipped over were empty.
            s.stable &= (current + 1..frame).all(|f| s.counts[f] == first_ids.len());
            current = frame;
        }
        seen[frame] += 1;
        ids.push(row[idi] as u64);
        for k in 0..3 {
            let x = row[p[k]];
            if x.is_finite() && x.abs() <= particles::view::DRAWABLE {
                s.lo[k] = s.lo[k].min(x);
                s.hi[k] = s.hi[k].max(x);
            }
        }
        for (r, (name, i)) in s.ranges.iter_mut().zip(&cols) {
            let x = value(&row, *i, v);
            if ["r", "g", "b"].contains(&name.as_str()) {
                // Colour channels keep their meaning: 0 … 1.
                *r = (0.0, 1.0);
            } else if x.is_finite() {
                *r = (r.0.min(x), r.1.max(x));
            }
        }
    }
    s.stable &= ids == first_ids || current == 0;
    if let Some(f) = (0..seen.len()).find(|&f| seen[f] != s.counts[f]) {
        return Err(format!(
            "{}: frame {f} has {} rows where diagnostics.csv counts {}",
            csv.display(),
            seen[f],
            s.counts[f]
        ));
    }
    Ok(s)
}

/// A fraction of [lo, hi] in `levels` steps (NaN and values off the range clamp;
/// a flat range is 0).
fn quantise(x: f64, lo: f64, hi: f64, levels: f64) -> f64 {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) || !x.is_finite() {
        return 0.0;
    }
    ((x - lo) / (hi - lo) * levels).round().clamp(0.0, levels)
}

/// One block's bytes before compression: for each frame, x, y and z as 16-bit values
/// (65535: not drawable) in low- and high-byte planes, then each colour column as
/// bytes. A frame with the count of the one before is stored as its wrapping
/// difference from a prediction: positions from the two frames before when those have
/// the count too (2 x₋₁ − x₋₂, exact for uniform motion: what is left is the
/// acceleration), else from the frame before; columns from the frame before.
/// Predictions reach across blocks (the page decodes them in order), so only the
/// first frame and those after a change of count are stored whole.
struct Block {
    bytes: Vec<u8>,
    first: usize,
    frames: usize,
}

fn encode_frame(
    out: &mut Vec<u8>, rows: &[Vec<f64>], prev: Option<&(Vec<u16>, Vec<u8>)>,
    before: Option<&[u16]>, s: &Survey, p: [usize; 3], v: [usize; 3], cols: &[(String, usize)],
) -> (Vec<u16>, Vec<u8>) {
    let n = rows.len();
    let mut q = Vec::with_capacity(3 * n);
    for k in 0..3 {
        for r in rows {
            let x = r[p[k]];
            let drawable = r[p[0]].is_finite()
                && r[p[1]].is_finite()
                && r[p[2]].is_finite()
                && p.iter().all(|&j| r[j].abs() <= particles::view::DRAWABLE);
            q.push(if drawable {
                quantise(x, s.lo[k], s.hi[k], 65534.0) as u16
            } else {
                u16::MAX
            });
        }
    }
    let mut c = Vec::with_capacity(cols.len() * n);
    for (j, (_, i)) in cols.iter().enumerate() {
        let (lo, hi) = s.ranges[j];
        c.extend(
            rows.iter()
                .map(|r| quantise(value(r, *i, v), lo, hi, 255.0) as u8),
        );
    }
    let delta = prev.filter(|(pq, _)| pq.len() == q.len());
    let d16: Vec<u16> = match (delta, before.filter(|b| b.len() == q.len())) {
        (Some((p1, _)), Some(p2)) => q
            .iter()
            .zip(p1.iter().zip(p2))
            .map(|(a, (b, c))| a.wrapping_sub(b.wrapping_mul(2).wrapping_sub(*c)))
            .collect(),
        (Some((p1, _)), None) => q.iter().zip(p1).map(|(a, b)| a.wrapping_sub(*b)).collect(),
        (None, _) => q.clone(),
    };
    for k in 0..3 {
        let part = &d16[k * n..(k + 1) * n];
        out.extend(part.iter().map(|x| (*x & 0xff) as u8));
        out.extend(part.iter().map(|x| (*x >> 8) as u8));
    }
    match delta {
        Some((_, pc)) => out.extend(c.iter().zip(pc).map(|(a, b)| a.wrapping_sub(*b))),
        None => out.extend_from_slice(&c),
    }
    (q, c)
}

/// Writes the page for `csv` into `w`.
fn write_page(
    w: &mut impl Write, csv: &Path, s: &Survey, look: &serde_json::Value,
) -> Result<(), String> {
    let cols = &s.cols;
    let at = |n: &str| s.columns.iter().position(|c| c == n).expect("surveyed");
    let p = [at("x"), at("y"), at("z")];
    let v = [at("vx"), at("vy"), at("vz")];
    let (lo, hi) = if s.lo[0] <= s.hi[0] {
        (s.lo, s.hi)
    } else {
        ([-1.0; 3], [1.0; 3])
    };
    let has_colour = ["r", "g", "b"]
        .iter()
        .all(|c| s.columns.iter().any(|n| n == c));
    let meta = serde_json::json!({
        "frames": s.counts.len(),
        "times": s.times,
        "counts": s.counts,
        "bbox": [lo, hi],
        "columns": cols.iter().zip(&s.ranges).map(|((n, _), r)| serde_json::json!({
            "name": n,
            "min": if r.0.is_finite() { r.0 } else { 0.0 },
            "max": if r.1.is_finite() { r.1 } else { 0.0 },
        })).collect::<Vec<_>>(),
        "scene_colour": has_colour,
        "stable": s.stable,
        "render": look,
    });
    let io = |e: std::io::Error| e.to_string();
    let (head, tail) = TEMPLATE
        .split_once("/*META*/")
        .ok_or("viewer template without its /*META*/ mark")?;
    // JSON inside <script>: "</" must not end the element.
    let meta = meta.to_string().replace("</", "<\\/");
    w.write_all(head.as_bytes()).map_err(io)?;
    w.write_all(meta.as_bytes()).map_err(io)?;
    w.write_all(tail.as_bytes()).map_err(io)?;
    let (_, it) = rows(csv)?;
    let mut frame_rows: Vec<Vec<f64>> = Vec::new();
    let mut block = Block {
        bytes: Vec::new(),
        first: 0,
        frames: 0,
    };
    let mut prev: Option<(Vec<u16>, Vec<u8>)> = None;
    let mut before: Option<Vec<u16>> = None;
    let mut in_block = 0usize;
    let mut k = 0usize;
    let flush = |b: &mut Block, w: &mut dyn Write, k: &mut usize| -> Result<(), String> {
        if b.frames == 0 {
            return Ok(());
        }
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::new(6));
        z.write_all(&b.bytes).map_err(io)?;
        let packed = z.finish().map_err(io)?;
        let text = base64::engine::general_purpose::STANDARD.encode(&packed);
        write!(
            w,
            "<script type=\"application/octet-stream\" id=\"block{k}\" data-first=\"{}\" data-frames=\"{}\">{text}</script>\n<script>tangent.block({k})</script>\n",
            b.first, b.frames
        )
        .map_err(io)?;
        *k += 1;
        b.bytes.clear();
        b.first += b.frames;
        b.frames = 0;
        Ok(())
    };
    let finish_frame = |rows: &[Vec<f64>],
                        b: &mut Block,
                        prev: &mut Option<(Vec<u16>, Vec<u8>)>,
                        before: &mut Option<Vec<u16>>,
                        in_block: &mut usize| {
        // The frame before the one before predicts only with the frame before.
        let two_back = prev.as_ref().and(before.as_deref());
        let got = encode_frame(&mut b.bytes, rows, prev.as_ref(), two_back, s, p, v, cols);
        *before = prev.take().map(|(q, _)| q);
        *prev = Some(got);
        b.frames += 1;
        *in_block += rows.len().max(1);
    };
    let mut it = it.peekable();
    for frame in 0..s.counts.len() {
        frame_rows.clear();
        while let Some(Ok(r)) = it.peek() {
            if r[0] as usize != frame {
                break;
            }
            frame_rows.push(it.next().expect("peeked")?);
        }
        if let Some(Err(_)) = it.peek() {
            return Err(it.next().expect("peeked").expect_err("an error"));
        }
        finish_frame(
            &frame_rows,
            &mut block,
            &mut prev,
            &mut before,
            &mut in_block,
        );
        if in_block >= BLOCK || (frame == 0 && s.counts.len() > 1) {
            // The first frame alone in its block: it shows as soon as it arrives.
            flush(&mut block, w, &mut k)?;
            in_block = 0;
        }
    }
    flush(&mut block, w, &mut k)?;
    w.write_all(b"</body>\n</html>\n").map_err(io)
}

/// Runs `tangent scene view`.
pub fn run(a: ViewArgs) -> Result<(), Outcome> {
    let csv = a.dir.join("particles.csv");
    if !csv.is_file() {
        return Err(bad(
            &a.dir,
            "no particles.csv here: give a directory that `tangent scene run --out` wrote",
        ));
    }
    let look: serde_json::Value = match std::fs::read_to_string(a.dir.join("render.json")) {
        Ok(t) => serde_json::from_str(&t).map_err(|e| bad(&a.dir.join("render.json"), e))?,
        Err(e) => {
            return Err(bad(
                &a.dir.join("render.json"),
                format!("{e} (a run of an older tangent? run the scene again)"),
            ))
        }
    };
    let run = output::RunDir::lock(&a.dir)?;
    let s = survey(&csv, &a.dir.join("diagnostics.csv"), a.columns.as_deref())
        .map_err(Outcome::BadInput)?;
    let page = a.out.clone().unwrap_or_else(|| run.join("view.html"));
    output::publish(&page, |tmp| {
        let f = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
        let mut w = std::io::BufWriter::new(f);
        write_page(&mut w, &csv, &s, &look)?;
        w.flush().map_err(|e| e.to_string())
    })
    .map_err(Outcome::SolverFailed)?;
    eprintln!(
        "wrote {} ({} frames, up to {} particles)",
        page.display(),
        s.counts.len(),
        s.counts.iter().max().unwrap_or(&0)
    );
    Ok(())
}
