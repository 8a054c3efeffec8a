//! Fuzzing the `cellc` binary's files and standard streams: random commands that write an
//! output are pointed at device nodes (a `/dev/null` and a `/dev/full` made with `mknod`
//! in a scratch folder), named pipes with a reader, symlinks (to a file, to a missing
//! file, chained, to `/proc/self/fd/1`), folders and missing folders; commands that read a
//! file are given `/dev/zero`, a named pipe without a writer and a folder; standard output
//! and error are a pipe read to the end, a pipe closed at once, or `/dev/full`.
//!
//! A finding: a run that does not end within its guard (a hang, or reading a device until
//! memory runs out), an exit other than 0 or 1 (a panic's 2, an abort's signal), "internal
//! error" on stderr, a device, pipe or symlink replaced by a regular file, a `.partial`
//! left next to a node, a folder made on the way to an output, and `/dev/full` as an output
//! or as standard output accepted with exit 0.

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::{Finding, Rng};

/// A bounded campaign of `runs` runs of the binary `cellc` (in `root`, the repository),
/// with scratch files under `work`.
pub struct IoConfig {
    pub cellc: PathBuf,
    pub root: PathBuf,
    pub work: PathBuf,
    pub seed: u64,
    pub runs: usize,
    /// How long one run may take before it counts as hung.
    pub guard: Duration,
}

/// Commands that write a file, with `{}` where the output path goes.
const WRITERS: &[&[&str]] = &[
    &[
        "simulate",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--t-end",
        "0.01",
        "--dt",
        "1e-3",
        "--out",
        "{}",
    ],
    &[
        "simulate",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--t-end",
        "0.01",
        "--dt",
        "1e-3",
        "--plot",
        "{}",
    ],
    &[
        "simulate",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--t-end",
        "0.01",
        "--dt",
        "1e-3",
        "--final-state",
        "{}",
    ],
    &[
        "moment-arms",
        "examples/arm26.cell",
        "--model",
        "Arm26",
        "--coord",
        "phi",
        "--range",
        "60:80:10",
        "--degrees",
        "--csv",
        "{}",
    ],
    &[
        "moment-arms",
        "examples/arm26.cell",
        "--model",
        "Arm26",
        "--coord",
        "phi",
        "--range",
        "60:80:10",
        "--degrees",
        "--plot",
        "{}",
    ],
    &[
        "emit",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--target",
        "rust",
        "--out",
        "{}",
    ],
    &[
        "emit",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--target",
        "fmu",
        "--out",
        "{}",
    ],
    &[
        "draw",
        "--fingerprint",
        "[# | 3 | 1 ; 2 | 1 | #]",
        "--out",
        "{}",
    ],
    &[
        "report",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--out",
        "{}",
    ],
];

/// Commands that read a file, with `{}` where the input path goes.
const READERS: &[&[&str]] = &[
    &["check", "{}"],
    &["draw", "--list", "{}", "--out", "/dev/null"],
    &[
        "linearize",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--at",
        "{}",
    ],
    &["enumerate", "3", "--analyze", "--cells", "{}"],
    &[
        "simulate",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--t-end",
        "0.01",
        "--init",
        "{}",
    ],
];

/// Commands that write much to standard output or standard error.
const TALKERS: &[&[&str]] = &[
    &[
        "moment-arms",
        "examples/arm26.cell",
        "--model",
        "Arm26",
        "--coord",
        "phi",
        "--range",
        "0:150:0.5",
        "--degrees",
    ],
    &["explain", "--list"],
    &["enumerate", "10"],
    &[
        "simulate",
        "examples/thesis6.cell",
        "--model",
        "Thesis6",
        "--t-end",
        "0.2",
        "--dt",
        "1e-3",
    ],
    &["check", "{bad}"],
];

/// What an output path is made to be before the run.
#[derive(Clone, Copy, Debug)]
enum Out {
    Null,
    Full,
    Fifo,
    LinkToFile,
    LinkToMissing,
    LinkChain,
    LinkToStdout,
    MissingFolder,
    Folder,
    Regular,
}

