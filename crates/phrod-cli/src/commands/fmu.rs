//! `phrod fmu`: a scenario as FMI 2.0 / 3.0 Co-Simulation FMUs (zip archives with the model
//! description, the shared library of the `phrod-fmu` crate and the scenario in resources/).

use anyhow::{bail, Context, Result};
use phrod::fmu::description::model_description;
use phrod::fmu::{FmiVersion, Unit, MODEL_IDENTIFIER};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The environment variable that names the FMU's shared library.
pub const LIBRARY_VARIABLE: &str = "PHROD_FMU_LIBRARY";

/// The shared library's file name as cargo builds it, and its extension.
#[cfg(target_os = "macos")]
const LIBRARY: (&str, &str) = ("libphrod_fmu.dylib", "dylib");
#[cfg(target_os = "windows")]
const LIBRARY: (&str, &str) = ("phrod_fmu.dll", "dll");
#[cfg(not(any(target_os = "macos", target_os = "windows")))]
const LIBRARY: (&str, &str) = ("libphrod_fmu.so", "so");

/// The platform folder of `binaries/` for FMI `version` on this machine.
fn platform(version: FmiVersion) -> Result<&'static str> {
    let (arch, os) = (std::env::consts::ARCH, std::env::consts::OS);
    Ok(match (version, arch, os) {
        (FmiVersion::Two, "x86_64", "linux") => "linux64",
        (FmiVersion::Two, "x86_64", "macos") | (FmiVersion::Two, "aarch64", "macos") => "darwin64",
        (FmiVersion::Two, "x86_64", "windows") => "win64",
        (FmiVersion::Three, "x86_64", "linux") => "x86_64-linux",
        (FmiVersion::Three, "aarch64", "linux") => "aarch64-linux",
        (FmiVersion::Three, "x86_64", "macos") => "x86_64-darwin",
        (FmiVersion::Three, "aarch64", "macos") => "aarch64-darwin",
        (FmiVersion::Three, "x86_64", "windows") => "x86_64-windows",
        _ => bail!(
            "no FMI {} platform folder for {arch}-{os}",
            version_text(version)
        ),
    })
}

fn version_text(version: FmiVersion) -> &'static str {
    match version {
        FmiVersion::Two => "2.0",
        FmiVersion::Three => "3.0",
    }
}

/// The shared library: `--binary`, else `PHROD_FMU_LIBRARY`, else next to this executable
/// (where `cargo build --release --workspace` puts both) or in its `deps/` (where `cargo test
/// --release --workspace` leaves it).
fn library(binary: Option<&Path>) -> Result<PathBuf> {
    if let Some(b) = binary {
        return Ok(b.to_path_buf());
    }
    if let Some(v) = std::env::var_os(LIBRARY_VARIABLE) {
        return Ok(PathBuf::from(v));
    }
    let exe = std::env::current_exe().context("finding the phrod executable")?;
    let dir = exe.parent().unwrap_or_else(|| Path::new("."));
    // (deps/: where `cargo test` leaves it when only the tests were built; of several, the
    // newest)
    let candidates = [
        dir.join(LIBRARY.0),
        dir.join("../lib").join(LIBRARY.0),
        dir.join("deps").join(LIBRARY.0),
    ];
    let newest = candidates
        .iter()
        .filter_map(|c| Some((std::fs::metadata(c).ok()?.modified().ok()?, c)))
        .max_by_key(|(modified, _)| *modified);
    match newest.map(|(_, c)| c) {
        Some(c) => Ok(c.clone()),
        None => bail!(
            "the FMU's shared library {} is not next to {} (build it with `cargo build --release -p phrod-fmu`, or name it with --binary or {LIBRARY_VARIABLE})",
            LIBRARY.0,
            exe.display()
        ),
    }
}

/// Write the FMUs of `unit` for `fmi` ("2", "3" or "both") into `out`; returns their paths.
pub fn run(unit: &Unit, out: &Path, fmi: &str, binary: Option<&Path>) -> Result<Vec<PathBuf>> {
    let versions: &[FmiVersion] = match fmi {
        "2" => &[FmiVersion::Two],
        "3" => &[FmiVersion::Three],
        "both" => &[FmiVersion::Two, FmiVersion::Three],
        other => bail!("--fmi {other}: expected 2, 3 or both"),
    };
    let library = library(binary)?;
    let bytes =
        std::fs::read(&library).with_context(|| format!("reading {}", library.display()))?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    check_resources(unit, out)?;
    let mut written = Vec::new();
    for &version in versions {
        let suffix = match version {
            FmiVersion::Two => "fmi2",
            FmiVersion::Three => "fmi3",
        };
        let path = out.join(format!(
            "{}-{suffix}.fmu",
            file_stem(unit.scenario().name())
        ));
        write_fmu(unit, version, &bytes, &path)?;
        crate::ui::status(&format!(
            "FMI {} Co-Simulation FMU of {} ({} inputs, {} outputs, internal step {} s): {}",
            version_text(version),
            unit.scenario().name(),
            count(unit, phrod::fmu::variables::Causality::Input),
            count(unit, phrod::fmu::variables::Causality::Output),
            unit.scenario().dt(),
            path.display()
        ));
        written.push(path);
    }
    Ok(written)
}

fn count(unit: &Unit, causality: phrod::fmu::variables::Causality) -> usize {
    let variables = unit.layout().variables();
    variables
        .iter()
        .filter(|v| v.causality == causality)
        .count()
}

/// The unit must load from its resources alone (a scenario naming files outside it cannot).
fn check_resources(unit: &Unit, out: &Path) -> Result<()> {
    let staging = out.join(".phrod-fmu-resources");
    std::fs::create_dir_all(&staging)?;
    for (name, text) in unit.resources() {
        std::fs::write(staging.join(name), text)?;
    }
    let loaded = Unit::load(&staging);
    std::fs::remove_dir_all(&staging).ok();
    match loaded {
        Ok(_) => Ok(()),
        Err(e) => bail!("the scenario cannot travel inside an FMU: loaded from its resources alone it fails ({e}); give the files it names as values"),
    }
}

/// A file name of the scenario's name.
fn file_stem(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "phrod".into()
    } else {
        s
    }
}

/// Write one FMU: into `path.partial`, then renamed, so a killed export leaves no half file.
fn write_fmu(unit: &Unit, version: FmiVersion, library: &[u8], path: &Path) -> Result<()> {
    let partial = path.with_extension("fmu.partial");
    let file = std::fs::File::create(&partial)
        .with_context(|| format!("creating {}", partial.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .unix_permissions(0o644);
    zip.start_file("modelDescription.xml", options)?;
    zip.write_all(model_description(unit, version).as_bytes())?;
    let binary = format!(
        "binaries/{}/{MODEL_IDENTIFIER}.{}",
        platform(version)?,
        LIBRARY.1
    );
    zip.start_file(binary, options.unix_permissions(0o755))?;
    zip.write_all(library)?;
    for (name, text) in unit.resources() {
        zip.start_file(format!("resources/{name}"), options)?;
        zip.write_all(text.as_bytes())?;
    }
    zip.finish()?;
    std::fs::rename(&partial, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
