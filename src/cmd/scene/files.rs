//! Frame files other tools open: PLY point clouds (MeshLab, Open3D, Blender) and a VTK
//! point series (ParaView, VisIt): one `.vtu` per frame with every column of the
//! particle table as a point array and springs as line cells, and a `.pvd` that lists
//! the frames with their times, so ParaView opens the run as one animation.

use base64::Engine as _;
use particles::scene::Scene;
use std::io::Write;
use std::path::Path;

/// The particle table's current frame as columns: (name, values).
fn columns(sc: &Scene, frame: usize) -> Vec<(&'static str, Vec<f64>)> {
    let names = sc.table_columns();
    let mut cols: Vec<(&'static str, Vec<f64>)> = names.iter().map(|n| (*n, Vec::new())).collect();
    sc.table_rows(frame, |row| {
        for (c, v) in cols.iter_mut().zip(row) {
            c.1.push(*v);
        }
    });
    cols
}

fn column<'a>(cols: &'a [(&str, Vec<f64>)], name: &str) -> Option<&'a [f64]> {
    cols.iter().find(|c| c.0 == name).map(|c| c.1.as_slice())
}

/// The columns that are neither the frame's number and time (the same on every row)
/// nor position, velocity, id or colour (written in their own shape).
fn scalars<'a>(
    cols: &'a [(&'static str, Vec<f64>)],
) -> impl Iterator<Item = &'a (&'static str, Vec<f64>)> {
    cols.iter().filter(|c| {
        !matches!(
            c.0,
            "frame" | "t" | "id" | "x" | "y" | "z" | "vx" | "vy" | "vz" | "r" | "g" | "b"
        )
    })
}

/// A colour channel in [0, 1] as a byte.
fn byte(v: f64) -> u8 {
    (255.0 * v.clamp(0.0, 1.0)).round() as u8
}

/// One frame as an ASCII PLY: position and velocity, the id, the colour as PLY's
/// `red green blue` bytes when the scene has one, and every other attribute.
pub fn write_ply(path: &Path, sc: &Scene, frame: usize) -> std::io::Result<()> {
    let cols = columns(sc, frame);
    let n = cols[0].1.len();
    let ids = column(&cols, "id").unwrap_or(&[]);
    // PLY has no 64-bit integer: ids beyond 2³² are written as doubles (exact to 2⁵³).
    let id_type = if ids.iter().all(|&v| v <= f64::from(u32::MAX)) {
        "uint"
    } else {
        "double"
    };
    let rgb = ["r", "g", "b"].map(|c| column(&cols, c));
    let colour = rgb.iter().all(Option::is_some);
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "ply\nformat ascii 1.0\nelement vertex {n}")?;
    for c in ["x", "y", "z", "vx", "vy", "vz"] {
        writeln!(w, "property float {c}")?;
    }
    writeln!(w, "property {id_type} id")?;
    if colour {
        writeln!(
            w,
            "property uchar red\nproperty uchar green\nproperty uchar blue"
        )?;
    }
    for (name, _) in scalars(&cols) {
        writeln!(w, "property float {name}")?;
    }
    writeln!(w, "end_header")?;
    let get = |name: &str, i: usize| column(&cols, name).map_or(0.0, |c| c[i]);
    for i in 0..n {
        for c in ["x", "y", "z", "vx", "vy", "vz"] {
            write!(w, "{} ", get(c, i) as f32)?;
        }
        write!(w, "{}", ids[i])?;
        if colour {
            for c in rgb.iter().flatten() {
                write!(w, " {}", byte(c[i]))?;
            }
        }
        for (_, v) in scalars(&cols) {
            write!(w, " {}", v[i] as f32)?;
        }
        writeln!(w)?;
    }
    w.flush()
}

/// A binary data array inline, as VTK XML takes it: base64 of a 64-bit byte count
/// followed by the little-endian values.
fn array(
    w: &mut impl Write, kind: &str, name: &str, comps: usize, bytes: &[u8],
) -> std::io::Result<()> {
    let mut raw = Vec::with_capacity(8 + bytes.len());
    raw.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    raw.extend_from_slice(bytes);
    let name = if name.is_empty() {
        String::new()
    } else {
        format!(" Name=\"{name}\"")
    };
    writeln!(
        w,
        "        <DataArray type=\"{kind}\"{name} NumberOfComponents=\"{comps}\" format=\"binary\">\n          {}\n        </DataArray>",
        base64::engine::general_purpose::STANDARD.encode(&raw)
    )
}

