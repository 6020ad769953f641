use std::process::Command;

fn main() {
    // Lets the skylane binary find libpython at run time without LD_LIBRARY_PATH.
    pyo3_build_config::add_libpython_rpath_link_args();
    // The commit goes into run.json; a source tarball without git records "unknown".
    let commit = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|out| out.status.success())
        .map(|out| String::from_utf8_lossy(&out.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=SKYLANE_GIT_COMMIT={commit}");
    println!("cargo:rerun-if-changed=.git/HEAD");
    println!("cargo:rerun-if-changed=.git/refs");
}
