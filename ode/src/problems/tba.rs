//! TBA, the Bari test set's two-bit adding unit: a MOS circuit of ten logic gates and
//! three series transistors, 175 node potentials U, written in the test set's charge
//! formulation as an index-1 DAE of 350 equations with a constant mass matrix:
//! y' = f(t, U) for the 175 charges y, 0 = y − g(U) for the potentials.
//!
//! The circuit is kept here as a netlist: 39 transistors, each with its four internal
//! nodes (source, drain, bulk–source, bulk–drain) and terminals at other nodes, inputs
//! or the rails. The currents f and the charges g are both read off that one list, the
//! same way for every transistor, so a gate is the list of its transistors and the
//! test set's per-gate routines (NOR, ANDOI, NAND, ORANI and their charge functions)
//! are not written out one by one. Sums at a node may add its terms in another order
//! than the test set's code does (a rounding-level difference).
//!
//! Two changes to the test set's equations, both keeping its solution:
//! - A NOR gate's second switching transistor: the test set's charge function
//!   measures its bulk–drain charge (node I+12) against node I+14, a node of the next
//!   gate, where every other bulk–drain charge is measured against its drain I+4. With
//!   I+14 that node's capacitance dq/dU turns negative whenever the gate's output is low
//!   (−0.0058 at U5 = 0.2 V, U13 = VBB), an unstable mode growing at about 9e4 per time
//!   unit (1/(R_BD·|dq/dU|)) that a method taking steps of 1e-1 (the reference run: 2518
//!   steps over 320) damps and one resolving it follows off the rails: radau5 stalled at
//!   t = 10.3 with h = 7e-6. Here it is measured against the drain, and radau5, bdf and
//!   rodas5p reproduce the reference outputs to 1e-6 at rtol 1e-5.
//! - Without the test set's artificial load capacitances (CLOAD = 0), 16 clusters of
//!   nodes have no capacitance to ground: their charges sum to zero for any potentials,
//!   so y − g(U) = 0 does not determine their common potential (in the charge
//!   formulation the problem is of index 2 there). Each cluster's current balance, the
//!   hidden constraint that fixes it, replaces its first member's charge equation
//!   (whose charge follows from the others), which makes the DAE index 1.

use std::ops::{Add, Div, Mul, Neg, Sub};
use std::sync::OnceLock;

use super::mos::{self, Junction, Mos, Pulse};
use super::Reference;
use crate::problem::Mass;
use crate::Sparsity;

/// The test set's parameters (`tba.f`'s `CONST` block): resistances and capacitances
/// scaled by the time factor 1e4 and the stiffness factor 5.
mod par {
    const CTIME: f64 = 1e4;
    const STIFF: f64 = 5.0;
    pub const RGS: f64 = 0.4e2 / (CTIME * STIFF);
    pub const RGD: f64 = 0.4e2 / (CTIME * STIFF);
    pub const RBS: f64 = 0.1e3 / (CTIME * STIFF);
    pub const RBD: f64 = 0.1e3 / (CTIME * STIFF);
    pub const CGS: f64 = 0.6e-4 * CTIME;
    pub const CGD: f64 = 0.6e-4 * CTIME;
    pub const CBD: f64 = 2.4e-5 * CTIME;
    pub const DELTA: f64 = 0.2e-1;
    pub const CURIS: f64 = 1e-15 * CTIME * STIFF;
    pub const VTH: f64 = 25.85;
    pub const VDD: f64 = 5.0;
    pub const VBB: f64 = -2.5;
    /// The output nodes' load capacitance (the test set's artificial load capacitances
    /// of the logic nodes, CLOAD, are 0 and left out).
    pub const COUT: f64 = 2e-4 * CTIME;
    pub const BETA_DEPLETION: f64 = 53.5e-6 * CTIME * STIFF;
    pub const BETA_ENHANCEMENT: f64 = 43.7e-6 * CTIME * STIFF;
}

/// The transistor kinds by the test set's number: the depletion-type load, and one,
/// two and three enhancement-type transistors in series (β times 4, 8 and 12).
const KINDS: [Mos; 4] = [
    Mos {
        vt0: -2.43,
        gamma: 0.2,
        phi: 1.28,
        beta: par::BETA_DEPLETION,
    },
    enhancement(4.0),
    enhancement(8.0),
    enhancement(12.0),
];

const fn enhancement(factor: f64) -> Mos {
    Mos {
        vt0: 0.2,
        gamma: 0.035,
        phi: 1.01,
        beta: factor * par::BETA_ENHANCEMENT,
    }
}

