//! Box colliders, field forces, kill-on-contact with exact contact times, size ramps,
//! pinned particles, procedural particles and the scene errors of each.

use ode::Method;
use particles::collide::{Collider, OnHit, Shape};
use particles::forces::{Field, Gravity, Spring};
use particles::scene;
use particles::{Contacts, ParticleSystem, Simulation};

fn m(name: &str) -> Method {
    Method::by_name(name).unwrap()
}

#[test]
fn a_box_is_a_signed_distance_with_its_gradient() {
    let b = Shape::Box {
        center: [1.0, 0.0, 0.0],
        half: [1.0, 2.0, 3.0],
        inside: false,
    };
    // Outside a face, an edge and a corner; inside, the nearest face.
    assert!((b.h([3.5, 0.0, 0.0]) - 1.5).abs() < 1e-15);
    assert!((b.h([3.0, 3.0, 0.0]) - 2f64.sqrt()).abs() < 1e-15);
    assert!((b.h([1.0, 0.0, -1.0]) + 1.0).abs() < 1e-15);
    assert_eq!(b.grad([1.0, 0.0, -2.5]), [0.0, 0.0, -1.0]);
    let g = b.grad([3.0, 3.0, 0.0]);
    assert!((g[0] - 0.5f64.sqrt()).abs() < 1e-15 && (g[1] - 0.5f64.sqrt()).abs() < 1e-15);
    let c = Shape::Box {
        center: [0.0; 3],
        half: [1.0; 3],
        inside: true,
    };
    assert!((c.h([0.5, 0.0, 0.0]) - 0.5).abs() < 1e-15);
    assert_eq!(c.grad([0.5, 0.0, 0.0]), [-1.0, 0.0, 0.0]);
}

#[test]
fn particles_rest_on_a_box_and_stay_inside_a_box_container() {
    // Dropped onto a solid box whose top is at y = 1: comes to rest on it.
    let mut sys = ParticleSystem::new(vec![
        0.3, 3.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 4.0, 3.0, -2.0,
    ]);
    sys.add_force(Gravity {
        g: [0.0, -9.81, 0.0],
    });
    let mut sim = Simulation::new(sys, m("symplectic-euler"), 1.0 / 240.0).unwrap();
    let solid = Shape::Box {
        center: [0.0, 0.0, 0.0],
        half: [1.0, 1.0, 1.0],
        inside: false,
    };
    let cage = Shape::Box {
        center: [0.0, 1.0, 0.0],
        half: [3.0, 3.0, 3.0],
        inside: true,
    };
    for s in [solid, cage.clone()] {
        sim.add_collider(Collider {
            shape: s,
            restitution: 0.5,
            friction: 0.3,
            on_hit: OnHit::Bounce,
            rest_speed: 1e-3,
        });
    }
    for _ in 0..600 {
        sim.frame(1.0 / 60.0).unwrap();
    }
    let st = sim.system().state();
    assert!(
        (st[1] - 1.0).abs() < 1e-9,
        "resting on the box top: y = {}",
        st[1]
    );
    assert!(st[3..6].iter().all(|v| v.abs() < 1e-9), "{:?}", &st[..6]);
    // The second particle bounced around inside the cage and never left it.
    assert!(cage.h([st[6], st[7], st[8]]) >= -1e-12);
}

#[test]
fn a_constant_field_force_gives_uniform_acceleration() {
    // F = (2, 0, 0) on a particle of mass 4: x = ½ (F/m) t².
    let mut sys = ParticleSystem::new(vec![0.0; 6]).with_mass(particles::Mass::Uniform(4.0));
    sys.add_force(Field {
        f: Box::new(|_t, _p| [2.0, 0.0, 0.0]),
        acceleration: false,
    });
    let mut sim = Simulation::new(sys, m("velocity-verlet"), 0.01).unwrap();
    for _ in 0..30 {
        sim.frame(0.1).unwrap();
    }
    let x = sim.system().state()[0];
    assert!((x - 0.5 * 0.5 * 9.0).abs() < 1e-12, "x = {x}");
}

