//! The design-space plots: a small run marks its Pareto front and Fig. 33 arrays and
//! greys out the points a filter dropped; above 50,000 points the plot is binned, so all
//! 2,681,903 fourteen-cell topologies' worth of points give an SVG of a few MB; a CSV
//! without the needed columns is an error that names them.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use cellarray_studio::pictures::design::{self, Design, DesignPoint};

fn point(i: usize) -> DesignPoint {
    // a deterministic cloud
    let a = (i as f64 * 0.618_033_988_7).fract();
    let b = (i as f64 * 0.414_213_562_3).fract();
    DesignPoint {
        max_force: 1.0 + 13.0 * a,
        travel: 0.1 + 10.0 * b * (1.0 - a),
        stiffness: 0.1 + a * a * 5.0,
        mclu: 1 + (i % 5) as u32,
        distance: None,
        kept: i.is_multiple_of(3),
        fig33: None,
    }
}

#[test]
fn all_fourteen_cell_topologies_plot_in_a_few_megabytes() {
    let d = Design {
        points: (0..2_681_903).map(point).collect(),
        filtered: true,
    };
    let svg = design::force_travel_svg(&d, "14 cells").unwrap();
    eprintln!("2,681,903 points: an SVG of {} bytes", svg.len());
    assert!(svg.len() < 4_000_000, "{} bytes", svg.len());
    assert!(svg.contains("binned"));
    // one mark per bin at most, not one per point
    let rects = svg.matches("<rect").count();
    assert!(rects <= 150 * 100 + 50, "{rects} rects");
    assert!(rects > 1000, "{rects} rects: the density is drawn");
}

#[test]
fn a_small_run_marks_the_front_the_kept_points_and_fig33() {
    let csv = "fingerprint,stiffness,max_force,free_displacement,travel,mclu,variance_normalized,masses,layers\n\
               \"[# | F ; 4 | #]\",4,4,1,0.5,4,0.0625,2,1\n\
               \"[# | 1 | 1 | 1 | 1 ; 1 | 1 | 1 | 1 | #]\",0.25,1,4,2,1,0.0625,5,4\n\
               \"[# | 7 | 1 ; 3 | 1 | #]\",0.75,1.5,2,1,1,0.1,3,2\n\
               \"[# | 3 | 3 ; 2 | 2 | #]\",1,2,2,1,2,0.0625,3,2\n";
    let keep = |h: &[String], v: &[f64]| {
        let k = h.iter().position(|c| c == "mclu").unwrap();
        v[k] >= 2.0
    };
    let d = design::read_csv(csv.as_bytes(), "t.csv", Some(&keep)).unwrap();
    assert_eq!(d.points.len(), 4);
    assert_eq!(d.points.iter().filter(|p| p.kept).count(), 2);
    let labels: Vec<Option<u8>> = d.points.iter().map(|p| p.fig33).collect();
    assert_eq!(labels, vec![Some(0), Some(1), Some(3), Some(2)]);
    // front: A (4, 0.5), C (2, 1), B (1, 2); D (1.5, 1) is dominated by C
    assert_eq!(design::pareto(&d.points), vec![0, 3, 1]);
    let svg = design::force_travel_svg(&d, "4 cells").unwrap();
    for s in [
        "Pareto front (3 topologies, 3 distinct)",
        "Fig. 33 A",
        "Fig. 33 D",
        "not kept by --where",
        "MCLU 4",
    ] {
        assert!(svg.contains(s), "{s}");
    }
    let dir = std::env::temp_dir().join(format!("studio_design_{}", std::process::id()));
    let paths = design::plot(&d, "4 cells", &dir).unwrap();
    assert_eq!(paths.len(), 2);
    assert!(std::fs::read_to_string(&paths[1])
        .unwrap()
        .contains("stiffness"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_csv_without_the_columns_is_an_error_naming_them() {
    let e = design::read_csv(
        "fingerprint,stiffness\n\"[# | 1 ; 1 | #]\",1\n".as_bytes(),
        "x.csv",
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("x.csv") && e.contains("max_force, travel, mclu"),
        "{e}"
    );
    let e = design::read_csv(
        "fingerprint,max_force,travel,stiffness,mclu\n\"[# | 1 ; 1 | #]\",1,oops,1,1\n".as_bytes(),
        "y.csv",
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("y.csv:2") && e.contains("oops") && e.contains("travel"),
        "{e}"
    );
}

#[test]
fn a_run_with_distances_is_coloured_by_distance() {
    let d = Design {
        points: (0..200)
            .map(|i| DesignPoint {
                distance: Some((i % 4) as u32),
                ..point(i)
            })
            .collect(),
        filtered: false,
    };
    let svg = design::force_travel_svg(&d, "near").unwrap();
    for k in 0..4 {
        assert!(svg.contains(&format!("distance {k}")), "distance {k}");
    }
    assert!(!svg.contains("MCLU"));
    // the CSV's distance column is read back
    let csv = "fingerprint,stiffness,max_force,free_displacement,travel,mclu,variance_normalized,masses,layers,distance\n\
               \"[# | 1 ; 1 | #]\",1,1,1,0.5,1,0.25,2,1,2\n";
    let d = design::read_csv(csv.as_bytes(), "t.csv", None).unwrap();
    assert_eq!(d.points[0].distance, Some(2));
}