const JUNCTION: Junction = Junction {
    curis: par::CURIS,
    vth: par::VTH,
    cbd: par::CBD,
};

/// The adder's inputs: A0, B0, A1, B1 (inverted) and the carry-in, each a 0–5 V pulse
/// on its own period; every corner lies on a multiple of 5.
const INPUTS: [Pulse; 5] = [
    Pulse::volts5(0.0, 5.0, 5.0, 5.0, 20.0),
    Pulse::volts5(10.0, 5.0, 15.0, 5.0, 40.0),
    Pulse::volts5(30.0, 5.0, 35.0, 5.0, 80.0),
    Pulse::volts5(70.0, 5.0, 75.0, 5.0, 160.0),
    Pulse::volts5(150.0, 5.0, 155.0, 5.0, 320.0),
];
const V1: At = At::Input(0);
const V2: At = At::Input(1);
const V3: At = At::Input(2);
const V4: At = At::Input(3);
const CIN: At = At::Input(4);

/// Node potentials (M of them) and as many charges.
const M: usize = 175;
const N: usize = 2 * M;

/// Where a terminal is: a node (numbered from 1 as in the test set), an input, or a
/// rail.
#[derive(Clone, Copy, Debug)]
enum At {
    Node(usize),
    Input(usize),
    Vdd,
    Ground,
}

/// A transistor: its kind, its first internal node k (k, k+1, k+2, k+3 are the source
/// side, drain side, bulk at the source and bulk at the drain), and its terminals.
/// `drain_charge` is the potential the bulk–drain charge is measured against: the
/// drain, except for the loads, whose drain is VDD and whose bulk–drain charge the test
/// set's charge function measures against ground (kept: it only shifts their
/// capacitance, which stays positive).
#[derive(Clone, Copy, Debug)]
struct Fet {
    kind: usize,
    k: usize,
    gate: At,
    drain: At,
    source: At,
    drain_charge: At,
}

/// The output nodes S0, S1 and C (the inverted carry), where the load COUT sits.
const OUTPUTS: [usize; 3] = [49, 130, 148];

/// Adds a transistor whose bulk–drain charge is measured against its drain.
fn fet(net: &mut Vec<Fet>, kind: usize, k: usize, gate: At, drain: At, source: At) {
    net.push(Fet {
        kind,
        k,
        gate,
        drain,
        source,
        drain_charge: drain,
    });
}

/// The logic gates, each with its first node i: a depletion load from VDD to the
/// result node i + 4 (gate tied to source), and its switching transistors.
#[derive(Clone, Copy)]
enum Gate {
    /// NOT (u1 OR u2): two grounded transistors in parallel.
    Nor,
    /// NOT (u1 OR (u2 AND u3)): one in parallel with two in series through the
    /// coupling node i + 13.
    Andoi,
    /// NOT (u1 AND u2): two in series through the coupling node i + 9.
    Nand,
    /// NOT (u1 AND (u2 OR u3)): one in series with two in parallel below the coupling
    /// node i + 9.
    Orani,
}

fn gate(net: &mut Vec<Fet>, g: Gate, i: usize, u: &[At]) {
    use At::{Ground, Node as Nd};
    let r = Nd(i + 4);
    net.push(Fet {
        kind: 0,
        k: i,
        gate: r,
        drain: At::Vdd,
        source: r,
        drain_charge: Ground,
    });
    match g {
        Gate::Nor => {
            fet(net, 1, i + 5, u[0], r, Ground);
            fet(net, 1, i + 9, u[1], r, Ground);
        }
        Gate::Andoi => {
            fet(net, 1, i + 5, u[0], r, Ground);
            fet(net, 2, i + 9, u[1], r, Nd(i + 13));
            fet(net, 2, i + 14, u[2], Nd(i + 13), Ground);
        }
        Gate::Nand => {
            fet(net, 2, i + 5, u[0], r, Nd(i + 9));
            fet(net, 2, i + 10, u[1], Nd(i + 9), Ground);
        }
        Gate::Orani => {
            fet(net, 2, i + 5, u[0], r, Nd(i + 9));
            fet(net, 2, i + 10, u[1], Nd(i + 9), Ground);
            fet(net, 2, i + 14, u[2], Nd(i + 9), Ground);
        }
    }
}