#[test]
fn a_spring_whose_end_dies_breaks_and_the_others_follow_their_particles() {
    // Three unit masses in a row: a weak spring 0–1 (k = 1e-6) and a spring 1–2 with
    // k = 1 and rest length 0.5, stretched to 1. Particle 0 is shot out of the bounds
    // along −x and dies at the end of the first frame; spring 0–1 breaks, and spring
    // 1–2 now joins particles 0 and 1 of the shrunk state. Their separation is the
    // two-body oscillation 0.5 + 0.5 cos(√(2k) t). Before, the stale index ran past
    // the state and the next frame panicked.
    let mut sys = ParticleSystem::new(vec![
        0.0, 0.0, 0.0, -50.0, 0.0, 0.0, //
        1.0, 0.0, 0.0, 0.0, 0.0, 0.0, //
        2.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ]);
    for (a, b, k, rest) in [(0, 1, 1e-6, 1.0), (1, 2, 1.0, 0.5)] {
        sys.add_force(Spring::new(a, b, k, rest, 0.0).unwrap());
    }
    let mut sim = Simulation::new(sys, m("velocity-verlet"), 0.001)
        .unwrap()
        .bounds([-3.0; 3], [3.0; 3])
        .unwrap();
    for _ in 0..10 {
        sim.frame(0.1).unwrap();
    }
    let sys = sim.system();
    assert_eq!(sys.len(), 2);
    assert_eq!(sys.force_names(), vec!["spring"]);
    let x = sys.state();
    let exact = 0.5 + 0.5 * (2f64.sqrt() * 1.0).cos();
    // Velocity Verlet's phase error at h = 1e-3 is ~1e-7; the weak spring's pull while
    // particle 0 was inside moved particle 1 by ~1e-8.
    assert!(
        ((x[6] - x[0]) - exact).abs() < 1e-6,
        "{} vs {exact}",
        x[6] - x[0]
    );
}

#[test]
fn a_simulation_refuses_systems_its_frames_would_trip_over() {
    use particles::{Mass, ParticleError};
    let start = |sys: ParticleSystem| Simulation::new(sys, m("velocity-verlet"), 0.01).err();
    // Seven numbers are not whole particles.
    let e = start(ParticleSystem::new(vec![0.0; 7])).expect("7 numbers accepted");
    assert!(
        matches!(
            e,
            ParticleError::Invalid {
                what: "state length",
                ..
            }
        ),
        "{e}"
    );
    // Two particles, three masses; then a zero and a NaN mass.
    let two = || ParticleSystem::new(vec![0.0; 12]);
    let e = start(two().with_mass(Mass::PerParticle(vec![1.0; 3]))).expect("3 masses");
    assert!(
        matches!(
            e,
            ParticleError::DimensionMismatch {
                expected: 2,
                found: 3,
                ..
            }
        ),
        "{e}"
    );
    for bad in [0.0, f64::NAN] {
        let e = start(two().with_mass(Mass::PerParticle(vec![1.0, bad]))).expect("bad mass");
        assert!(
            matches!(e, ParticleError::Invalid { what: "mass", .. }),
            "{e}"
        );
    }
    // A spring to particle 2 of two.
    let mut sys = two();
    sys.add_force(Spring::new(0, 2, 1.0, 1.0, 0.0).unwrap());
    let e = start(sys).expect("spring to a missing particle");
    assert_eq!(
        e,
        ParticleError::invalid("spring", "names particle 2, beyond the 2 of the state")
    );
    // The same spring added after the simulation was made: the next frame refuses it
    // (it used to index out of bounds), and the state is left as it was.
    let mut sim = Simulation::new(two(), m("velocity-verlet"), 0.01).unwrap();
    sim.system_mut()
        .add_force(Spring::new(1, 5, 1.0, 1.0, 0.0).unwrap());
    let e = sim.frame(0.1).expect_err("spring to a missing particle");
    assert_eq!(
        e,
        ParticleError::invalid("spring", "names particle 5, beyond the 2 of the state")
    );
    assert_eq!(sim.t(), 0.0);
}