const OUTS: &[Out] = &[
    Out::Null,
    Out::Full,
    Out::Fifo,
    Out::LinkToFile,
    Out::LinkToMissing,
    Out::LinkChain,
    Out::LinkToStdout,
    Out::MissingFolder,
    Out::Folder,
    Out::Regular,
];

/// What an input path is.
#[derive(Clone, Copy, Debug)]
enum In {
    Zero,
    FifoWithoutWriter,
    Folder,
}

/// What standard output or error is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Stream {
    Read,
    Closed,
    Full,
}

/// Run the campaign; its findings, each with the command line as its input.
pub fn io_campaign(cfg: &IoConfig) -> Vec<Finding> {
    let mut rng = Rng::new(cfg.seed);
    let mut findings = Vec::new();
    let _ = std::fs::remove_dir_all(&cfg.work);
    for k in 0..cfg.runs {
        let dir = cfg.work.join(format!("run{k}"));
        if std::fs::create_dir_all(&dir).is_err() {
            break;
        }
        let r = match rng.below(3) {
            0 => write_run(cfg, &mut rng, &dir),
            1 => read_run(cfg, &mut rng, &dir),
            _ => stream_run(cfg, &mut rng, &dir),
        };
        if let Err(f) = r {
            findings.push(f);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    let _ = std::fs::remove_dir_all(&cfg.work);
    findings
}

fn mknod(p: &Path, minor: u32) -> bool {
    Command::new("mknod")
        .arg(p)
        .args(["c", "1", &minor.to_string()])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn mkfifo(p: &Path) -> bool {
    Command::new("mkfifo")
        .arg(p)
        .status()
        .is_ok_and(|s| s.success())
}

/// The output path for `kind` in `dir`, made; `None` when it cannot be made here.
fn make_out(kind: Out, dir: &Path) -> Option<PathBuf> {
    use std::os::unix::fs::symlink;
    let p = dir.join("out");
    let ok = match kind {
        Out::Null => mknod(&p, 3),
        Out::Full => mknod(&p, 7),
        Out::Fifo => mkfifo(&p),
        Out::LinkToFile => {
            std::fs::write(dir.join("target"), "old").is_ok() && symlink("target", &p).is_ok()
        }
        Out::LinkToMissing => symlink(dir.join("target"), &p).is_ok(),
        Out::LinkChain => {
            std::fs::write(dir.join("target"), "old").is_ok()
                && symlink("target", dir.join("middle")).is_ok()
                && symlink("middle", &p).is_ok()
        }
        Out::LinkToStdout => symlink("/proc/self/fd/1", &p).is_ok(),
        Out::MissingFolder => return Some(dir.join("missing/out")),
        Out::Folder => std::fs::create_dir(&p).is_ok(),
        Out::Regular => std::fs::write(&p, "old").is_ok(),
    };
    ok.then_some(p)
}

/// One of the command templates.
fn pick_args(rng: &mut Rng, from: &'static [&'static [&'static str]]) -> &'static [&'static str] {
    from[rng.below(from.len())]
}

fn args_with(template: &[&str], path: &str) -> Vec<String> {
    template.iter().map(|a| a.replace("{}", path)).collect()
}

/// What a run gave.
struct Ran {
    code: Option<i32>,
    stderr: String,
}

/// Run `cellc args` with the given streams, reading a named pipe `fifo` (if any) to its
/// end meanwhile; `Err` when it outlives the guard.
fn run(
    cfg: &IoConfig,
    args: &[String],
    stdout: Stream,
    stderr: Stream,
    fifo: Option<&Path>,
) -> Result<Ran, String> {
    let stream = |s: Stream| match s {
        Stream::Full => std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .map(Stdio::from)
            .unwrap_or_else(|_| Stdio::null()),
        _ => Stdio::piped(),
    };
    let mut child = Command::new(&cfg.cellc)
        .args(args)
        .current_dir(&cfg.root)
        .stdin(Stdio::null())
        .stdout(stream(stdout))
        .stderr(stream(stderr))
        .spawn()
        .map_err(|e| format!("cannot run cellc: {e}"))?;
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let reader = match fifo {
        Some(p) => {
            Some(read_fifo(p, done.clone()).map_err(|e| format!("cannot read the pipe: {e}"))?)
        }
        None => None,
    };
    let drain = |pipe: Option<Box<dyn std::io::Read + Send>>, s: Stream| {
        pipe.map(|mut r| {
            std::thread::spawn(move || {
                let mut v = Vec::new();
                if s == Stream::Read {
                    let _ = r.read_to_end(&mut v);
                }
                drop(r);
                v
            })
        })
    };
    let out = drain(
        child
            .stdout
            .take()
            .map(|p| Box::new(p) as Box<dyn std::io::Read + Send>),
        stdout,
    );
    let err = drain(
        child
            .stderr
            .take()
            .map(|p| Box::new(p) as Box<dyn std::io::Read + Send>),
        stderr,
    );
    let start = Instant::now();
    let finish = |done: &std::sync::atomic::AtomicBool| {
        done.store(true, std::sync::atomic::Ordering::SeqCst)
    };
    let status = loop {
        if let Ok(Some(s)) = child.try_wait() {
            break s;
        }
        if start.elapsed() > cfg.guard {
            let _ = child.kill();
            let _ = child.wait();
            finish(&done);
            return Err(format!("still running after {:?}: hung", cfg.guard));
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    finish(&done);
    if let Some(r) = reader {
        let _ = r.join();
    }
    let _ = out.map(|t| t.join());
    let stderr = err
        .and_then(|t| t.join().ok())
        .map(|v| String::from_utf8_lossy(&v).into_owned())
        .unwrap_or_default();
    Ok(Ran {
        code: status.code(),
        stderr,
    })
}

/// Read named pipe `p` until `done` and no writer is left, never blocking: opened
/// `O_NONBLOCK` (so that cellc, which may replace the pipe instead of writing to it, cannot
/// leave the reader waiting). Gives the number of bytes read.
fn read_fifo(
    p: &Path,
    done: std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> std::io::Result<std::thread::JoinHandle<usize>> {
    use std::io::Read;
    use std::os::unix::fs::OpenOptionsExt;
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(p)?;
    Ok(std::thread::spawn(move || {
        let mut n = 0;
        let mut buf = [0u8; 1 << 14];
        loop {
            match f.read(&mut buf) {
                Ok(k) if k > 0 => n += k,
                Err(e) if e.kind() != std::io::ErrorKind::WouldBlock => break,
                _ if done.load(std::sync::atomic::Ordering::SeqCst) => break,
                _ => std::thread::sleep(Duration::from_millis(5)),
            }
        }
        n
    }))
}

/// The oracles every run shares: it ended with 0 or 1 and without "internal error".
fn common(ran: &Ran) -> Result<(), String> {
    match ran.code {
        Some(0 | 1) => {}
        c => {
            return Err(format!(
                "exit {c:?} (a panic or a signal); stderr: {}",
                ran.stderr
            ))
        }
    }
    if ran.stderr.contains("internal error") || ran.stderr.contains("panicked") {
        return Err(format!("internal error: {}", ran.stderr));
    }
    Ok(())
}

fn finding(args: &[String], what: String) -> Finding {
    Finding {
        what,
        input: format!("cellc {}", args.join(" ")),
    }
}

fn write_run(cfg: &IoConfig, rng: &mut Rng, dir: &Path) -> Result<(), Finding> {
    let kind = *rng.pick(OUTS);
    let Some(out) = make_out(kind, dir) else {
        return Ok(()); // e.g. not root: no device nodes
    };
    let args = args_with(pick_args(rng, WRITERS), &out.display().to_string());
    let fifo = matches!(kind, Out::Fifo).then_some(out.as_path());
    let ran = run(cfg, &args, Stream::Read, Stream::Read, fifo)
        .map_err(|e| finding(&args, format!("{kind:?}: {e}")))?;
    let check = || -> Result<(), String> {
        common(&ran)?;
        let node = std::fs::symlink_metadata(&out).map(|m| m.file_type()).ok();
        let kept = match kind {
            Out::Null | Out::Full => node.is_some_and(|t| t.is_char_device()),
            Out::Fifo => node.is_some_and(|t| t.is_fifo()),
            Out::LinkToFile | Out::LinkToMissing | Out::LinkChain | Out::LinkToStdout => {
                node.is_some_and(|t| t.is_symlink())
            }
            Out::MissingFolder => !dir.join("missing").exists(),
            Out::Folder => node.is_some_and(|t| t.is_dir()),
            Out::Regular => true,
        };
        if !kept {
            return Err(match kind {
                Out::MissingFolder => "a folder was made on the way to the output".to_string(),
                _ => format!("{kind:?}: the output node was replaced ({node:?})"),
            });
        }
        if matches!(kind, Out::Null | Out::Full | Out::Fifo) && dir.join("out.partial").exists() {
            return Err(format!("{kind:?}: a .partial was left next to the node"));
        }
        if matches!(kind, Out::Full | Out::MissingFolder | Out::Folder) && ran.code != Some(1) {
            return Err(format!("{kind:?}: accepted with exit {:?}", ran.code));
        }
        Ok(())
    };
    check().map_err(|e| finding(&args, e))
}

fn read_run(cfg: &IoConfig, rng: &mut Rng, dir: &Path) -> Result<(), Finding> {
    let kind = *rng.pick(&[In::Zero, In::FifoWithoutWriter, In::Folder]);
    let path = match kind {
        In::Zero => PathBuf::from("/dev/zero"),
        In::FifoWithoutWriter => {
            let p = dir.join("in");
            if !mkfifo(&p) {
                return Ok(());
            }
            p
        }
        In::Folder => dir.to_path_buf(),
    };
    let args = args_with(pick_args(rng, READERS), &path.display().to_string());
    let ran = run(cfg, &args, Stream::Read, Stream::Read, None)
        .map_err(|e| finding(&args, format!("{kind:?}: {e}")))?;
    common(&ran).map_err(|e| finding(&args, e))?;
    if ran.code != Some(1) {
        return Err(finding(
            &args,
            format!("{kind:?}: accepted with exit {:?}", ran.code),
        ));
    }
    Ok(())
}

fn stream_run(cfg: &IoConfig, rng: &mut Rng, dir: &Path) -> Result<(), Finding> {
    let bad = dir.join("bad.cell");
    let body: String = (0..300)
        .map(|i| format!("cell C{i} {{ force = ; }}\n"))
        .collect();
    if std::fs::write(&bad, body).is_err() {
        return Ok(());
    }
    let args = args_with(pick_args(rng, TALKERS), "")
        .into_iter()
        .map(|a| a.replace("{bad}", &bad.display().to_string()))
        .collect::<Vec<_>>();
    let streams = [Stream::Read, Stream::Closed, Stream::Full];
    let (out, err) = (*rng.pick(&streams), *rng.pick(&streams));
    let ran = run(cfg, &args, out, err, None)
        .map_err(|e| finding(&args, format!("stdout {out:?}, stderr {err:?}: {e}")))?;
    let ctx = |e: String| finding(&args, format!("stdout {out:?}, stderr {err:?}: {e}"));
    common(&ran).map_err(ctx)?;
    // a full standard output is an error, unless the command failed first (a bad model)
    let wrote_out = !args[0].starts_with("check");
    if out == Stream::Full && wrote_out && ran.code != Some(1) {
        return Err(ctx(format!(
            "stdout /dev/full accepted with exit {:?}",
            ran.code
        )));
    }
    Ok(())
}
