//! The Python package against real SUMO: runs `python/tests` with pytest in the project
//! venv, handing it this build's CLI for the CLI-consistency test.

mod common;

use std::path::Path;
use std::process::Command;

use common::venv_python;

#[test]
fn python_envs_pass_their_pytest_suite() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = venv_python();
    let import = Command::new(&python)
        .args(["-c", "import skylane, pytest"])
        .output()
        .expect("the venv's python runs");
    assert!(
        import.status.success(),
        "the skylane Python package is not installed in .venv (run scripts/setup-python.sh): {}",
        String::from_utf8_lossy(&import.stderr)
    );
    let output = Command::new(&python)
        .args([
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "python/tests",
        ])
        .env("SKYLANE_BIN", env!("CARGO_BIN_EXE_skylane"))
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
