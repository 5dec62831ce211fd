//! modelDescription.xml is the single source of the interface (see fmu-build).
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    fmu_build::run("modelDescription.xml");
}