#[test]
fn kill_on_contact_with_exact_contact_times_removes_the_particle() {
    // Two particles fall from 1 m and 4 m: the first touches at t = 0.4515 s, the
    // second at 0.9031 s; a kill plane removes each in the frame it touches.
    let mut sys = ParticleSystem::new(vec![
        0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 4.0, 0.0, 0.0, 0.0, 0.0,
    ]);
    sys.add_force(Gravity {
        g: [0.0, -9.81, 0.0],
    });
    let mut sim = Simulation::new(sys, m("velocity-verlet"), 0.01)
        .unwrap()
        .contacts(Contacts::Exact);
    let mut c = Collider::plane([0.0; 3], [0.0, 1.0, 0.0], 0.5, 0.0).unwrap();
    c.on_hit = OnHit::Kill;
    sim.add_collider(c);
    let mut alive = Vec::new();
    for k in 0..20 {
        sim.frame(0.05).unwrap();
        alive.push(sim.system().len());
        if k == 9 {
            // The survivor keeps its id.
            assert_eq!(sim.system().id(0), 1);
        }
    }
    // Frames end at 0.05 k: the first dies in the frame ending at 0.5 s (k = 10),
    // the second in the one ending at 0.95 s.
    assert_eq!(&alive[..9], &[2; 9]);
    assert_eq!(alive[9], 1);
    assert_eq!(alive[17], 1);
    assert_eq!(alive[18], 0);
    assert_eq!(sim.hits(), 2);
}

#[test]
fn pinned_particles_hold_still_while_springs_pull_them() {
    let text = r#"
[simulation]
duration = 1.0
fps = 10
substeps = 10
[[particle]]
position = [0, 0, 0]
pinned = true
[[particle]]
position = [1, 0, 0]
[[force]]
kind = "gravity"
g = [0, -9.81, 0]
[[force]]
kind = "spring"
a = 0
b = 1
k = 50
rest = 1
"#;
    let mut sc = scene::parse(text, None, None).unwrap();
    assert!(sc.sim.system().columns().contains(&"pinned"));
    for _ in 0..10 {
        sc.sim.frame(0.1).unwrap();
    }
    let st = sc.sim.system().state();
    assert_eq!(&st[..6], &[0.0; 6]);
    assert!(st[7] < -0.5, "the free end swings down: y = {}", st[7]);
}

#[test]
fn size_and_colour_ramp_over_life_and_only_exist_when_declared() {
    let text = r#"
[simulation]
duration = 1.0
fps = 10
substeps = 1
integrator = "symplectic-euler"
[[emitter]]
rate = 0
bursts = [[0.0, 5]]
lifetime = 2.0
size = 1.0
size_end = 3.0
"#;
    let mut sc = scene::parse(text, None, None).unwrap();
    assert_eq!(
        sc.sim.system().columns(),
        vec!["id", "age", "lifetime", "size"]
    );
    for _ in 0..10 {
        sc.sim.frame(0.1).unwrap();
    }
    let s = sc.sim.system();
    assert_eq!(s.len(), 5);
    // Age 1 s of a 2 s life: halfway from 1 to 3.
    for i in 0..5 {
        assert!((s.size(i).unwrap() - 2.0).abs() < 1e-12, "{:?}", s.size(i));
    }
}

