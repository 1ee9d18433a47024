//! Packages an FMU: `modelDescription.xml` written from `variables::table` of the
//! scene in FMI 2.0 or 3.0, the FMU library (one binary exports both interfaces) as
//! `binaries/linux64/fretting.so` (2.0) or `binaries/x86_64-linux/fretting.so` (3.0),
//! the scene as `resources/scene.toml`, `documentation/index.html` and the icon
//! (`fmu/icon.png`, as `model.png` or `terminalsAndIcons/icon.png`). Run by
//! `fmu/build.sh`:
//!
//!     package --fmi 2|3 SCENE.toml LIBRARY.so OUT.fmu
//!
//! The archive is a plain (stored) zip, written here: 60 lines instead of a zip crate
//! with its compression dependencies for five files.
use fretting::scene::Scene;
use fretting_fmu::{documentation, variables};
use std::process::ExitCode;

fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// A stored (uncompressed) zip archive of `files` (name, bytes).
fn zip(files: &[(&str, Vec<u8>)]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    let le16 = |v: &mut Vec<u8>, x: u16| v.extend_from_slice(&x.to_le_bytes());
    let le32 = |v: &mut Vec<u8>, x: u32| v.extend_from_slice(&x.to_le_bytes());
    for (name, data) in files {
        let (crc, size, offset) = (crc32(data), data.len() as u32, out.len() as u32);
        // Local file header: version 2.0, no flags, stored, DOS time 1980-01-01 00:00.
        le32(&mut out, 0x0403_4b50);
        for x in [20u16, 0, 0, 0, 0x21] {
            le16(&mut out, x);
        }
        for x in [crc, size, size] {
            le32(&mut out, x);
        }
        le16(&mut out, name.len() as u16);
        le16(&mut out, 0);
        out.extend_from_slice(name.as_bytes());
        out.extend_from_slice(data);
        le32(&mut central, 0x0201_4b50);
        for x in [0x031e_u16, 20, 0, 0, 0, 0x21] {
            le16(&mut central, x);
        }
        for x in [crc, size, size] {
            le32(&mut central, x);
        }
        for x in [name.len() as u16, 0, 0, 0, 0] {
            le16(&mut central, x);
        }
        le32(&mut central, if name.ends_with(".so") { 0o100755 << 16 } else { 0o100644 << 16 });
        le32(&mut central, offset);
        central.extend_from_slice(name.as_bytes());
    }
    let (start, len) = (out.len() as u32, central.len() as u32);
    out.extend_from_slice(&central);
    le32(&mut out, 0x0605_4b50);
    for x in [0u16, 0, files.len() as u16, files.len() as u16] {
        le16(&mut out, x);
    }
    le32(&mut out, len);
    le32(&mut out, start);
    le16(&mut out, 0);
    out
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: package --fmi 2|3 SCENE.toml LIBRARY.so OUT.fmu";
    let (fmi, scene_path, lib, out) = match args.as_slice() {
        [flag, v, scene, lib, out] if flag == "--fmi" && (v == "2" || v == "3") => {
            (if v == "2" { variables::Fmi::V2 } else { variables::Fmi::V3 }, scene, lib, out)
        }
        _ => {
            eprintln!("{usage}");
            return ExitCode::FAILURE;
        }
    };
    let run = || -> Result<(), String> {
        let text = std::fs::read_to_string(scene_path).map_err(|e| format!("{scene_path}: {e}"))?;
        let scene = Scene::parse(&text).map_err(|e| format!("{scene_path}: {e}"))?;
        let vars = variables::table(&scene);
        let xml = variables::model_description(&scene, &text, &vars, fmi);
        let so = std::fs::read(lib).map_err(|e| format!("{lib}: {e}"))?;
        let binary = format!("binaries/{}/fretting.so", variables::platform_folder(fmi));
        // The icon (128 x 128: a sphere rubbed on a flat over its Hertz pressure): FMI
        // 2.0 reads it as model.png at the root, FMI 3.0 from terminalsAndIcons/.
        let icon = match fmi {
            variables::Fmi::V2 => "model.png",
            variables::Fmi::V3 => "terminalsAndIcons/icon.png",
        };
        let files = [
            ("modelDescription.xml", xml.into_bytes()),
            (binary.as_str(), so),
            ("resources/scene.toml", text.into_bytes()),
            ("documentation/index.html", documentation::index(&scene, &vars, fmi).into_bytes()),
            (icon, include_bytes!("../../icon.png").to_vec()),
        ];
        std::fs::write(out, zip(&files)).map_err(|e| format!("{out}: {e}"))?;
        println!(
            "wrote {out} (FMI {}): {} variables, scene \"{}\"",
            if fmi == variables::Fmi::V2 { "2.0" } else { "3.0" },
            vars.len(),
            scene.file.title
        );
        Ok(())
    };
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("package: {e}");
            ExitCode::FAILURE
        }
    }
}