/// The netlist (the test set's FCN and GCN call sequence), built once.
fn netlist() -> &'static [Fet] {
    static NET: OnceLock<Vec<Fet>> = OnceLock::new();
    NET.get_or_init(|| {
        use At::Node as Nd;
        use Gate::*;
        let mut net = Vec::with_capacity(39);
        gate(&mut net, Nor, 1, &[V1, V2]);
        gate(&mut net, Andoi, 14, &[Nd(5), V2, V1]);
        gate(&mut net, Nor, 32, &[Nd(18), CIN]);
        gate(&mut net, Andoi, 45, &[Nd(36), CIN, Nd(18)]);
        gate(&mut net, Andoi, 63, &[Nd(5), CIN, Nd(18)]);
        gate(&mut net, Nor, 81, &[V3, V4]);
        gate(&mut net, Andoi, 94, &[Nd(85), V4, V3]);
        gate(&mut net, Nand, 112, &[Nd(67), Nd(98)]);
        gate(&mut net, Orani, 126, &[Nd(116), Nd(67), Nd(98)]);
        gate(&mut net, Andoi, 144, &[Nd(85), Nd(5), Nd(98)]);
        // Three enhancement transistors in series from the carry gate's result node 148
        // to ground, gated by nodes 98 and 18 and the carry-in.
        fet(&mut net, 3, 162, Nd(98), Nd(148), Nd(166));
        fet(&mut net, 3, 167, Nd(18), Nd(166), Nd(171));
        fet(&mut net, 3, 172, CIN, Nd(171), At::Ground);
        net
    })
}

/// The node clusters joined by capacitances with none to ground or a rail, each
/// listed in increasing order: the charges of such a cluster sum to zero whatever the
/// potentials (the test set leaves the logic nodes' load capacitances out), so its
/// algebraic equations do not determine the cluster's common potential. That is fixed
/// by the cluster's current balance, a hidden constraint; the problem states it in
/// place of the first member's charge equation, which makes the DAE index 1.
fn floating_clusters() -> &'static [Vec<usize>] {
    static CLUSTERS: OnceLock<Vec<Vec<usize>>> = OnceLock::new();
    CLUSTERS.get_or_init(|| {
        // Union–find over the nodes 1..=M; node 0 stands for ground and the rails.
        let mut parent: Vec<usize> = (0..=M).collect();
        fn root(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        let mut join = |a: usize, b: usize| {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            parent[ra.max(rb)] = ra.min(rb);
        };
        let node = |a: At| match a {
            At::Node(j) => j,
            _ => 0,
        };
        for t in netlist() {
            let g = node(t.gate);
            join(t.k, g);
            join(t.k + 1, g);
            join(t.k + 2, node(t.source));
            join(t.k + 3, node(t.drain));
        }
        for j in OUTPUTS {
            join(j, 0);
        }
        let mut by_root: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
        for j in 1..=M {
            let r = root(&mut parent, j);
            if r != 0 {
                by_root.entry(r).or_default().push(j);
            }
        }
        by_root.into_values().collect()
    })
}

/// What the network's equations are computed over: f64 for their values, [`Deps`] for
/// which state components each one reads (the Jacobian's sparsity pattern).
trait Volt:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    fn constant(v: f64) -> Self;
    /// The drain current of a transistor of `kind` from its five terminal voltages.
    fn ids(kind: usize, vds: Self, vgs: Self, vbs: Self, vgd: Self, vbd: Self) -> Self;
    /// A bulk junction's current at voltage v.
    fn current(v: Self) -> Self;
    /// A bulk junction's capacitance at voltage v.
    fn capacitance(v: Self) -> Self;
}

impl Volt for f64 {
    fn constant(v: f64) -> f64 {
        v
    }
    fn ids(kind: usize, vds: f64, vgs: f64, vbs: f64, vgd: f64, vbd: f64) -> f64 {
        let m = KINDS[kind];
        mos::ids(m, m, par::DELTA, vds, vgs, vbs, vgd, vbd)
    }
    fn current(v: f64) -> f64 {
        JUNCTION.current(v)
    }
    fn capacitance(v: f64) -> f64 {
        JUNCTION.capacitance(v)
    }
}

/// The set of state components a quantity depends on (N ≤ 384 bits).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Deps([u64; 6]);

impl Deps {
    fn of(i: usize) -> Deps {
        let mut d = Deps::default();
        d.0[i / 64] |= 1 << (i % 64);
        d
    }
    fn union(self, o: Deps) -> Deps {
        let mut d = self;
        for (a, b) in d.0.iter_mut().zip(o.0) {
            *a |= b;
        }
        d
    }
    fn members(self) -> impl Iterator<Item = usize> {
        (0..N).filter(move |&i| self.0[i / 64] >> (i % 64) & 1 == 1)
    }
}

