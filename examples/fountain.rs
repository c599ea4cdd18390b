//! The fountain scene (`scenes/fountain.toml`) built in code: a disc emitter shooting up
//! in a 15° cone, gravity, a little drag, and a ground plane bouncing the drops back.
//! Run for the scene's 4 s at 30 frames per second, four substeps a frame, and checked
//! to give the same particles, to the bit, as the scene file.
//!
//! `cargo run --release --example fountain`

use particles::collide::Collider;
use particles::emit::{EmitShape, Emitter};
use particles::forces::{Drag, Gravity};
use particles::{ParticleError, ParticleSystem, Simulation};

fn fountain() -> Result<Simulation, ParticleError> {
    let mut sys = ParticleSystem::new(Vec::new());
    sys.add_force(Gravity {
        g: [0.0, -9.81, 0.0],
    });
    sys.add_force(Drag { k: 0.05 });
    let euler = ode::Method::by_name("symplectic-euler")?;
    let mut sim = Simulation::new(sys, euler, 1.0 / 30.0 / 4.0)?
        .seed(1)
        .bounds([-10.0, -1.0, -10.0], [10.0, 20.0, 10.0])?;
    sim.add_emitter(
        Emitter::point([0.0; 3], 300.0, 8.0, [0.0, 1.0, 0.0], 3.0)
            .shape(EmitShape::Disc { radius: 0.1 })
            .variance(30.0, 1.0, 0.5)
            .spread_degrees(15.0),
    )?;
    sim.add_collider(Collider::plane([0.0; 3], [0.0, 1.0, 0.0], 0.5, 0.2)?);
    Ok(sim)
}

fn main() -> Result<(), ParticleError> {
    let mut sim = fountain()?;
    for _ in 0..120 {
        sim.frame(1.0 / 30.0)?;
    }
    let text = include_str!("../scenes/fountain.toml");
    let mut scene = particles::scene::parse(text, None, None).expect("the fountain scene");
    for _ in 0..120 {
        scene.sim.frame(1.0 / 30.0)?;
    }
    let (a, b) = (sim.system(), scene.sim.system());
    println!("{} particles at t = {:.3} s", a.len(), sim.t());
    assert!(a.len() > 500, "the fountain runs: {} particles", a.len());
    assert_eq!(a.state(), b.state(), "the code and the scene file agree");
    assert!(
        a.state().chunks_exact(6).all(|p| p[1] >= -1e-9),
        "no drop below the ground"
    );
    Ok(())
}