fn f64s(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(f64::to_le_bytes).collect()
}

fn i64s(v: impl Iterator<Item = i64>) -> Vec<u8> {
    v.flat_map(i64::to_le_bytes).collect()
}

/// VTK's cell types.
const VERTEX: u8 = 1;
const LINE: u8 = 3;

/// One frame as a VTK unstructured grid: points (one vertex cell each), springs as line
/// cells, every column of the particle table as a point array (velocity as one
/// 3-vector, colour as bytes ParaView shows unmapped), the time as `TimeValue`.
pub fn write_vtu(path: &Path, sc: &Scene, frame: usize) -> std::io::Result<()> {
    let cols = columns(sc, frame);
    let n = cols[0].1.len();
    let t = sc.sim.t();
    let links: Vec<(usize, usize)> = sc
        .render
        .links
        .iter()
        .copied()
        .filter(|&(a, b)| a < n && b < n)
        .collect();
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(w, "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">")?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(w, "    <FieldData>\n      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{t}</DataArray>\n    </FieldData>")?;
    writeln!(
        w,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{}\">",
        n + links.len()
    )?;
    let get = |name: &str| column(&cols, name).unwrap_or(&[]);
    let interleave = |names: [&str; 3]| {
        let c = names.map(get);
        f64s((0..n).flat_map(move |i| (0..3).map(move |k| c[k][i])))
    };
    writeln!(w, "      <Points>")?;
    array(&mut w, "Float64", "", 3, &interleave(["x", "y", "z"]))?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <PointData Scalars=\"id\" Vectors=\"velocity\">")?;
    array(
        &mut w,
        "Int64",
        "id",
        1,
        &i64s(get("id").iter().map(|&v| v as i64)),
    )?;
    array(
        &mut w,
        "Float64",
        "velocity",
        3,
        &interleave(["vx", "vy", "vz"]),
    )?;
    if ["r", "g", "b"].iter().all(|c| column(&cols, c).is_some()) {
        let c = ["r", "g", "b"].map(get);
        let bytes: Vec<u8> = (0..n)
            .flat_map(|i| (0..3).map(move |k| byte(c[k][i])))
            .collect();
        array(&mut w, "UInt8", "colour", 3, &bytes)?;
    }
    for (name, v) in scalars(&cols) {
        array(&mut w, "Float64", name, 1, &f64s(v.iter().copied()))?;
    }
    writeln!(w, "      </PointData>")?;
    writeln!(w, "      <Cells>")?;
    let conn = (0..n as i64).chain(links.iter().flat_map(|&(a, b)| [a as i64, b as i64]));
    array(&mut w, "Int64", "connectivity", 1, &i64s(conn))?;
    let offsets = (1..=n as i64).chain((1..=links.len() as i64).map(|k| n as i64 + 2 * k));
    array(&mut w, "Int64", "offsets", 1, &i64s(offsets))?;
    let types: Vec<u8> = std::iter::repeat_n(VERTEX, n)
        .chain(std::iter::repeat_n(LINE, links.len()))
        .collect();
    array(&mut w, "UInt8", "types", 1, &types)?;
    writeln!(w, "      </Cells>")?;
    writeln!(w, "    </Piece>\n  </UnstructuredGrid>\n</VTKFile>")?;
    w.flush()
}

/// The `.pvd` time index of the frames written: (time, file relative to the index).
pub fn write_pvd(path: &Path, frames: &[(f64, String)]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">"
    )?;
    writeln!(w, "  <Collection>")?;
    for (t, file) in frames {
        writeln!(
            w,
            "    <DataSet timestep=\"{t}\" part=\"0\" file=\"{file}\"/>"
        )?;
    }
    writeln!(w, "  </Collection>\n</VTKFile>")?;
    w.flush()
}
