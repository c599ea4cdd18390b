//! Pulls frames out of an animated GIF as PNGs, to look at what `tangent scene run
//! --gif` drew: `cargo run --release --example gif_frame -- IN.gif OUT_PREFIX 0 40 120`.

use image::AnimationDecoder;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        return Err("usage: gif_frame IN.gif OUT_PREFIX FRAME...".into());
    }
    let want: Vec<usize> = args[3..]
        .iter()
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    let dec = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(std::fs::File::open(
        &args[1],
    )?))?;
    let frames = dec.into_frames().collect_frames()?;
    println!("{}: {} frames", args[1], frames.len());
    for k in want {
        let f = frames.get(k).ok_or(format!("no frame {k}"))?;
        let out = format!("{}_{k:04}.png", args[2]);
        f.buffer().save(&out)?;
        println!("wrote {out}");
    }
    Ok(())
}
