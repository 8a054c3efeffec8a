//! The thesis's open question with data: for every pair of the 118 classes of 7-cell
//! topologies and every pair of a seeded sample of 300 of the 2,110 ten-cell classes, the
//! similarity distance against the differences of max force, travel, stiffness and MCLU
//! (forced unit springs). Prints the README's tables (markdown) and writes the plot.
//!
//! `cargo run --release -p cellarray-studio --example similarity_study -- docs/similarity.svg`

use cellarray_studio::pictures;
use cellarray_studio::studies::similarity::{study, Arrays, Study, PROPERTIES};

fn table(s: &Study) {
    println!(
        "\nN = {}: {} arrays, {} pairs. Spearman ρ of the distance with |Δ|: {}\n",
        s.cells,
        s.arrays,
        s.pairs,
        PROPERTIES
            .iter()
            .zip(s.spearman)
            .map(|(p, r)| format!("{p} {r:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!("| distance | pairs | mean \\|Δ max force\\| | mean \\|Δ travel\\| | mean \\|Δ stiffness\\| | mean \\|Δ MCLU\\| | equal max force, travel, stiffness, MCLU |");
    println!("|---:|---:|---:|---:|---:|---:|---|");
    for a in &s.by_distance {
        let m = a.mean_difference;
        let eq = a.equal.map(|x| format!("{:.0} %", 100.0 * x)).join(", ");
        println!(
            "| {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {eq} |",
            a.distance, a.pairs, m[0], m[1], m[2], m[3]
        );
    }
    println!(
        "\n(means over the arrays: max force {:.3}, travel {:.3}, stiffness {:.3}, MCLU {:.3})",
        s.mean_value[0], s.mean_value[1], s.mean_value[2], s.mean_value[3]
    );
}

fn main() {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "similarity.svg".into());
    let t = std::time::Instant::now();
    let seven = study(7, Arrays::All).expect("the sweep's spring");
    let ten = study(
        10,
        Arrays::Sample {
            arrays: 300,
            seed: 31,
        },
    )
    .expect("the sweep's spring");
    table(&seven);
    table(&ten);
    let svg =
        pictures::similarity::svg(&[("N = 7, all pairs", &seven), ("N = 10, 300 sampled", &ten)])
            .expect("the plot draws");
    cellarray::files::write_whole(std::path::Path::new(&out), svg.as_bytes())
        .expect("write the plot");
    eprintln!("wrote {out} in {:.1} s", t.elapsed().as_secs_f64());
}
