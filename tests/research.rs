//! The research package (research/: the paper-reproduction driver, the SB3 cross-checks,
//! the benchmark helpers and dev tools): runs `research/tests` with pytest in the project
//! venv, against this checkout's `skylane_research`.

mod common;

use std::path::Path;
use std::process::Command;

use common::venv_python;

#[test]
fn the_research_package_passes_its_pytest_suite() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = venv_python();
    let import = Command::new(&python)
        .args(["-c", "import skylane_research, pytest"])
        .output()
        .expect("the venv's python runs");
    assert!(
        import.status.success(),
        "the skylane_research package is not installed in .venv (run scripts/setup.sh): {}",
        String::from_utf8_lossy(&import.stderr)
    );
    let output = Command::new(&python)
        .args([
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "research/tests",
        ])
        // This checkout's package, even where a shared .venv links another checkout's.
        .env("PYTHONPATH", root.join("research"))
        .current_dir(root)
        .output()
        .expect("pytest runs");
    let report = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(output.status.success(), "pytest failed:\n{report}");
    assert!(report.contains("passed"), "pytest ran nothing:\n{report}");
}