#[test]
fn procedural_particles_follow_their_formula_and_its_derivative() {
    let text = r#"
[simulation]
duration = 1.0
fps = 10
[[particle]]
position = [0, 0, 0]
[[procedural]]
position = ["1", "3 * abs(sin(2 * t + 0.5)) * exp(-0.3 * t)", "t^2"]
"#;
    let sc = scene::parse(text, None, None).unwrap();
    let p = &sc.procedural[0];
    assert_eq!(p.id, 1);
    let t: f64 = 0.7;
    let q = p.state(t);
    let y = 3.0 * (2.0 * t + 0.5).sin().abs() * (-0.3 * t).exp();
    assert!((q[1] - y).abs() < 1e-14);
    let dy = 3.0 * (2.0 * t + 0.5).sin().signum() * 2.0 * (2.0 * t + 0.5).cos() * (-0.3 * t).exp()
        - 0.3 * y;
    assert!((q[4] - dy).abs() < 1e-12, "{} vs {dy}", q[4]);
    assert_eq!((q[0], q[3]), (1.0, 0.0));
    assert!((q[2] - t * t).abs() < 1e-15 && (q[5] - 2.0 * t).abs() < 1e-14);
}

#[test]
fn the_particle_budget_counts_every_source_and_can_be_raised() {
    // 2 explicit + 4·2·2·2 lattice sites + an emitter's 100/s over a 1 s life plus one
    // frame's births (10) and a burst of 50, plus one for the rounding carry: 195.
    let body = "[[particle]]\nposition = [0, 0, 0]\n[[particle]]\nposition = [1, 0, 0]\n\
                [[lattice]]\ncells = [2, 2, 2]\ndensity = 0.8\n\
                [[emitter]]\nrate = 100\nlifetime = 1\nbursts = [[0.5, 50]]\n";
    let with =
        |max: usize| format!("[simulation]\nduration = 5\nfps = 10\nmax_particles = {max}\n{body}");
    let e = scene::parse(&with(194), None, None)
        .err()
        .expect("194 < 195 accepted");
    assert!(e.message.contains("1.950e2"), "{}", e.message);
    assert!(scene::parse(&with(195), None, None).is_ok());
    // Lifetime = inf is "forever" (the default): the bound is then rate × (duration +
    // one frame) + 1 = 211.
    let forever = "[simulation]\nduration = 2\nfps = 10\nmax_particles = 211\n\
                   [[emitter]]\nrate = 100\nlifetime = inf\n";
    assert!(scene::parse(forever, None, None).is_ok());
    assert!(scene::parse(&forever.replace("211", "210"), None, None).is_err());
    // A lattice too large for the default budget is refused before it is built
    // (4e12 sites used to abort on allocation), pointing at the lattice.
    let huge = "[simulation]\nduration = 1\nfps = 10\n\
                [[lattice]]\ncells = [10000, 10000, 10000]\ndensity = 0.8\n";
    let e = scene::parse(huge, None, None)
        .err()
        .expect("4e12 sites accepted");
    assert!(
        e.message.contains("line 5, key 'lattice.cells'")
            && e.message.contains("lattice 1 alone up to 4.000e12"),
        "{}",
        e.message
    );
}

