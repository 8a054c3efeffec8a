//! `cellc fmt`: rewrites files in the canonical layout, `--check` lists the files that would
//! change and exits 1, and a file that does not parse or is not UTF-8 is left untouched.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

#[path = "support/cellc_cli.rs"]
mod cellc_cli;

use cellc_cli::{cellc, scratch, text, write};

const MESSY: &str =
    "// a spring\ncell S{param k=2;force=k*(xR-xL);}\narray A{cell=S;fingerprint=[#|1;1|#];}\n";
const TIDY: &str = "// a spring\ncell S {\n    param k = 2;\n    force = k*(xR - xL);\n}\n\n\
                    array A {\n    cell = S;\n    fingerprint = [# | 1 ; 1 | #];\n}\n";

#[test]
fn check_lists_the_files_that_would_change_and_fmt_rewrites_them() {
    let d = scratch("fmt", "rewrite");
    let messy = write(&d, "messy.cell", MESSY);
    let tidy = write(&d, "tidy.cell", TIDY);
    let o = cellc(&["fmt", "--check", &messy, &tidy]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert_eq!(text(&o.stdout), format!("{messy}\n"));
    assert!(
        text(&o.stderr).contains("1 file would be reformatted"),
        "{}",
        text(&o.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(&messy).unwrap(),
        MESSY,
        "--check wrote"
    );

    let o = cellc(&["fmt", &messy, &tidy]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(std::fs::read_to_string(&messy).unwrap(), TIDY);
    let o = cellc(&["fmt", "--check", &messy, &tidy]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(text(&o.stdout), "");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_file_with_syntax_errors_is_refused_with_its_diagnostics_and_untouched() {
    let d = scratch("fmt", "broken");
    let body = "cell S {\n  force = ;\n}\n";
    let broken = write(&d, "broken.cell", body);
    let o = cellc(&["fmt", &broken]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("broken.cell:2:"), "{err}");
    assert!(err.contains("left as it was"), "{err}");
    assert_eq!(std::fs::read_to_string(&broken).unwrap(), body);

    let latin1 = d.join("latin1.cell");
    std::fs::write(&latin1, b"// caf\xe9\ncell S { force = 1; }\n").unwrap();
    let o = cellc(&["fmt", latin1.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("is not UTF-8"),
        "{}",
        text(&o.stderr)
    );
    assert_eq!(
        std::fs::read(&latin1).unwrap(),
        b"// caf\xe9\ncell S { force = 1; }\n"
    );
    let _ = std::fs::remove_dir_all(&d);
}
