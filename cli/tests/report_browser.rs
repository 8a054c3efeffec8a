//! The design report in a real headless browser (Debian's `chromium`, which the test
//! command installs): the page loads with no console message at all (an error, or a
//! request the page's content security policy blocks, would print one), every image
//! renders (the page marks `data-images-rendered="k/n"` on its root once loaded), a
//! screenshot is not blank, and the numbers on the page are those of
//! `cellc analyze --format json` for the same model. The browser's own name resolution is
//! switched off, so nothing can leave the machine.
//!
//! Without chromium the test says so loudly and passes, unless `CELLARRAY_REQUIRE_BROWSER=1`
//! (set by `scripts/test` when it could install chromium), when it fails.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[path = "support/cellc_cli.rs"]
mod cellc_cli;
use cellc_cli::{cellc, root, scratch, text};

fn chromium() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("CELLARRAY_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .flat_map(|d| ["chromium", "chromium-browser"].map(|n| d.join(n)))
        .find(|p| p.is_file())
}

/// Run chromium headless on `url` with a fresh profile; gives (stdout, stderr).
fn run_chromium(bin: &Path, profile: &Path, extra: &[String], url: &str) -> (String, String) {
    let mut cmd = Command::new(bin);
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--enable-logging=stderr",
        "--v=0",
        "--host-resolver-rules=MAP * ~NOTFOUND",
        "--virtual-time-budget=5000",
    ])
    .arg(format!("--user-data-dir={}", profile.display()))
    .args(extra)
    .arg(url);
    // files, not pipes: chromium logs a lot, and a full pipe would stall it
    let out_path = profile.with_extension("stdout");
    let err_path = profile.with_extension("stderr");
    cmd.stdout(Stdio::from(
        std::fs::File::create(&out_path).expect("stdout file"),
    ))
    .stderr(Stdio::from(
        std::fs::File::create(&err_path).expect("stderr file"),
    ))
    .stdin(Stdio::null());
    let mut child = cmd.spawn().expect("start chromium");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("chromium did not finish within 120 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    (
        std::fs::read_to_string(&out_path).unwrap_or_default(),
        std::fs::read_to_string(&err_path).unwrap_or_default(),
    )
}

/// `data-key="k" data-value="v"` pairs and the element's text, from the DOM.
fn numbers(dom: &str) -> Vec<(String, f64, String)> {
    let mut out = Vec::new();
    for part in dom.split("data-key=\"").skip(1) {
        let key = part.split('"').next().unwrap().to_string();
        let value: f64 = part
            .split("data-value=\"")
            .nth(1)
            .and_then(|v| v.split('"').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no data-value for {key}"));
        let shown = part
            .split('>')
            .nth(1)
            .unwrap_or("")
            .split('<')
            .next()
            .unwrap_or("")
            .to_string();
        out.push((key, value, shown));
    }
    out
}

fn check_model(bin: &Path, dir: &Path, file: &str, model: &str) {
    let html = dir.join(format!("{model}.html"));
    let o = cellc(&[
        "report",
        file,
        "--model",
        model,
        "--out",
        &html.display().to_string(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(
        !page.contains("http://") && !page.contains("https://"),
        "no link leaves the page"
    );
    let url = format!("file://{}", html.canonicalize().unwrap().display());
    // load: console, images, numbers
    let (dom, log) = run_chromium(
        bin,
        &dir.join(format!("profile-{model}")),
        &["--dump-dom".into()],
        &url,
    );
    let console: Vec<&str> = log.lines().filter(|l| l.contains(":CONSOLE")).collect();
    assert!(
        console.is_empty(),
        "{model}: console messages:\n{}",
        console.join("\n")
    );
    let rendered = dom
        .split("data-images-rendered=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .unwrap_or_else(|| panic!("{model}: the page did not load (no DOM):\n{log}"));
    let (k, n) = rendered.split_once('/').expect("k/n");
    assert!(
        n.parse::<usize>().unwrap() >= 4,
        "{model}: {rendered} images"
    );
    assert_eq!(k, n, "{model}: only {rendered} images rendered");
    // numbers against cellc analyze --format json
    let o = cellc(&["analyze", file, "--model", model, "--format", "json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let json: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    let nums = numbers(&dom);
    let mut compared = 0;
    for (key, value, shown) in &nums {
        // `wfff.0.max_force`: a path into the JSON, array elements by index
        let mut at = Some(&json);
        for part in key.split('.') {
            at = at.and_then(|v| match part.parse::<usize>() {
                Ok(i) => v.get(i),
                Err(_) => v.get(part),
            });
        }
        let Some(j) = at.and_then(|v| v.as_f64()) else {
            continue;
        };
        // equal but for serde_json's float parsing (not exactly round-trip without its
        // `float_roundtrip` feature: within an ulp or two)
        assert!(
            (*value - j).abs() <= 4.0 * f64::EPSILON * j.abs(),
            "{model}: {key} on the page {value}, analyze says {j}"
        );
        let s: f64 = shown
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("{key}: `{shown}` is not a number"));
        assert!(
            (s - j).abs() <= 1e-5 * j.abs().max(1e-12),
            "{model}: {key} shown as {shown}, is {j}"
        );
        compared += 1;
    }
    // the ten properties, every worst-first-failure row (3 numbers) and broadcast row (4)
    let rows = json["wfff"].as_array().unwrap().len() * 3
        + json["broadcast"].as_array().unwrap().len() * 4;
    assert_eq!(compared, 10 + rows, "{model}: {nums:?}");
    // the state-space sizes against cellc matrices
    let o = cellc(&["matrices", file, "--model", model, "--format", "json"]);
    let m: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    let get = |k: &str| nums.iter().find(|n| n.0 == k).map(|n| n.1).unwrap();
    assert_eq!(get("states"), m["states"].as_array().unwrap().len() as f64);
    assert_eq!(
        get("nnz_A"),
        m["A"]["entries"].as_array().unwrap().len() as f64
    );
    // a screenshot that is not blank
    let png = dir.join(format!("{model}.png"));
    let (_, log) = run_chromium(
        bin,
        &dir.join(format!("profile-{model}-shot")),
        &[
            format!("--screenshot={}", png.display()),
            "--window-size=1100,1600".into(),
        ],
        &url,
    );
    let bytes =
        std::fs::read(&png).unwrap_or_else(|e| panic!("{model}: no screenshot ({e}):\n{log}"));
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("a frame");
    let ch = info.color_type.samples();
    let px = &buf[..info.buffer_size()];
    let dark = px
        .chunks(ch)
        .filter(|p| (p[0] as u32 + p[1] as u32 + p[2] as u32) < 384)
        .count();
    let total = px.len() / ch;
    assert!(
        dark * 200 > total,
        "{model}: the screenshot is blank ({dark} dark of {total} pixels)"
    );
}

#[test]
fn the_report_loads_renders_and_shows_the_analysis_numbers() {
    let Some(bin) = chromium() else {
        if std::env::var("CELLARRAY_REQUIRE_BROWSER").is_ok_and(|v| v == "1") {
            panic!("chromium is required (CELLARRAY_REQUIRE_BROWSER=1) but not found");
        }
        eprintln!("\n**********\nSKIPPED: the report's browser test needs chromium (apt-get install chromium); not found\n**********\n");
        return;
    };
    let _ = root();
    let dir = scratch("report", "browser");
    check_model(&bin, &dir, "examples/analysis.cell", "TenCells");
    check_model(&bin, &dir, "examples/analysis.cell", "Solenoid18");
    let _ = std::fs::remove_dir_all(&dir);
}
