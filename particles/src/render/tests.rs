//! The renderer's pictures: links, depth order, the colour bar, trails.
use super::*;

fn dot(id: u64, pos: [f64; 3], colour: Option<[f64; 3]>) -> Dot {
    Dot {
        id,
        pos,
        vel: [1.0, 0.0, 0.0],
        colour,
        size: 1.0,
    }
}

fn differing(a: &Image, b: &Image) -> Vec<(u32, u32)> {
    let mut v = Vec::new();
    for y in 0..a.height {
        for x in 0..a.width {
            if a.pixel(x, y) != b.pixel(x, y) {
                v.push((x, y));
            }
        }
    }
    v
}

const RED: Option<[f64; 3]> = Some([1.0, 0.0, 0.0]);
const BLUE: Option<[f64; 3]> = Some([0.0, 0.0, 1.0]);

#[test]
fn links_are_lines_between_their_particles() {
    let dots = [dot(0, [0.0, 0.0, 0.0], RED), dot(1, [4.0, 3.0, 0.0], RED)];
    let plain = RenderSettings::default();
    let linked = RenderSettings {
        links: vec![(0, 1)],
        ..plain.clone()
    };
    let e = Extent::of([&dots[..]]);
    let mut a = e.renderer(&plain).unwrap();
    let mut b = e.renderer(&linked).unwrap();
    let (ia, ib) = (
        a.draw(&dots, 0.0).unwrap().clone(),
        b.draw(&dots, 0.0).unwrap(),
    );
    let diff = differing(&ia, ib);
    let p = [0, 1].map(|i| a.layout.pixel(a.camera.project(dots[i].pos).unwrap().0));
    let len = ((p[1][0] - p[0][0]).powi(2) + (p[1][1] - p[0][1]).powi(2)).sqrt();
    // The line shows between the discs (each 3 px in radius) …
    assert!(
        diff.len() as f64 > 0.8 * (len - 6.0),
        "{} pixels for a {len:.0} px line",
        diff.len()
    );
    // … and nowhere off it.
    let (d, n) = ([p[1][0] - p[0][0], p[1][1] - p[0][1]], len);
    for &(x, y) in &diff {
        let (u, v) = (f64::from(x) + 0.5 - p[0][0], f64::from(y) + 0.5 - p[0][1]);
        let off = (u * d[1] - v * d[0]).abs() / n;
        assert!(off < 1.5, "pixel ({x}, {y}) is {off:.2} px off the line");
    }
}

#[test]
fn near_particles_cover_far_ones_and_speed_gets_a_colour_bar() {
    // Front view looks along −z: z = 1 is nearer than z = 0, whichever comes first.
    let near_last = [
        dot(0, [0.0, 0.0, 0.0], BLUE),
        dot(1, [0.0, 0.0, 1.0], RED),
        dot(2, [3.0, 3.0, 0.0], RED),
    ];
    let near_first = [near_last[1], near_last[0], near_last[2]];
    for dots in [near_last, near_first] {
        let mut r = Extent::of([&dots[..]])
            .renderer(&RenderSettings::default())
            .unwrap();
        let at = r.layout.pixel(r.camera.project([0.0, 0.0, 0.0]).unwrap().0);
        let img = r.draw(&dots, 0.0).unwrap();
        assert_eq!(img.pixel(at[0] as u32, at[1] as u32), [255, 0, 0]);
        assert!(
            r.layout.bar.is_none(),
            "every particle has a colour: no bar"
        );
    }
    let by_speed = [dot(0, [0.0, 0.0, 0.0], None), dot(1, [1.0, 1.0, 0.0], None)];
    let mut r = Extent::of([&by_speed[..]])
        .renderer(&RenderSettings::default())
        .unwrap();
    let [bx, by, bw, bh] = r.layout.bar.expect("a colour bar for speed");
    let img = r.draw(&by_speed, 0.0).unwrap();
    let (x, top, bottom) = (
        (bx + 0.5 * bw) as u32,
        (by + 1.0) as u32,
        (by + bh - 1.0) as u32,
    );
    // Fast at the top, slow at the bottom (within a row's step of the map's ends).
    let near = |a: Rgb, b: Rgb| (0..3).all(|k| (i32::from(a[k]) - i32::from(b[k])).abs() <= 6);
    assert!(
        near(img.pixel(x, top), palette::speed(1.0)),
        "{:?}",
        img.pixel(x, top)
    );
    assert!(
        near(img.pixel(x, bottom), palette::speed(0.0)),
        "{:?}",
        img.pixel(x, bottom)
    );
}

#[test]
fn a_trail_follows_its_particle_and_goes_when_it_does() {
    let s = RenderSettings {
        trail: 10,
        ..RenderSettings::default()
    };
    let path: Vec<Vec<Dot>> = (0..12)
        .map(|k| {
            vec![
                dot(7, [f64::from(k), 0.0, 0.0], RED),
                dot(8, [0.0, 5.0, 0.0], BLUE),
            ]
        })
        .collect();
    let e = Extent::of(path.iter().map(Vec::as_slice));
    let mut with = e.renderer(&s).unwrap();
    let mut without = e.renderer(&RenderSettings::default()).unwrap();
    for f in &path[..11] {
        with.draw(f, 0.0).unwrap();
        without.draw(f, 0.0).unwrap();
    }
    let a = with.draw(&path[11], 0.0).unwrap().clone();
    let b = without.draw(&path[11], 0.0).unwrap();
    let diff = differing(&a, b);
    // Ten frames of trail behind x = 11: from x = 1 to 11, about 10 world units.
    let px = |x: f64| {
        with.layout
            .pixel(with.camera.project([x, 0.0, 0.0]).unwrap().0)[0]
    };
    let (x0, x1) = (px(1.0), px(11.0));
    assert!(
        diff.len() as f64 > 0.8 * (x1 - x0 - 3.0),
        "{} trail pixels over {:.0}",
        diff.len(),
        x1 - x0
    );
    assert!(
        diff.iter().all(|&(x, _)| f64::from(x) >= x0 - 2.0),
        "the trail is 10 frames long"
    );
    // Particle 7 gone: its trail is dropped with it.
    with.draw(&[path[0][1]], 0.0).unwrap();
    assert_eq!(with.trails.len(), 1);
}
