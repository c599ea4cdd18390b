//! Drawing frames: frames per second of `particles::render` at 480² and 1080² for 10³,
//! 10⁴ and 10⁵ particles (drawing alone, and drawing with GIF encoding into memory),
//! beside plotters drawing the same discs (filled circles on its bitmap backend, the
//! way frames were drawn before) and GIF's NeuQuant quantisation at speed 10 (what
//! plotters' GIF backend does for every frame); and the lj-fluid scene's simulation
//! time against the time to draw and encode its GIF. JSON in `target/render-bench.json`.
//!
//! `cargo bench -p tangent-particles --bench render [-- --quick]`

use particles::render::{Dot, Extent, GifEncoder};
use particles::view::{RenderSettings, View};
use plotters::prelude::*;
use std::time::Instant;

/// A ball of `n` particles with random velocities (speed colouring), deterministic.
fn ball(n: usize) -> Vec<Dot> {
    let mut r = particles::emit::Rng::new(11);
    (0..n)
        .map(|i| {
            let mut p = [2.0; 3];
            while p.iter().map(|v| v * v).sum::<f64>() > 1.0 {
                p = [0, 1, 2].map(|_| 2.0 * r.uniform() - 1.0);
            }
            let v = [0, 1, 2].map(|_| r.uniform() - 0.5);
            Dot {
                id: i as u64,
                pos: p,
                vel: v,
                colour: None,
                size: 1.0,
            }
        })
        .collect()
}

fn settings(size: u32) -> RenderSettings {
    RenderSettings {
        view: View::Perspective {
            eye: None,
            target: None,
            fov_degrees: 40.0,
        },
        point_size: 1.5,
        size: (size, size),
        ..RenderSettings::default()
    }
}

/// Frames a second over `frames` frames (the particles drift a little each frame).
fn fps(frames: usize, mut f: impl FnMut(usize)) -> f64 {
    f(0);
    let t = Instant::now();
    for k in 1..=frames {
        f(k);
    }
    frames as f64 / t.elapsed().as_secs_f64()
}

