//! `package`: the FMUs zipped from the built shared libraries (the host's, and any cross-built or
//! given ones), and with `--chain` the pointing FMU and the shutter → pointing system files.

use super::input_error;
use crate::error::Result;
use crate::export::cosim::{write_system, Component, Connection, Experiment};
use crate::export::fmu::{cross_built_libraries, default_library_path, host_platform, write_fmu};
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub(super) struct PackageArgs {
    /// Output folder for ShutterMicrovibration.fmu.
    #[arg(long, default_value = "target/fmu", value_name = "DIR")]
    out: PathBuf,
    /// The shared library for this machine; default the libfmu_models built next to this executable.
    #[arg(long, value_name = "FILE")]
    binary: Option<PathBuf>,
    /// Add a library built elsewhere, e.g. --add-binary win64=fmu_models.dll (repeatable).
    #[arg(long = "add-binary", value_name = "PLATFORM=FILE")]
    add_binary: Vec<String>,
    /// Package only the host's library (and --add-binary ones), not the cross builds found in target/.
    #[arg(long)]
    host_only: bool,
    /// Also write TelescopePointing.fmu and the chain's system descriptions: ShutterPointing.ssp
    /// (SSP 1.0, both FMUs inside) and OspSystemStructure.xml (libcosim, beside the FMUs).
    #[arg(long)]
    chain: bool,
}

pub(super) fn run(a: PackageArgs) -> Result<()> {
    let binaries = libraries(&a)?;
    let platforms: Vec<&str> = binaries.iter().map(|(p, _)| p.as_str()).collect();
    let mut infos = vec![shutter_fmi::shutter::model_info()];
    if a.chain {
        infos.push(shutter_fmi::pointing::model_info());
    }
    let mut archives = Vec::new();
    for info in &infos {
        let fmu = write_fmu(info, &binaries, &a.out)?;
        println!(
            "wrote {} ({} {}, GUID {}, platforms {})",
            fmu.path.display(),
            info.model_identifier,
            info.version,
            info.guid(),
            platforms.join(", ")
        );
        archives.push((fmu.file_name, fmu.archive));
    }
    if a.chain {
        let components = [Component { name: "shutter", info: infos[0] }, Component { name: "pointing", info: infos[1] }];
        let connections = Connection::by_name(&components[0], &components[1]);
        let d = infos[1].default_experiment.expect("the pointing model declares its experiment");
        let experiment = Experiment { start_s: d.start_time, stop_s: d.stop_time, step_s: d.step_size };
        let (ssp, osp) = write_system(&a.out, "ShutterPointing", &components, &connections, experiment, &archives)?;
        let wired: Vec<&str> = connections.iter().map(|c| c.to.1.as_str()).collect();
        println!("wrote {} and {} (shutter → pointing: {})", ssp.display(), osp.display(), wired.join(", "));
    }
    Ok(())
}

/// The libraries to package, as (FMI platform, path): the host's, the ones cross-built beside it
/// (unless --host-only), and the --add-binary ones, which win over a cross build of their platform.
fn libraries(a: &PackageArgs) -> Result<Vec<(String, PathBuf)>> {
    let mut binaries: Vec<(String, PathBuf)> = Vec::new();
    let library = a.binary.clone().or_else(default_library_path);
    match (host_platform(), &library) {
        (Some(platform), Some(path)) if path.exists() || a.binary.is_some() => binaries.push((platform.to_string(), path.clone())),
        (Some(_), Some(path)) if a.add_binary.is_empty() => {
            return Err(input_error(format!(
                "{} not found: build it first with `cargo build --release --workspace`, or pass --binary FILE",
                path.display()
            )))
        }
        _ => {}
    }
    let mut added: Vec<(String, PathBuf)> = Vec::new();
    for spec in &a.add_binary {
        let (platform, file) = spec
            .split_once('=')
            .ok_or_else(|| input_error(format!("--add-binary {spec}: expected PLATFORM=FILE, e.g. win64=fmu_models.dll")))?;
        added.push((platform.to_string(), PathBuf::from(file)));
    }
    if let (Some(host_library), false) = (&library, a.host_only) {
        for (platform, path) in cross_built_libraries(host_library) {
            if added.iter().any(|(p, _)| *p == platform) {
                continue;
            }
            if let (Ok(cross), Ok(own)) = (modified(&path), modified(host_library)) {
                if cross < own {
                    eprintln!(
                        "warning: {} is older than {}: if the model changed since, rebuild it with scripts/cross-win64.sh",
                        path.display(),
                        host_library.display()
                    );
                }
            }
            println!("{platform}: {}", path.display());
            binaries.push((platform, path));
        }
    }
    binaries.extend(added);
    Ok(binaries)
}

fn modified(path: &Path) -> std::io::Result<std::time::SystemTime> {
    std::fs::metadata(path)?.modified()
}