macro_rules! deps_ops {
    ($($tr:ident $f:ident),*) => {$(
        impl $tr for Deps {
            type Output = Deps;
            fn $f(self, o: Deps) -> Deps {
                self.union(o)
            }
        }
        impl $tr<f64> for Deps {
            type Output = Deps;
            fn $f(self, _: f64) -> Deps {
                self
            }
        }
    )*};
}
deps_ops!(Add add, Sub sub, Mul mul, Div div);

impl Neg for Deps {
    type Output = Deps;
    fn neg(self) -> Deps {
        self
    }
}

impl Volt for Deps {
    fn constant(_: f64) -> Deps {
        Deps::default()
    }
    fn ids(_: usize, vds: Deps, vgs: Deps, vbs: Deps, vgd: Deps, vbd: Deps) -> Deps {
        vds.union(vgs).union(vbs).union(vgd).union(vbd)
    }
    fn current(v: Deps) -> Deps {
        v
    }
    fn capacitance(v: Deps) -> Deps {
        v
    }
}

/// The potentials U (node k at `u[k - 1]`) with the inputs' values at one time.
struct Nodes<'a, V> {
    u: &'a [V],
    inputs: [(f64, f64); 5],
}

impl<V: Volt> Nodes<'_, V> {
    fn at(&self, k: usize) -> V {
        self.u[k - 1]
    }
    fn volt(&self, a: At) -> V {
        match a {
            At::Node(k) => self.at(k),
            At::Input(j) => V::constant(self.inputs[j].0),
            At::Vdd => V::constant(par::VDD),
            At::Ground => V::constant(0.0),
        }
    }
    /// A terminal's rate of change: the inputs' slopes; the nodes' enter through the
    /// charges instead.
    fn slope(&self, a: At) -> V {
        match a {
            At::Input(j) => V::constant(self.inputs[j].1),
            _ => V::constant(0.0),
        }
    }
}

/// The static currents into every node (the test set's FCN): `f[k - 1]` for node k.
fn currents<V: Volt>(n: &Nodes<V>, f: &mut [V]) {
    use par::*;
    f.fill(V::constant(0.0));
    for t in netlist() {
        let k = t.k;
        let (g, d, s) = (n.volt(t.gate), n.volt(t.drain), n.volt(t.source));
        let gd = n.slope(t.gate);
        let (uk, ud, ubs, ubd) = (n.at(k), n.at(k + 1), n.at(k + 2), n.at(k + 3));
        let i = V::ids(t.kind, ud - uk, g - uk, ubs - s, g - ud, ubd - d);
        f[k - 1] = gd * CGS - (uk - s) / RGS - i;
        f[k] = gd * CGD - (ud - d) / RGD + i;
        f[k + 1] = -(ubs - VBB) / RBS + V::current(ubs - s);
        f[k + 2] = -(ubd - VBB) / RBD + V::current(ubd - d);
        if let At::Node(j) = t.source {
            f[j - 1] = f[j - 1] - (s - uk) / RGS - V::current(ubs - s);
        }
        if let At::Node(j) = t.drain {
            f[j - 1] = f[j - 1] - (d - ud) / RGD - V::current(ubd - d);
        }
    }
}

/// The charges at every node (the test set's GCN): `g[k - 1]` for node k.
fn charges<V: Volt>(n: &Nodes<V>, g: &mut [V]) {
    use par::*;
    let zero = V::constant(0.0);
    g.fill(zero);
    for t in netlist() {
        let k = t.k;
        // Gate charge against a node gate; an input's enters f through its slope.
        let gate = match t.gate {
            At::Node(j) => n.at(j),
            _ => zero,
        };
        let (d, s, dq) = (n.volt(t.drain), n.volt(t.source), n.volt(t.drain_charge));
        let (uk, ud, ubs, ubd) = (n.at(k), n.at(k + 1), n.at(k + 2), n.at(k + 3));
        let (cs, cd) = (V::capacitance(ubs - s), V::capacitance(ubd - d));
        g[k - 1] = g[k - 1] + (uk - gate) * CGS;
        g[k] = g[k] + (ud - gate) * CGD;
        g[k + 1] = g[k + 1] + cs * (ubs - s);
        g[k + 2] = g[k + 2] + cd * (ubd - dq);
        if let At::Node(j) = t.gate {
            g[j - 1] = g[j - 1] + (gate - uk) * CGS + (gate - ud) * CGD;
        }
        if let At::Node(j) = t.source {
            g[j - 1] = g[j - 1] + cs * (s - ubs);
        }
        if let At::Node(j) = t.drain {
            g[j - 1] = g[j - 1] + cd * (d - ubd);
        }
    }
    for j in OUTPUTS {
        g[j - 1] = g[j - 1] + n.at(j) * COUT;
    }
}

