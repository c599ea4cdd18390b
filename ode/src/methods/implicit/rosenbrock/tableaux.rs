//! The Rosenbrock tableaux: RODAS4 and Rodas5P in transformed form, with their dense
//! output, and the standard-form coefficients the order conditions are checked in.

/// A Rosenbrock method in transformed form, as data.
#[derive(Debug)]
pub struct RosenbrockTableau {
    /// Registry name.
    pub name: &'static str,
    /// Order.
    pub order: u32,
    /// Order of the embedded solution.
    pub embedded_order: u32,
    /// The diagonal γ.
    pub gamma: f64,
    /// Stage coefficients a_ij (row i has i entries).
    pub a: &'static [&'static [f64]],
    /// Coupling coefficients C_ij (row i has i entries).
    pub cm: &'static [&'static [f64]],
    /// Nodes.
    pub c: &'static [f64],
    /// Coefficients of h·∂f/∂t.
    pub d: &'static [f64],
    /// Weights of y_new.
    pub b: &'static [f64],
    /// Weights of the error estimate.
    pub btilde: &'static [f64],
    /// Dense output rows K_m = Σ_j H_mj k_j of
    /// `y(θ) = (1−θ)y0 + θ(y1 + (1−θ)(K_1 + θ(K_2 + θK_3)))`.
    pub dense: &'static [&'static [f64]],
    /// Where the coefficients come from.
    pub source: &'static str,
}

/// A Rosenbrock method in its standard form (Hairer & Wanner II, (IV.7.4)):
///
/// ```text
/// k_i = h f(y0 + Σ_{j<i} α_ij k_j) + h J Σ_{j≤i} γ_ij k_j,   y1 = y0 + Σ b_i k_i
/// ```
/// recovered from the transformed coefficients the engine steps with.
#[derive(Debug, Clone, PartialEq)]
pub struct RosenbrockStandard {
    /// α (strictly lower triangular).
    pub alpha: Vec<Vec<f64>>,
    /// Γ (lower triangular, γ on the diagonal).
    pub gamma: Vec<Vec<f64>>,
    /// Weights of y1.
    pub b: Vec<f64>,
    /// Weights of the embedded solution.
    pub bhat: Vec<f64>,
}

impl RosenbrockTableau {
    /// The standard form: with u = Γk the transformed stages, a = αΓ⁻¹,
    /// C = diag(1/γ) − Γ⁻¹ and m = bΓ⁻¹ (Hairer & Wanner II, (IV.7.25)); so Γ⁻¹ is
    /// diag(1/γ) − C, α = aΓ and b = mΓ.
    pub fn standard_form(&self) -> RosenbrockStandard {
        let s = self.b.len();
        // Γ⁻¹, lower triangular.
        let mut ginv = vec![vec![0.0; s]; s];
        for i in 0..s {
            ginv[i][i] = 1.0 / self.gamma;
            for (j, &c) in self.cm[i].iter().enumerate() {
                ginv[i][j] = -c;
            }
        }
        // Γ by forward substitution on Γ⁻¹·Γ = I, column by column.
        let mut g = vec![vec![0.0; s]; s];
        for col in 0..s {
            for i in col..s {
                let rhs = if i == col { 1.0 } else { 0.0 };
                let acc: f64 = (col..i).map(|k| ginv[i][k] * g[k][col]).sum();
                g[i][col] = (rhs - acc) / ginv[i][i];
            }
        }
        let times_gamma = |row: &[f64]| -> Vec<f64> {
            (0..s)
                .map(|j| (0..row.len()).map(|k| row[k] * g[k][j]).sum())
                .collect()
        };
        let alpha = self.a.iter().map(|r| times_gamma(r)).collect();
        let mhat: Vec<f64> = self.b.iter().zip(self.btilde).map(|(m, e)| m - e).collect();
        RosenbrockStandard {
            alpha,
            b: times_gamma(self.b),
            bhat: times_gamma(&mhat),
            gamma: g,
        }
    }
}

const R61: f64 = -7.502846399306121;
const R62: f64 = 2.561846144803919;
const R63: f64 = -11.627539656261098;
const R64: f64 = -0.18268767659942256;
const R65: f64 = 0.030198172008377946;

