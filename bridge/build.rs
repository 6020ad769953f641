fn main() {
    // Lets the skylane binary find libpython at run time without LD_LIBRARY_PATH.
    pyo3_build_config::add_libpython_rpath_link_args();
}