/// The inputs' values and slopes at t.
fn inputs(t: f64) -> [(f64, f64); 5] {
    INPUTS.map(|p| p.at(t))
}

/// The DAE's right-hand side over (charges y, potentials U): (f(t, U), y − g(U)), with
/// each floating cluster's current balance in its first member's row.
fn network<V: Volt>(t: f64, y: &[V], out: &mut [V]) {
    let (q, u) = y.split_at(M);
    let (fq, fu) = out.split_at_mut(M);
    let n = Nodes {
        u,
        inputs: inputs(t),
    };
    currents(&n, fq);
    for c in floating_clusters() {
        let total = c.iter().fold(V::constant(0.0), |a, &j| a + fq[j - 1]);
        fq[c[0] - 1] = total;
    }
    charges(&n, fu);
    for (g, &qi) in fu.iter_mut().zip(q) {
        *g = qi - *g;
    }
}

fn tba(t: f64, y: &[f64], f: &mut [f64]) {
    network(t, y, f)
}

/// The Jacobian's pattern, traced through the equations themselves.
fn tba_sparsity() -> Sparsity {
    let y: Vec<Deps> = (0..N).map(Deps::of).collect();
    let mut f = vec![Deps::default(); N];
    network(0.0, &y, &mut f);
    let e: Vec<(usize, usize)> = f
        .iter()
        .enumerate()
        .flat_map(|(row, d)| d.members().map(move |col| (row, col)))
        .collect();
    Sparsity::from_entries(N, &e).expect("the pattern's entries lie inside the system")
}

fn tba_mass() -> Mass {
    let mut d: Vec<f64> = (0..N).map(|i| if i < M { 1.0 } else { 0.0 }).collect();
    for c in floating_clusters() {
        d[c[0] - 1] = 0.0;
    }
    Mass::diagonal(&d).expect("a valid diagonal")
}

/// The test set's initial potentials (`twobinit`), an operating point of the circuit
/// with every input low.
fn initial_potentials() -> Vec<f64> {
    super::parse_reference(include_str!("../../data/tba_u0.txt"))
}

/// The test set's reference potentials at t = 320 at the three outputs it scores (S0 at
/// node 49, S1 at 130 and the inverted carry at 148: y224, y305, y323): RADAU5 at
/// rtol = atol = 1e-5, which its other components do not carry to that accuracy.
const OUTPUT_REFERENCE: [f64; 3] = [0.2040419147264534, 0.4997238455712048e1, 0.2038985905095614];

/// The pulse corners inside (0, 320), where f jumps: every multiple of 5.
const TBA_STOPS: [f64; 63] = mos::multiples(5.0);

