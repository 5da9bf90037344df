//! Gives the shared library an ELF SONAME, so programs linked against it record which ABI they
//! need: `libmicrotexture.so.<major>`, or `.so.0.<minor>` before 1.0 (where, as in Cargo's
//! rules, a new minor version may break the ABI).

fn main() {
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,{}", soname());
    }
}

fn soname() -> String {
    let part = |name: &str| std::env::var(name).unwrap_or_else(|_| "0".into());
    match part("CARGO_PKG_VERSION_MAJOR").as_str() {
        "0" => format!("libmicrotexture.so.0.{}", part("CARGO_PKG_VERSION_MINOR")),
        major => format!("libmicrotexture.so.{major}"),
    }
}
