//! The data of the Haeufle et al. supplement that the arm's experiments use (its Table 6,
//! Table 2, the rod task's EP and CPG, Table 4's optimal CE lengths and the CPG's phases):
//! one copy, included by the `arm26_tasks` example and by the tests that reduce it
//! (`#[path = ...] mod tables;`).

/// The six muscles of the arm.
pub const MUSCLES: [&str; 6] = ["MEF", "MEE", "MSA", "MSR", "BEFSA", "BEESR"];

/// One movement of Table 6: name, kp, and per EP (ψ°, φ°, co-contraction, switching time s).
pub type Movement = (&'static str, f64, [(f64, f64, f64, f64); 3]);

/// Table 6 of the supplement.
pub const TABLE6: [Movement; 4] = [
    (
        "1->4",
        0.27,
        [
            (76.4, 61.1, 0.10, 0.0),
            (42.3, 74.3, 0.077, 0.35),
            (37.3, 67.9, 0.28, 0.57),
        ],
    ),
    (
        "2->3",
        0.09,
        [
            (60.4, 70.5, 0.10, 0.0),
            (37.5, 77.5, 0.094, 0.43),
            (46.7, 74.3, 0.20, 0.63),
        ],
    ),
    (
        "4->1",
        0.92,
        [
            (36.4, 70.0, 0.10, 0.0),
            (54.3, 76.0, 0.38, 0.37),
            (75.9, 61.9, 0.5, 0.57),
        ],
    ),
    (
        "4->3",
        0.39,
        [
            (40.8, 69.2, 0.10, 0.0),
            (47.1, 75.9, 0.33, 0.19),
            (48.4, 73.4, 0.44, 0.41),
        ],
    ),
];

/// Table 2 of the supplement: the seven repetitions of the main movement, per repetition
/// (ψ°, φ°) of its initial, intermittent and target postures.
pub const TABLE2: [[(f64, f64); 3]; 7] = [
    [(76.03, 66.86), (76.03, 83.30), (39.91, 72.02)],
    [(78.20, 62.73), (78.26, 78.54), (40.52, 69.08)],
    [(76.44, 63.08), (76.45, 78.99), (36.36, 69.56)],
    [(76.44, 61.06), (76.45, 76.61), (37.28, 67.92)],
    [(74.67, 60.47), (74.67, 77.53), (34.88, 70.39)],
    [(74.42, 61.53), (74.43, 80.79), (33.94, 68.77)],
    [(73.26, 60.18), (73.26, 76.74), (33.75, 67.79)],
];

/// The rod task's EP: movement 1→4's first (ψ 76.4°, φ 61.1°, co-contraction 0.1, kp 0.27).
pub const ROD_EP: (f64, f64, f64, f64) = (76.4, 61.1, 0.1, 0.27);
/// The CPG's amplitude (eq 16) and the spread of its frequency across repetitions, Hz.
pub const ROD_CPG: (f64, f64) = (0.1, 0.2);

/// Each muscle's optimal CE length, m (Table 4, as `examples/arm26.cell` sets them): the
/// reflex term of eq 12 is scaled by it.
pub const L_CE_OPT: [f64; 6] = [0.092, 0.093, 0.134, 0.140, 0.151, 0.152];
/// The CPG's phase per muscle: 0 for the flexors and anteversion muscles, π for the others.
pub const CPG_PHASE: [f64; 6] = [
    0.0,
    std::f64::consts::PI,
    0.0,
    std::f64::consts::PI,
    0.0,
    std::f64::consts::PI,
];