fn plotters_frame(buf: &mut [u8], size: u32, dots: &[Dot], camera: &particles::view::Camera) {
    let root = BitMapBackend::with_buffer(buf, (size, size)).into_drawing_area();
    root.fill(&WHITE).expect("fill");
    let half = f64::from(size) / 2.0;
    let mut order: Vec<(f64, usize)> = dots
        .iter()
        .enumerate()
        .map(|(i, d)| (camera.depth(d.pos), i))
        .collect();
    order.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, i) in order {
        if let Some((p, s)) = camera.project(dots[i].pos) {
            let at = ((half * (1.0 + p[0])) as i32, (half * (1.0 - p[1])) as i32);
            let rad = (1.5 * s * f64::from(size) / 480.0).round().max(1.0) as i32;
            root.draw(&Circle::new(at, rad, RGBColor(60, 120, 200).filled()))
                .expect("circle");
        }
    }
    root.present().expect("present");
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let mut rows = Vec::new();
    println!("frames per second (higher is better)");
    println!(
        "{:>6} {:>7} {:>10} {:>10} {:>10} {:>10} {:>9}",
        "size", "N", "draw", "draw+gif", "plotters", "neuquant", "ratio"
    );
    for size in [480u32, 1080] {
        for n in [1_000usize, 10_000, 100_000] {
            let dots = ball(n);
            let s = settings(size);
            let extent = Extent::of([&dots[..]]);
            let frames = if quick {
                3
            } else {
                (2_000_000 / n).clamp(5, 200)
            };
            let moved = |k: usize| -> Vec<Dot> {
                let dt = 0.01 * k as f64;
                dots.iter()
                    .map(|d| Dot {
                        pos: [0, 1, 2].map(|j| d.pos[j] + dt * d.vel[j]),
                        ..*d
                    })
                    .collect()
            };
            let views: Vec<Vec<Dot>> = (0..=frames).map(moved).collect();
            let mut r = extent.renderer(&s).expect("renderer");
            let draw = fps(frames, |k| {
                r.draw(&views[k], k as f64).expect("draw");
            });
            let mut r = extent.renderer(&s).expect("renderer");
            let mut g = GifEncoder::new(std::io::sink(), size, size, 30.0).expect("gif");
            let with_gif = fps(frames, |k| {
                g.push(r.draw(&views[k], k as f64).expect("draw"))
                    .expect("encode");
            });
            // The peers: plotters' filled circles (no text, no grid: less than ours
            // draws), and NeuQuant on our frame.
            let camera = particles::view::Camera::fit(&s.view, dots.iter().map(|d| &d.pos));
            let mut buf = vec![255u8; 3 * (size * size) as usize];
            let pf = if quick { 2 } else { frames.min(20) };
            let plot = fps(pf, |k| plotters_frame(&mut buf, size, &views[k], &camera));
            let img = r.draw(&views[0], 0.0).expect("draw").clone();
            let nq = fps(pf.min(5), |_| {
                std::hint::black_box(gif::Frame::from_rgb_speed(
                    size as u16,
                    size as u16,
                    &img.rgb,
                    10,
                ));
            });
            // Against plotters drawing and quantising a frame the way it did.
            let old = 1.0 / (1.0 / plot + 1.0 / nq);
            println!(
                "{:>6} {:>7} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>8.1}×",
                format!("{size}²"),
                n,
                draw,
                with_gif,
                plot,
                nq,
                with_gif / old
            );
            rows.push(format!(
                "{{\"size\": {size}, \"n\": {n}, \"draw_fps\": {draw:.2}, \"draw_gif_fps\": {with_gif:.2}, \"plotters_fps\": {plot:.2}, \"neuquant_fps\": {nq:.2}}}"
            ));
        }
    }
    // lj-fluid: simulating it against drawing its GIF.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenes/lj-fluid.toml"
    ))
    .expect("scene");
    let mut sc = particles::scene::parse(&text, None, None).expect("parses");
    let nframes = if quick {
        10
    } else {
        (sc.duration * sc.fps).round() as usize
    };
    let mut frames = Vec::with_capacity(nframes + 1);
    let grab = |sc: &particles::scene::Scene| -> Vec<Dot> {
        particles::render::dots(sc.sim.system()).collect()
    };
    let mut sim_s = 0.0;
    frames.push(grab(&sc));
    for _ in 0..nframes {
        let t = Instant::now();
        sc.sim.frame(1.0 / sc.fps).expect("finite");
        sim_s += t.elapsed().as_secs_f64();
        frames.push(grab(&sc));
    }
    let t = Instant::now();
    let mut r = Extent::of(frames.iter().map(Vec::as_slice))
        .renderer(&sc.render)
        .expect("renderer");
    let (w, h) = r.size();
    let mut g = GifEncoder::new(std::io::sink(), w, h, sc.fps).expect("gif");
    for (k, f) in frames.iter().enumerate() {
        g.push(r.draw(f, k as f64 / sc.fps).expect("draw"))
            .expect("encode");
    }
    let draw_s = t.elapsed().as_secs_f64();
    println!("lj-fluid ({} frames of {} atoms): simulating {sim_s:.2} s, drawing and encoding the GIF {draw_s:.2} s ({:.2}× the simulation)", nframes + 1, frames[0].len(), draw_s / sim_s);
    rows.push(format!("{{\"scene\": \"lj-fluid\", \"frames\": {}, \"simulate_s\": {sim_s:.3}, \"draw_gif_s\": {draw_s:.3}}}", nframes + 1));
    let json = format!("[\n  {}\n]\n", rows.join(",\n  "));
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../target/render-bench.json");
    std::fs::write(path, json).expect("write the JSON");
}
