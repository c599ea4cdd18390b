//! Every key a scene file can be refused on, each with the line it is on and the reason
//! (`scene.rs` maps keys onto the particle API and adds line numbers to its errors).

use particles::scene;

const BASE: &str = "[simulation]\nduration = 1\nfps = 10\n";

/// (scene text, key, line, words of the reason).
fn cases() -> Vec<(String, &'static str, usize, &'static str)> {
    let b = |s: &str| format!("{BASE}{s}");
    vec![
        ("[simulation]\nduration = -1\nfps = 10\n".into(), "simulation.duration", 2, "positive number of seconds"),
        ("[simulation]\nduration = 1\nfps = 0\n".into(), "simulation.fps", 3, "must be > 0 (got 0)"),
        (b("integrator = \"rk5\"\n"), "simulation.integrator", 4, "rk5"),
        (b("substeps = 0\n"), "simulation.substeps", 4, "at least 1 (got 0)"),
        (b("max_particles = 0\n"), "simulation.max_particles", 4, "at least 1"),
        (b("max_steps = 0\n"), "simulation.max_steps", 4, "at least 1 (got 0)"),
        (b("rtol = -1e-6\n"), "simulation.rtol", 4, "must be > 0"),
        (b("\n[[particle]]\nposition = [0, 0, 0]\nmass = -2\n"), "particle.mass", 7, "must be > 0 (got -2)"),
        (b("\n[[lattice]]\nkind = \"bcc\"\ncells = [1, 1, 1]\ndensity = 0.8\n"), "lattice.kind", 6, "unknown lattice 'bcc' (fcc)"),
        (b("\n[[lattice]]\ncells = [1, 1, 1]\ndensity = -0.8\n"), "lattice.density", 7, "density and mass must be > 0"),
        (b("\n[[lattice]]\ncells = [10000, 10000, 10000]\ndensity = 0.8\n"), "lattice.cells", 6, "more than simulation.max_particles"),
        (b("\n[[cluster]]\nn = 100000000\nradius = 1\nmass = 1\n"), "cluster.n", 6, "more than simulation.max_particles"),
        (b("\n[[cluster]]\nn = 0\nradius = 1\nmass = 1\n"), "cluster.n", 6, "must be at least 1 (got 0)"),
        (b("\n[[cluster]]\nn = 10\nradius = -1\nmass = 1\n"), "cluster.radius", 7, "must be > 0 (got -1)"),
        (b("\n[[cluster]]\nn = 10\nradius = 1\nmass = 0\n"), "cluster.mass", 8, "must be > 0 (got 0)"),
        (b("\n[[emitter]]\nrate = -1\n"), "emitter.rate", 6, "must be >= 0"),
        (b("\n[[emitter]]\nrate = 1e12\nlifetime = 1\n"), "emitter.rate", 6, "more than simulation.max_particles"),
        (b("\n[[emitter]]\nshape = \"cone\"\nrate = 1\n"), "emitter.shape", 6, "unknown shape 'cone'"),
        (b("\n[[emitter]]\nrate = 1\nsize = 0\n"), "emitter.size", 7, "must be > 0"),
        (b("\n[[emitter]]\nrate = 1\ndirection = [0, 0, 0]\n"), "emitter.direction", 7, "must not be zero"),
        (b("\n[[emitter]]\nrate = 1\nlifetime = -1\n"), "emitter.lifetime", 7, "must be > 0 (got -1)"),
        (b("\n[[emitter]]\nshape = \"sphere\"\nradius = -1\nrate = 1\n"), "emitter.radius", 8, "must be >= 0"),
        (b("\n[[force]]\nkind = \"vortex\"\naxis = [0, 0, 0]\nstrength = 1\n"), "force.axis", 7, "must not be zero"),
        (b("\n[[force]]\nkind = \"flock\"\nradius = 0\n"), "force.radius", 7, "must be > 0"),
        (b("\n[[force]]\nkind = \"field\"\nfy = \"sin(\"\n"), "force.fy", 7, "cannot parse 'sin('"),
        (b("\n[[force]]\nkind = \"nbody\"\nG = 1\nmethod = \"barnes-hut\"\ntheta = 2\n"), "force.theta", 9, "opening angle must be in (0, 1.5) (got 2)"),
        (b("\n[[force]]\nkind = \"nbody\"\nG = 1\nmethod = \"fmm\"\n"), "force.method", 8, "unknown method 'fmm' (direct, barnes-hut)"),
        (b("\n[[particle]]\nposition = [0, 0, 0]\n[[particle]]\nposition = [1, 0, 0]\n[[emitter]]\nrate = 1\n[[force]]\nkind = \"spring\"\na = 0\nb = 1\nk = 1\nrest = 1\n"), "force.kind", 12, "cannot be combined with emitters"),
        (b("\n[[particle]]\nposition = [0, 0, 0]\n[[force]]\nkind = \"spring\"\na = 0\nb = 3\nk = 1\nrest = 1\n"), "force.b", 10, "a particle id below 1 (got 3)"),
        (b("\n[[cloth]]\nrows = 1\ncols = 4\nspacing = 0.1\nstiffness = 10\n"), "cloth.rows", 6, "at least 2 particles a side (got 1)"),
        (b("\n[[cloth]]\nrows = 3\ncols = 4\nspacing = 0\nstiffness = 10\n"), "cloth.spacing", 8, "must be finite and > 0 (got 0)"),
        (b("\n[[cloth]]\nrows = 3\ncols = 4\nspacing = 0.1\nstiffness = -10\n"), "cloth.stiffness", 9, "must be finite and >= 0"),
        (b("\n[[cloth]]\nrows = 3\ncols = 4\nspacing = 0.1\nstiffness = 10\ndamping = -1\n"), "cloth.damping", 10, "must be finite and >= 0"),
        (b("\n[[cloth]]\nrows = 3\ncols = 4\nspacing = 0.1\nstiffness = 10\npin = \"middle\"\n"), "cloth.pin", 10, "unknown pin 'middle' (none, corners, edge-corners, edge)"),
        (b("\n[[cloth]]\nrows = 3\ncols = 4\nspacing = 0.1\nstiffness = 10\nplane = \"yz\"\n"), "cloth.plane", 10, "unknown plane 'yz'"),
        (b("integrator = \"rk4\"\nadaptive = true\n"), "simulation.adaptive", 5, "rk4 has no error estimate"),
        (b("integrator = \"backward-euler\"\nadaptive = false\nrtol = 1e-6\n"), "simulation.rtol", 6, "take substeps, not rtol"),
        (b("integrator = \"backward-euler\"\nnewton = \"once\"\n"), "simulation.newton", 5, "needs fixed steps"),
        (b("integrator = \"backward-euler\"\nadaptive = false\nnewton = \"twice\"\n"), "simulation.newton", 6, "unknown Newton iteration 'twice' (converge, once)"),
        (b("\n[[particle]]\nposition = [0, 0, 0]\n[[particle]]\nposition = [1, 0, 0]\n[[force]]\nkind = \"spring\"\na = 1\nb = 1\nk = 1\nrest = 1\n"), "force.b", 12, "both ends are 1"),
        (b("\n[[force]]\nkind = \"gravity\"\ng = [0, nan, 0]\n"), "force.g", 7, "not a finite number"),
        (b("\n[[collider]]\nkind = \"plane\"\nnormal = [0, 0, 0]\n"), "collider.normal", 7, "must not be zero"),
        (b("\n[[force]]\nkind = \"lennard-jones\"\nrebuild_every = 0\n"), "force.rebuild_every", 7, "must be at least 1 evaluation (got 0)"),
        (b("\n[[collider]]\nkind = \"sphere\"\nradius = 0\n"), "collider.radius", 7, "must be > 0 (got 0)"),
        (b("\n[[collider]]\nkind = \"box\"\nsize = [1, -1, 1]\n"), "collider.size", 7, "box edge lengths must be > 0"),
        (b("\n[[collider]]\nkind = \"torus\"\n"), "collider.kind", 6, "unknown collider 'torus' (plane, sphere, box)"),
        (b("\n[[collider]]\nkind = \"plane\"\non_hit = \"explode\"\n"), "collider.on_hit", 7, "explode"),
        (b("\n[[collider]]\nkind = \"plane\"\nrestitution = 10\n"), "collider.restitution", 7, "must be in [0, 1] (got 10)"),
        (b("\n[[collider]]\nkind = \"sphere\"\nradius = 1\nfriction = -0.5\n"), "collider.friction", 8, "must be finite and >= 0 (got -0.5)"),
        (b("bounds = [[0, 0, 0], [1, -1, 1]]\n"), "simulation.bounds", 4, "lower corner must be below the upper one"),
        (b("\n[render]\nview = \"fisheye\"\n"), "render.view", 6, "unknown view 'fisheye'"),
        (b("\n[render]\npoint_size = 0\n"), "render.point_size", 6, "must be > 0"),
    ]
}

#[test]
fn every_refused_key_names_itself_its_line_and_the_reason() {
    let mut bad = Vec::new();
    for (text, key, line, why) in cases() {
        match scene::parse(&text, None, None) {
            Ok(_) => bad.push(format!("{key}: accepted")),
            Err(e) => {
                let m = &e.message;
                let head = format!("line {line}, key '");
                if !(m.starts_with(&head) && m.contains(key) && m.contains(why)) {
                    bad.push(format!("{key} (line {line}, '{why}'): {m}"));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}