/// TBA: the two-bit adding unit of the Bari test set (with Günther and Rentrop's MOS
/// models),
/// A1·2 + A0 + B1·2 + B0 + CIN = C·4 + S1·2 + S0 as 10 MOS gates and 3 transistors,
/// t ∈ [0, 320], five pulsed inputs. In the test set's charge formulation, a DAE of
/// n = 350: 175 charges y' = f(t, U) and 175 algebraic equations 0 = y − g(U) for the
/// node potentials U, M = diag(I₁₇₅, 0), made index 1 by the 16 floating clusters'
/// current balances (see the module's docs; M is 0 on their rows too). Scored, as the
/// test set does, on the three output potentials only (the other reference components
/// are NaN).
pub fn tba_problem() -> Reference {
    let u0 = initial_potentials();
    let mut g = [0.0; M];
    charges(
        &Nodes {
            u: &u0,
            inputs: inputs(0.0),
        },
        &mut g,
    );
    let y0: Vec<f64> = g.iter().chain(&u0).copied().collect();
    let mut reference = vec![f64::NAN; N];
    for (&node, &v) in OUTPUTS.iter().zip(&OUTPUT_REFERENCE) {
        reference[M + node - 1] = v;
    }
    Reference {
        name: "tba",
        description: "two-bit adding unit, index-1 DAE, n = 350, t = 320 (stiff, pulsed)",
        t0: 0.0,
        t1: 320.0,
        y0,
        names: (1..=M)
            .map(|i| format!("q{i}"))
            .chain((1..=M).map(|i| format!("u{i}")))
            .collect(),
        reference: Some(reference),
        eta: 1e-3,
        source: "Test Set for IVP Solvers (Bari), TBA, with Günther and Rentrop's MOS models; reference: the same (RADAU5 at rtol = atol = 1e-5, outputs y224, y305, y323)",
        sparsity: Some(tba_sparsity),
        stiff: true,
        autonomous: false,
        mass: Some(tba_mass),
        stops: &TBA_STOPS,
        ..Reference::of(tba)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_netlist_covers_every_node_once_as_an_internal_node_or_a_circuit_node() {
        let net = netlist();
        assert_eq!(net.len(), 39);
        let mut seen = vec![0; M + 1];
        for t in net {
            for k in t.k..t.k + 4 {
                seen[k] += 1;
            }
        }
        let circuit: Vec<usize> = (1..=M).filter(|&k| seen[k] == 0).collect();
        assert!(seen.iter().all(|&c| c <= 1), "an internal node is shared");
        // 10 result nodes, 7 coupling nodes and the two between the series transistors.
        assert_eq!(
            circuit,
            [5, 18, 27, 36, 49, 58, 67, 76, 85, 98, 107, 116, 121, 130, 135, 148, 157, 166, 171]
        );
    }

    #[test]
    fn a_floating_clusters_charges_cancel_at_any_potentials() {
        // 16 clusters: 9 around the coupling nodes and the series transistors, and the
        // result nodes 5, 18, 36, 67, 85, 98 and 116 with every gate they drive (the
        // outputs 49, 130 and 148 carry COUT to ground).
        let c = floating_clusters();
        assert_eq!(c.len(), 16);
        assert!(c.iter().any(|c| c == &[25, 27, 31]));
        assert!(c
            .iter()
            .any(|c| c.contains(&98) && c.contains(&162) && c.len() == 14));
        let mut u = initial_potentials();
        for (i, x) in u.iter_mut().enumerate() {
            *x += 0.3 * ((i * 7919 % 23) as f64 / 23.0 - 0.5);
        }
        let mut g = [0.0; M];
        charges(
            &Nodes {
                u: &u,
                inputs: inputs(0.0),
            },
            &mut g,
        );
        let scale = g.iter().map(|v| v.abs()).fold(0.0, f64::max);
        for c in c {
            let sum: f64 = c.iter().map(|&j| g[j - 1]).sum();
            assert!(sum.abs() < 1e-14 * scale, "{c:?}: {sum:e}");
        }
        assert!(!c.iter().flatten().any(|j| OUTPUTS.contains(j)));
    }

    #[test]
    fn the_initial_potentials_are_a_steady_state() {
        // With every input low the test set starts at rest: the currents into the nodes
        // cancel to within 3e-8 of the branch currents through the conducting gates
        // (14.8 through node 19: 0.0118 V over R_GS = 8e-4), the accuracy the test set's
        // operating point was computed to. A wrong sign, node or parameter leaves an
        // imbalance of the branch currents' own size.
        let u0 = initial_potentials();
        let n = Nodes {
            u: &u0,
            inputs: inputs(0.0),
        };
        let mut f = [0.0; M];
        currents(&n, &mut f);
        let branch = n.at(19) / par::RGS;
        assert!((branch - 14.77).abs() < 0.01, "branch current {branch}");
        let worst = f.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(worst < 1e-6, "largest current {worst:e}");
    }

    #[test]
    fn the_pattern_holds_every_entry_a_difference_sees() {
        let p = tba_problem();
        let s = tba_sparsity();
        let (mut f0, mut f1) = (vec![0.0; N], vec![0.0; N]);
        let t = 7.5;
        (p.rhs)(t, &p.y0, &mut f0);
        for col in (0..N).step_by(7) {
            let mut y = p.y0.clone();
            y[col] += 1e-3;
            (p.rhs)(t, &y, &mut f1);
            for row in 0..N {
                if f1[row] != f0[row] {
                    assert!(s.position(row, col).is_some(), "({row}, {col}) missing");
                }
            }
        }
        // The algebraic rows see their own charge and the potentials only.
        assert!(s.position(M, 0).is_some() && s.position(M, 1).is_none());
    }
}