#[test]
fn new_keys_report_their_errors_with_key_and_line() {
    let base = "[simulation]\nduration = 1\nfps = 10\n";
    let cases = [
        (
            "[[force]]\nkind = \"field\"\nfx = \"2 * (x\"\n",
            "force.fx",
            6,
        ),
        (
            "[[collider]]\nkind = \"box\"\nsize = [1, 0, 1]\n",
            "collider.size",
            6,
        ),
        ("[render]\nview = \"fisheye\"\n", "render.view", 5),
        ("[render]\npoint_size = -1\n", "render.point_size", 5),
        ("[[emitter]]\nrate = 1\nsize = 0\n", "emitter.size", 6),
        (
            "[[procedural]]\nposition = [\"t\", \"q\", \"0\"]\n",
            "procedural.position[1]",
            5,
        ),
        // TOML's nan and inf: named where written, even across lines of an array,
        // and not mistaken inside strings or comments.
        (
            "[[particle]] # inf\nposition = [0, 0, 0] # nan\nvelocity = [\n  1,\n  -inf, 0]\n",
            "particle.velocity",
            8,
        ),
        (
            "[[force]]\nkind = \"gravity\"\ng = [0, nan, 0]\n",
            "force.g",
            6,
        ),
        // A multi-line string whose line ends in a backslash still counts that line.
        (
            "[[procedural]]\nposition = [\"\"\"t + \\\n 1\"\"\", \"0\", \"0\"]\ncolour = [nan, 0, 0]\n",
            "procedural.colour",
            7,
        ),
        (
            "[[emitter]]\nshape = \"inf\"\nrate = 1\n",
            "unknown shape 'inf'",
            5,
        ),
        (
            "[[emitter]]\nrate = 1\nlifetime = nan\n",
            "emitter.lifetime",
            6,
        ),
        (
            "[[emitter]]\nrate = 1\ndirection = [0, 0, 0]\n",
            "emitter.direction",
            6,
        ),
        (
            "[[particle]]\nposition = [0, 0, 0]\n[[collider]]\nkind = \"sphere\"\nradius = -1\n",
            "collider.radius",
            8,
        ),
        // 1e12 per second would fill the memory in the first frame; 1e-9 s lifetimes
        // do not help, since a frame's births exist before any dies.
        (
            "[[emitter]]\nrate = 1e12\nlifetime = 1e-9\n",
            "emitter.rate",
            5,
        ),
        ("max_particles = 0\n", "simulation.max_particles", 4),
    ];
    for (extra, key, line) in cases {
        let e = scene::parse(&format!("{base}{extra}"), None, None)
            .err()
            .unwrap_or_else(|| panic!("{key}: accepted"));
        assert!(e.message.contains(key), "{key}: {}", e.message);
        assert!(
            e.message.contains(&format!("line {line}")),
            "{key}: {}",
            e.message
        );
    }
}

#[test]
fn directions_of_any_finite_length_are_normalised() {
    // A plane normal, a vortex axis and an emitter direction of length 1e200 or 1e-300
    // mean the same as length 1; the squared length used to overflow to inf (a zero
    // normal, so the ball fell through) or underflow to 0 (refused as zero).
    let scene = |n: f64| {
        format!(
            "[simulation]\nduration = 1\nfps = 10\n\
             [[particle]]\nposition = [0, 1, 0]\nvelocity = [0, -3, 0]\n\
             [[collider]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, {n:e}, 0]\n\
             [[force]]\nkind = \"vortex\"\naxis = [0, {n:e}, 0]\nstrength = 0.5\n\
             [[emitter]]\nrate = 10\nlifetime = 0.5\ndirection = [{n:e}, 0, 0]\n"
        )
    };
    let run = |n: f64| {
        let mut sc = scene::parse(&scene(n), None, None).unwrap();
        for _ in 0..10 {
            sc.sim.frame(0.1).unwrap();
        }
        sc.sim.system().state().to_vec()
    };
    let one = run(1.0);
    // The ball (first particle) bounced: it is above the plane, moving up or resting.
    assert!(one[1] >= 0.0, "y = {}", one[1]);
    for n in [1e200, 1e-300] {
        assert_eq!(run(n), one, "length {n:e}");
    }
}

