//! `skylane run --gui` in a real sumo-gui window, on a private Xvfb server the test starts
//! itself: the traces must be complete and a screenshot taken while the window is open
//! must show it drawn. Missing tools fail the test (never skip it) and say how to install
//! them; scripts/test.sh (run by .ci/run) installs them.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::*;

/// Fails, saying how to install it, unless `tool` is on PATH.
fn require(tool: &str, package: &str) {
    let path = std::env::var_os("PATH").unwrap_or_default();
    let found = std::env::split_paths(&path).any(|dir| dir.join(tool).is_file());
    assert!(
        found,
        "the GUI test needs `{tool}` (Debian package {package}), which is not on PATH; \
         install it with `apt-get install xvfb imagemagick` (scripts/test.sh, run by .ci/run, does)"
    );
}

/// An Xvfb server on a display of its own, killed when dropped (also when a test fails).
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    /// Starts Xvfb on the first free display from :90 on and waits for its socket.
    fn start() -> Xvfb {
        for number in 90..190 {
            let socket = PathBuf::from(format!("/tmp/.X11-unix/X{number}"));
            if Path::new(&format!("/tmp/.X{number}-lock")).exists() || socket.exists() {
                continue;
            }
            let display = format!(":{number}");
            // -br: a black root, so everything non-black on the screen is the window.
            let mut child = Command::new("Xvfb")
                .args([
                    &display,
                    "-screen",
                    "0",
                    "1280x800x24",
                    "-br",
                    "-nolisten",
                    "tcp",
                ])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("Xvfb starts");
            let deadline = Instant::now() + Duration::from_secs(10);
            while Instant::now() < deadline {
                if socket.exists() {
                    return Xvfb { child, display };
                }
                if child.try_wait().unwrap().is_some() {
                    // Another server took this display between the check and the start.
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
        panic!("could not start Xvfb on any display from :90 to :189");
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Data rows in a CSV file so far (0 while it is missing or has only its header).
fn data_rows(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .map(|text| text.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

/// The output of an ImageMagick command run on `image` (`{}` in `args`), trimmed.
fn magick(tool: &str, args: &[&str], image: &Path) -> String {
    let output = Command::new(tool)
        .args(args.iter().map(|arg| match *arg {
            "{}" => image.as_os_str(),
            other => other.as_ref(),
        }))
        .output()
        .unwrap_or_else(|err| panic!("{tool} runs: {err}"));
    assert!(
        output.status.success(),
        "{tool} failed on {}: {}",
        image.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).trim().to_string()
}

#[test]
fn gui_run_completes_and_draws_the_network() {
    require("Xvfb", "xvfb");
    require("import", "imagemagick");
    require("identify", "imagemagick");
    require("convert", "imagemagick");
    let started = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    // sumo-gui's --delay slows the run to a few seconds, so the window is still open
    // when the screenshot is taken after the first decision step.
    let scenario = scenario_copy(
        dir.path(),
        &[
            ("steps = 30 ", "steps = 3 "),
            (
                "[episode]",
                "extra_args = [\"--delay\", \"1000\"]\n\n[episode]",
            ),
        ],
    );
    let out = dir.path().join("out");
    let xvfb = Xvfb::start();
    // Files, not pipes: sumo-gui inherits skylane's output and may outlive it.
    let log = dir.path().join("skylane.log");
    let log_file = std::fs::File::create(&log).unwrap();
    let mut skylane = Command::new(env!("CARGO_BIN_EXE_skylane"))
        .args(["run", "--gui", "--policy", "rule", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .env("DISPLAY", &xvfb.display)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(log_file.try_clone().unwrap())
        .stderr(log_file)
        .spawn()
        .expect("skylane starts");
    let log_text = || std::fs::read_to_string(&log).unwrap_or_default();

    // Screenshot once the first decision step is written, while sumo-gui still runs.
    let steps_csv = out.join("steps.csv");
    let deadline = Instant::now() + Duration::from_secs(40);
    while data_rows(&steps_csv) == 0 {
        if let Some(status) = skylane.try_wait().unwrap() {
            panic!(
                "skylane exited ({status}) before writing a step:\n{}",
                log_text()
            );
        }
        if Instant::now() > deadline {
            let _ = skylane.kill();
            let _ = skylane.wait();
            panic!(
                "no step in steps.csv after 40 s (sumo-gui not answering?):\n{}",
                log_text()
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    // Kept outside the temporary directory so a failure can be looked at.
    let shot = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gui-run.png");
    let import = Command::new("import")
        .args(["-window", "root"])
        .arg(&shot)
        .env("DISPLAY", &xvfb.display)
        .output()
        .expect("import runs");
    assert!(
        import.status.success(),
        "import failed: {}",
        String::from_utf8_lossy(&import.stderr)
    );
    let still_running = skylane.try_wait().unwrap().is_none();

    let deadline = Instant::now() + Duration::from_secs(40);
    let status = loop {
        if let Some(status) = skylane.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            let _ = skylane.kill();
            let _ = skylane.wait();
            panic!(
                "skylane did not finish within 40 s of its first step:\n{}",
                log_text()
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    drop(xvfb);
    assert!(
        status.success(),
        "skylane failed ({status}):\n{}",
        log_text()
    );
    assert!(
        still_running,
        "the run ended before the screenshot was taken; raise --delay in this test"
    );

    // Complete traces: every UAV on every decision step, one episode row.
    let (header, episodes) = read_csv(&out.join("episodes.csv"));
    assert_eq!(episodes.len(), 1, "one episode row expected");
    let episode = &episodes[0];
    assert_eq!(&episode[column(&header, "steps")], "3");
    assert_eq!(&episode[column(&header, "end_reason")], "step_limit");
    let uavs: usize = episode[column(&header, "uavs")].parse().unwrap();
    assert!(uavs > 0, "no UAV in the episode");
    let (header, steps) = read_csv(&steps_csv);
    assert_eq!(steps.len(), 3 * uavs, "a row per UAV and decision step");
    let step_col = column(&header, "step");
    for step in 0..3 {
        let rows = steps
            .iter()
            .filter(|row| row[step_col] == step.to_string())
            .count();
        assert_eq!(rows, uavs, "step {step} has {rows} rows, not {uavs}");
    }

    // The window was drawn: the bare black root is one colour, while sumo-gui's window
    // with its text, icons and network has hundreds (about 900 when measured); the
    // network view's white background covers about 12% of the screen.
    let colours: usize = magick("identify", &["-format", "%k", "{}"], &shot)
        .parse()
        .unwrap();
    assert!(
        colours >= 64,
        "screenshot {} has only {colours} colours: sumo-gui's window was not drawn",
        shot.display()
    );
    let white: f64 = magick(
        "convert",
        &[
            "{}",
            "-fill",
            "black",
            "+opaque",
            "white",
            "-format",
            "%[fx:mean]",
            "info:",
        ],
        &shot,
    )
    .parse()
    .unwrap();
    assert!(
        white >= 0.02,
        "screenshot {}: only {:.1}% white, sumo-gui's network view is missing",
        shot.display(),
        white * 100.0
    );
    let elapsed = started.elapsed();
    assert!(
        elapsed < Duration::from_secs(60),
        "the GUI test took {elapsed:?}"
    );
}