/// Rodas5P: 8 stages, order 5 with an order-4 estimate, stiffly accurate, with a
/// stiff-aware order-4 dense output.
pub static RODAS5P_TABLEAU: RosenbrockTableau = RosenbrockTableau {
    name: "rodas5p",
    order: 5,
    embedded_order: 4,
    gamma: 0.21193756319429014,
    a: &[
        &[],
        &[3.0],
        &[2.849394379747939, 0.45842242204463923],
        &[-6.954028509809101, 2.489845061869568, -10.358996098473584],
        &[2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641],
        &[R61, R62, R63, R64, R65],
        &[R61, R62, R63, R64, R65, 1.0],
        &[R61, R62, R63, R64, R65, 1.0, 1.0],
    ],
    cm: &[
        &[],
        &[-14.155112264123755],
        &[-17.97296035885952, -2.859693295451294],
        &[147.12150275711716, -1.41221402718213, 71.68940251302358],
        &[165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306],
        &[24.854864614690072, -3.0009227002832186, 47.4931110020768, 5.5814197821558125, -0.6610691825249471],
        &[
            30.91273214028599,
            -3.1208243349937974,
            77.79954646070892,
            34.28646028294783,
            -19.097331116725623,
            -28.087943162872662,
        ],
        &[
            37.80277123390563,
            -3.2571969029072276,
            112.26918849496327,
            66.9347231244047,
            -40.06618937091002,
            -54.66780262877968,
            -9.48861652309627,
        ],
    ],
    c: &[
        0.0,
        0.6358126895828704,
        0.4095798393397535,
        0.9769306725060716,
        0.4288403609558664,
        1.0,
        1.0,
        1.0,
    ],
    d: &[
        0.21193756319429014,
        -0.42387512638858027,
        -0.3384627126235924,
        1.8046452872882734,
        2.325825639765069,
        0.0,
        0.0,
        0.0,
    ],
    b: &[R61, R62, R63, R64, R65, 1.0, 1.0, 1.0],
    btilde: &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
    dense: &[
        &[
            25.948786856663858,
            -2.5579724845846235,
            10.433815404888879,
            -2.3679251022685204,
            0.524948541321073,
            1.1241088310450404,
            0.4272876194431874,
            -0.17202221070155493,
        ],
        &[
            -9.91568850695171,
            -0.9689944594115154,
            3.0438037242978453,
            -24.495224566215796,
            20.176138334709044,
            15.98066361424651,
            -6.789040303419874,
            -6.710236069923372,
        ],
        &[
            11.419903575922262,
            2.8879645146136994,
            72.92137995996029,
            80.12511834622643,
            -52.072871366152654,
            -59.78993625266729,
            -0.15582684282751913,
            4.883087185713722,
        ],
    ],
    source: "Steinebach, Construction of Rosenbrock-Wanner method Rodas5P and numerical benchmarks within the Julia Differential Equations package, BIT 63 (2023); coefficients in the transformed form as tabulated in OrdinaryDiffEq.jl",
};

const A51: f64 = 1.221224509226641;
const A52: f64 = 6.019134481288629;
const A53: f64 = 12.53708332932087;
const A54: f64 = -0.6878860361058950;

/// RODAS (Hairer & Wanner): 6 stages, order 4 with an order-3 estimate, stiffly
/// accurate, with its order-3 dense output. Its stability function stays positive far
/// out on the negative axis (R(−10⁸) = 8.8e-8, where Rodas5P's is −1.25e-7): very
/// stiff components decay without changing sign.
pub static RODAS4_TABLEAU: RosenbrockTableau = RosenbrockTableau {
    name: "rodas4",
    order: 4,
    embedded_order: 3,
    gamma: 0.25,
    a: &[
        &[],
        &[1.544],
        &[0.9466785280815826, 0.2557011698983284],
        &[3.314825187068521, 2.896124015972201, 0.9986419139977817],
        &[A51, A52, A53, A54],
        &[A51, A52, A53, A54, 1.0],
    ],
    cm: &[
        &[],
        &[-5.6688],
        &[-2.430093356833875, -0.2063599157091915],
        &[-0.1073529058151375, -9.594562251023355, -20.47028614809616],
        &[7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160],
        &[
            8.083246795921522,
            -7.981132988064893,
            -31.52159432874371,
            16.31930543123136,
            -6.058818238834054,
        ],
    ],
    c: &[0.0, 0.386, 0.21, 0.63, 1.0, 1.0],
    d: &[0.25, -0.1043, 0.1035, -0.3620000000000023e-01, 0.0, 0.0],
    b: &[A51, A52, A53, A54, 1.0, 1.0],
    btilde: &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
    dense: &[
        &[
            10.12623508344586,
            -7.487995877610167,
            -34.80091861555747,
            -7.992771707568823,
            1.025137723295662,
            0.0,
        ],
        &[
            -0.6762803392801253,
            6.087714651680015,
            16.43084320892478,
            24.76722511418386,
            -6.594389125716872,
            0.0,
        ],
        &[0.0; 6],
    ],
    source: "Hairer & Wanner, Solving ODEs II, §IV.7 (Table 7.5) and their code rodas.f (METH = 1): coefficients of RODAS in the transformed form, with its dense output",
};
