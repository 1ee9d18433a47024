//! The committed C header equals a fresh cbindgen generation from src/capi.rs (that
//! file alone: constants elsewhere in the crate must not leak into the header).
#[test]
fn committed_header_is_current() {
    let dir = env!("CARGO_MANIFEST_DIR");
    let config = cbindgen::Config::from_file(format!("{dir}/cbindgen.toml")).unwrap();
    let mut fresh = Vec::new();
    cbindgen::Builder::new()
        .with_src(format!("{dir}/src/capi.rs"))
        .with_config(config)
        .generate()
        .expect("cbindgen failed")
        .write(&mut fresh);
    let path = format!("{dir}/include/fretting.h");
    let committed = std::fs::read(&path).unwrap_or_default();
    if committed != fresh && std::env::var_os("FRETTING_BLESS").is_some() {
        std::fs::write(&path, &fresh).unwrap();
        return;
    }
    assert!(committed == fresh, "include/fretting.h is out of date: regenerate with FRETTING_BLESS=1 cargo test --release --test header");
}
