// Export only the fmi2* and fmi3* functions: a version script hides every other symbol (Rust's and
// the C helpers of fmi-sys), so two FMUs in one process cannot clash. Every cdylib of the project
// that carries `export_fmi2!` uses this script (`build = "../fmu-binary/build.rs"`).
fn main() {
    let target = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if target == "linux" {
        let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
        let script = std::path::Path::new(&out).join("exports.map");
        std::fs::write(&script, "{\n    global: fmi2*; fmi3*;\n    local: *;\n};\n").expect("OUT_DIR is writable");
        println!("cargo:rustc-cdylib-link-arg=-Wl,--version-script={}", script.display());
        // rustc's own version script exports every #[no_mangle] item of every crate (fmi-sys has an
        // importer-side `callback_log`); symbols that come from library archives stay local.
        println!("cargo:rustc-cdylib-link-arg=-Wl,--exclude-libs,ALL");
    }
    if target == "windows" && std::env::var("CARGO_CFG_TARGET_ENV").as_deref() == Ok("gnu") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,--no-insert-timestamp");
    }
}