#[test]
fn colliders_and_emitters_built_in_code_get_the_checks_a_scene_gets() {
    use particles::collide::Collider;
    use particles::emit::Emitter;
    use particles::ParticleError;
    let zero = Collider::plane([0.0; 3], [0.0; 3], 0.5, 0.0);
    assert_eq!(
        zero,
        Err(ParticleError::invalid(
            "collider normal",
            "must not be zero"
        ))
    );
    // The normal is normalised.
    let Ok(p) = Collider::plane([0.0; 3], [0.0, 2.0, 0.0], 0.5, 0.0) else {
        panic!("a plane with normal (0, 2, 0)")
    };
    assert_eq!(p.h([0.0, 3.0, 0.0]), 3.0);
    assert_eq!(
        Collider::sphere([0.0; 3], -1.0, false, 0.5, 0.0).err(),
        Some(ParticleError::invalid(
            "collider radius",
            "must be > 0 (got -1)"
        ))
    );
    assert!(Collider::cuboid([0.0; 3], [1.0, 0.0, 1.0], true, 0.5, 0.0).is_err());
    // A bounce that adds energy, or friction that pushes, is refused for every shape.
    for (e, mu, what) in [
        (10.0, 0.0, "collider restitution"),
        (-0.1, 0.0, "collider restitution"),
        (f64::NAN, 0.0, "collider restitution"),
        (0.5, -1.0, "collider friction"),
        (0.5, f64::INFINITY, "collider friction"),
    ] {
        for c in [
            Collider::plane([0.0; 3], [0.0, 1.0, 0.0], e, mu),
            Collider::sphere([0.0; 3], 1.0, false, e, mu),
            Collider::cuboid([0.0; 3], [1.0; 3], true, e, mu),
        ] {
            assert!(
                matches!(&c, Err(ParticleError::Invalid { what: w, .. }) if *w == what),
                "ε = {e}, μ = {mu}: {c:?}"
            );
        }
    }
    let mut sim = Simulation::new(ParticleSystem::new(Vec::new()), m("symplectic-euler"), 0.1)
        .expect("an empty system");
    let nowhere = Emitter::point([0.0; 3], 10.0, 1.0, [0.0; 3], 1.0);
    assert_eq!(
        sim.add_emitter(nowhere),
        Err(ParticleError::invalid(
            "emitter direction",
            "must not be zero"
        ))
    );
    let dead = Emitter::point([0.0; 3], 10.0, 1.0, [0.0, 1.0, 0.0], 0.0);
    assert_eq!(
        sim.add_emitter(dead).map_err(|e| e.to_string()),
        Err("emitter lifetime: must be > 0 (got 0)".to_string())
    );
    // Nothing was added: a frame emits nothing.
    sim.frame(0.1).expect("a frame of an empty simulation");
    assert_eq!(sim.system().len(), 0);
    // Inverted, empty or NaN bounds would kill every particle at once: refused.
    for (lo, hi) in [
        ([0.0; 3], [1.0, -1.0, 1.0]),
        ([0.0; 3], [0.0; 3]),
        ([f64::NAN; 3], [1.0; 3]),
    ] {
        let sim = Simulation::new(ParticleSystem::new(Vec::new()), m("symplectic-euler"), 0.1);
        assert!(
            matches!(
                sim.unwrap().bounds(lo, hi),
                Err(ParticleError::Invalid { what: "bounds", .. })
            ),
            "{lo:?} .. {hi:?}"
        );
    }
    // A frame interval that is not a finite non-negative number is refused.
    assert!(matches!(
        sim.frame(-1.0),
        Err(ParticleError::Invalid {
            what: "frame interval dt",
            ..
        })
    ));
}

#[test]
fn implicit_methods_run_a_spring_chain_on_its_sparse_jacobian() {
    // 40 particles (240 unknowns, past the dense limit of 32 particles): the implicit
    // methods factor the chain's pattern (each particle's block, each spring's pair),
    // never a dense 240² matrix, and agree with tight dopri5 to 1e-6 after 0.5 s.
    let chain = || {
        let n = 40;
        let state = (0..n)
            .flat_map(|i| [0.1 * i as f64, 0.0, 0.0, 0.0, 0.0, 0.0])
            .collect();
        let mut sys = ParticleSystem::new(state);
        sys.add_force(Gravity {
            g: [0.0, -9.81, 0.0],
        });
        for i in 0..n - 1 {
            sys.add_force(Spring::new(i, i + 1, 2000.0, 0.1, 1.0).unwrap());
        }
        sys.pin(0);
        sys
    };
    let run = |method: &str, rtol: f64| {
        let m = ode::Method::by_name(method).unwrap();
        let mut sim = Simulation::new(chain(), m, 1e-3)
            .unwrap()
            .with_tolerances(rtol, rtol * 1e-2);
        for _ in 0..10 {
            sim.frame(0.05).unwrap();
        }
        sim.system().state().to_vec()
    };
    let reference = run("dopri5", 1e-11);
    for method in ["radau5", "bdf", "sdirk4"] {
        let y = run(method, 1e-8);
        let err = y
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-6, "{method}: {err:e}");
    }
}
