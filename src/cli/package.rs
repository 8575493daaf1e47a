//! `package`: the FMUs zipped from the built shared libraries (the host's, and any cross-built or
//! given ones), and with `--chain` the pointing FMU and the shutter → pointing system files.

use super::input_error;
use crate::error::Result;
use crate::export::cosim::{write_system, Component, Connection, Experiment, ParameterValue};
use crate::export::fmu::{cross_built_libraries, default_library_path, fmi_platform, host_platform, write_fmu, FmiVersion, FmuContents};
use crate::export::library::{check_format, check_instantiates};
use clap::Args;
use fmi_slave::{Causality, CreateSlave, InstantiateContext, ModelInfo, VariableType};
use shutter_fmi::pointing::STRUCTURE_RESOURCE;
use shutter_model::pointing::structure::StructuralModel;
use shutter_model::rotor::parameters::{find_parameter, Parameters};
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub(super) struct PackageArgs {
    /// Output folder for ShutterMicrovibration.fmu.
    #[arg(long, default_value = "target/fmu", value_name = "DIR")]
    out: PathBuf,
    /// The shared library for this machine; default the libfmu_models built next to this executable.
    /// It must instantiate each packaged model.
    #[arg(long, value_name = "FILE")]
    binary: Option<PathBuf>,
    /// Add a library built elsewhere, e.g. --add-binary win64=fmu_models.dll (repeatable); PLATFORM
    /// is an FMI 2.0 folder (win32, win64, linux32, linux64, aarch64-linux, darwin32, darwin64), and
    /// the file must be a shared library of its format and machine that exports the FMI functions
    /// (for darwin64 a universal one, or either Mac machine's alone).
    #[arg(long = "add-binary", value_name = "PLATFORM=FILE")]
    add_binary: Vec<String>,
    /// Package only the host's library (and --add-binary ones), not the cross builds found in target/.
    #[arg(long)]
    host_only: bool,
    /// Also write TelescopePointing.fmu and the chain's system descriptions: ShutterPointing.ssp
    /// (SSP 1.0, both FMUs inside) and OspSystemStructure.xml (libcosim, beside the FMUs).
    #[arg(long)]
    chain: bool,
    /// With --chain: a parameter value for the system's parameter sets (resources/*.ssv in the .ssp,
    /// initial values in the OSP file), e.g. --set blade.mass=1.02 or --set budget.ree80=0.2 (repeatable).
    /// The FMUs keep their start values.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    assignments: Vec<String>,
    /// The FMI versions to write: 2 (ShutterMicrovibration.fmu), 3 (ShutterMicrovibration-fmi3.fmu)
    /// or both (2,3). The system files of --chain name the FMI 2.0 FMUs.
    #[arg(long, value_name = "2|3|2,3", default_value = "2", value_delimiter = ',')]
    fmi: Vec<String>,
    /// With --chain: your structure's modes (a structural modal model file, docs/structure.md) in
    /// TelescopePointing.fmu instead of the illustrative ones, as resources/structure.json.
    #[arg(long, value_name = "FILE", requires = "chain")]
    structure: Option<PathBuf>,
}

/// A model to package and how to make an instance of it (a packaged structure's is made by the
/// interface its resource configures).
struct Packaged<'a> {
    info: &'a ModelInfo,
    create: &'a CreateSlave,
    /// Files for its resources/ folder.
    resources: Vec<(String, Vec<u8>)>,
    /// Its section of documentation/index.html.
    about_html: String,
}

pub(super) fn run(a: PackageArgs) -> Result<()> {
    if !a.assignments.is_empty() && !a.chain {
        return Err(input_error(
            "--set gives values to the chain's parameter sets: add --chain (a single FMU keeps its start values)".into(),
        ));
    }
    let mut versions = Vec::new();
    for text in &a.fmi {
        let version = FmiVersion::parse(text)?;
        if !versions.contains(&version) {
            versions.push(version);
        }
    }
    if a.chain && !versions.contains(&FmiVersion::V2) {
        return Err(input_error(
            "--chain writes system files (SSP, OSP) that name FMI 2.0 FMUs, which libcosim and most SSP tools import: use --fmi 2,3".into(),
        ));
    }
    let libraries = libraries(&a)?;
    let shutter_create = shutter_fmi::shutter::FACTORY.create;
    let pointing_create = shutter_fmi::pointing::FACTORY.create;
    let mut models = vec![Packaged {
        info: shutter_fmi::shutter::model_info(),
        create: &shutter_create,
        resources: Vec::new(),
        about_html: shutter_fmi::shutter::ABOUT_HTML.to_string(),
    }];
    if a.chain {
        models.push(match &a.structure {
            None => Packaged {
                info: shutter_fmi::pointing::model_info(),
                create: &pointing_create,
                resources: Vec::new(),
                about_html: shutter_fmi::pointing::about_html(None),
            },
            Some(path) => {
                let structure = StructuralModel::read(path).map_err(|e| input_error(format!("--structure: {e}")))?;
                for warning in structure.truncation_warnings(excited_band_hz(&a.assignments)?) {
                    eprintln!("warning: --structure {}: {warning}", path.display());
                }
                let bytes = structure.to_json().into_bytes();
                let configured = shutter_fmi::pointing::configure(&bytes).map_err(|e| input_error(format!("--structure: {e}")))?;
                report!("structure {}: {}", path.display(), structure.truncation().summary());
                Packaged {
                    info: &configured.info,
                    create: &*configured.create,
                    resources: vec![(STRUCTURE_RESOURCE.to_string(), bytes)],
                    about_html: shutter_fmi::pointing::about_html(Some(&structure)),
                }
            }
        });
    }
    // The --set values are checked before anything is written: a refused one leaves no FMU behind.
    let overrides = if a.chain { parameter_overrides(&a.assignments, &models)? } else { Vec::new() };
    // A model configured by a resource is only found with it: the check gets the folder.
    let staged = tempfile::tempdir().map_err(|e| input_error(format!("a temporary folder for the resources: {e}")))?;
    let mut checked: Vec<(&ModelInfo, Option<PathBuf>)> = Vec::new();
    for (k, model) in models.iter().enumerate() {
        if model.resources.is_empty() {
            checked.push((model.info, None));
            continue;
        }
        let dir = staged.path().join(k.to_string());
        std::fs::create_dir_all(&dir).map_err(|e| input_error(format!("{}: {e}", dir.display())))?;
        for (name, bytes) in &model.resources {
            std::fs::write(dir.join(name), bytes).map_err(|e| input_error(format!("{}: {e}", dir.join(name).display())))?;
        }
        checked.push((model.info, Some(dir)));
    }
    let checked: Vec<(&ModelInfo, Option<&Path>)> = checked.iter().map(|(i, d)| (*i, d.as_deref())).collect();
    // Every library before any FMU is written: a refused one leaves no FMU behind.
    for library in &libraries {
        let platform = fmi_platform(&library.platform).map_err(|e| input_error(format!("{}: {e}", library.given_as)))?;
        for (k, version) in versions.iter().enumerate() {
            let model_exchange = models.iter().any(|m| m.info.capabilities.model_exchange);
            let warnings = check_format(&library.given_as, &library.path, platform, *version, model_exchange)?;
            // The same file for every version: its warnings once.
            for warning in warnings.iter().filter(|_| k == 0) {
                eprintln!("warning: {warning}");
            }
            // Only the host can load its own platform's library, and see which models it holds.
            if host_platform() == Some(platform.name) {
                check_instantiates(&library.given_as, &library.path, platform, &checked, *version)?;
            }
        }
    }
    let binaries: Vec<(String, PathBuf)> = libraries.into_iter().map(|l| (l.platform, l.path)).collect();
    let mut archives = Vec::new();
    for model in &models {
        let info = model.info;
        for version in &versions {
            let contents = FmuContents { about_html: &model.about_html, resources: &model.resources };
            let fmu = write_fmu(info, *version, &binaries, contents, &a.out)?;
            report!(
                "wrote {} (FMI {}, {} {}, GUID {}, platforms {})",
                fmu.path.display(),
                if *version == FmiVersion::V2 { "2.0" } else { "3.0" },
                info.model_identifier,
                info.version,
                info.guid(),
                fmu.platform_folders.join(", ")
            );
            if *version == FmiVersion::V2 {
                archives.push((fmu.file_name, fmu.archive));
            }
        }
    }
    if a.chain {
        let mut components = [
            Component { name: "shutter", info: models[0].info, overrides: Vec::new() },
            Component { name: "pointing", info: models[1].info, overrides: Vec::new() },
        ];
        for (k, values) in overrides.into_iter().enumerate() {
            components[k].overrides = values;
        }
        let connections = Connection::by_name(&components[0], &components[1]);
        let d = models[1].info.default_experiment.expect("the pointing model declares its experiment");
        let experiment = Experiment { start_s: d.start_time, stop_s: d.stop_time, step_s: d.step_size };
        let (ssp, osp) = write_system(&a.out, "ShutterPointing", &components, &connections, experiment, &archives)?;
        let wired: Vec<&str> = connections.iter().map(|c| c.to.1.as_str()).collect();
        report!("wrote {} and {} (shutter → pointing: {})", ssp.display(), osp.display(), wired.join(", "));
    }
    Ok(())
}

/// `--set name=value` assignments sorted to the model that has a parameter of that name (in the
/// order of `models`), each value checked by that model itself as its FMU would check it: set on a
/// fresh instance, then initialised, so a range or a relation between parameters is refused here
/// with the model's message rather than when the system is first run.
fn parameter_overrides(assignments: &[String], models: &[Packaged]) -> Result<Vec<Vec<(String, ParameterValue)>>> {
    let mut overrides: Vec<Vec<(String, ParameterValue)>> = vec![Vec::new(); models.len()];
    for assignment in assignments {
        let (name, text) = assignment
            .split_once('=')
            .map(|(n, t)| (n.trim(), t.trim()))
            .ok_or_else(|| input_error(format!("--set {assignment}: expected NAME=VALUE, e.g. --set blade.mass=1.02")))?;
        let found = models.iter().enumerate().find_map(|(k, m)| m.info.variable_by_name(name).map(|v| (k, m, v)));
        let Some((k, model, variable)) = found else {
            let names: Vec<&str> = models.iter().map(|m| m.info.model_identifier.as_str()).collect();
            return Err(input_error(format!("--set {name}: no parameter of that name in {}", names.join(" or "))));
        };
        let identifier = &model.info.model_identifier;
        if variable.causality != Causality::Parameter {
            return Err(input_error(format!("--set {name}: {identifier}'s {name} is {:?}, not a parameter", variable.causality)));
        }
        // A choice may be given by its label, as on `simulate --set`.
        let number = |text: &str| -> Result<f64> {
            match find_parameter(name) {
                Ok(spec) if k == 0 => Ok(spec.parse(text)?),
                _ => text.parse::<f64>().map_err(|_| input_error(format!("--set {name}={text}: expected a number"))),
            }
        };
        let value = match variable.var_type {
            VariableType::Real { .. } => ParameterValue::Real(number(text)?),
            VariableType::Integer { .. } => {
                let x = number(text)?;
                if x.fract() != 0.0 || x.abs() > i32::MAX as f64 {
                    return Err(input_error(format!("--set {name}={text}: expected an integer")));
                }
                ParameterValue::Integer(x as i32)
            }
            VariableType::Boolean { .. } => match text {
                "true" | "1" => ParameterValue::Boolean(true),
                "false" | "0" => ParameterValue::Boolean(false),
                _ => return Err(input_error(format!("--set {name}={text}: expected true or false"))),
            },
        };
        overrides[k].retain(|(n, _)| n != name);
        overrides[k].push((name.to_string(), value));
    }
    for (model, values) in models.iter().zip(&overrides) {
        if values.is_empty() {
            continue;
        }
        let info = model.info;
        let context = InstantiateContext { instance_name: "package --set".into(), resource_dir: None, model_exchange: false };
        let mut slave = (model.create)(&context).map_err(input_error)?;
        for (name, value) in values {
            let vr = info.variable_by_name(name).expect("found above").value_reference;
            let set = match *value {
                ParameterValue::Real(x) if !x.is_finite() => Err(format!("{x} is not finite")),
                ParameterValue::Real(x) => slave.set_real(vr, x),
                ParameterValue::Integer(x) => slave.set_integer(vr, x),
                ParameterValue::Boolean(x) => slave.set_boolean(vr, x),
            };
            set.map_err(|e| input_error(format!("--set {name}: {e}")))?;
        }
        slave
            .exit_initialization_mode()
            .map_err(|e| input_error(format!("--set: {}'s parameters do not go together: {e}", info.model_identifier)))?;
    }
    Ok(overrides)
}

/// The highest frequency the shutter excites: its highest linearised mode (the axial and radial
/// modes above its rocking lines), with the `--set` values of its parameters.
fn excited_band_hz(assignments: &[String]) -> Result<f64> {
    let mut shutter = Parameters::default();
    for assignment in assignments {
        let name = assignment.split_once('=').map_or(assignment.as_str(), |(n, _)| n.trim());
        if find_parameter(name).is_ok() {
            shutter.apply_assignment(assignment)?;
        }
    }
    Ok(shutter_model::pointing::chain::excited_band_hz(&shutter)?)
}

/// A library to package, and how the user named it (for messages).
struct GivenLibrary {
    /// The FMI 2.0 platform folder.
    platform: String,
    path: PathBuf,
    /// `--binary FILE`, `--add-binary PLATFORM=FILE`, or the path of one found by itself.
    given_as: String,
}

/// The libraries to package: the host's, the ones cross-built beside it (unless --host-only), and
/// the --add-binary ones, which win over a cross build of their platform.
fn libraries(a: &PackageArgs) -> Result<Vec<GivenLibrary>> {
    let mut libraries: Vec<GivenLibrary> = Vec::new();
    let library = a.binary.clone().or_else(default_library_path);
    match (host_platform(), &library) {
        (Some(platform), Some(path)) if path.exists() || a.binary.is_some() => {
            let given_as = if a.binary.is_some() { format!("--binary {}", path.display()) } else { path.display().to_string() };
            libraries.push(GivenLibrary { platform: platform.to_string(), path: path.clone(), given_as })
        }
        (Some(_), Some(path)) if a.add_binary.is_empty() => {
            return Err(input_error(format!(
                "{} not found: build it first with `cargo build --release --workspace`, or pass --binary FILE",
                path.display()
            )))
        }
        _ => {}
    }
    let mut added: Vec<GivenLibrary> = Vec::new();
    for spec in &a.add_binary {
        let (platform, file) = spec
            .split_once('=')
            .ok_or_else(|| input_error(format!("--add-binary {spec}: expected PLATFORM=FILE, e.g. win64=fmu_models.dll")))?;
        fmi_platform(platform).map_err(|e| input_error(format!("--add-binary {spec}: {e}")))?;
        added.push(GivenLibrary { platform: platform.to_string(), path: PathBuf::from(file), given_as: format!("--add-binary {spec}") });
    }
    if let (Some(host_library), false) = (&library, a.host_only) {
        for (platform, path) in cross_built_libraries(host_library) {
            if added.iter().any(|l| l.platform == platform) {
                continue;
            }
            if let (Ok(cross), Ok(own)) = (modified(&path), modified(host_library)) {
                if cross < own {
                    eprintln!(
                        "warning: {} is older than {}: if the model changed since, rebuild it with scripts/build.sh",
                        path.display(),
                        host_library.display()
                    );
                }
            }
            report!("{platform}: {}", path.display());
            libraries.push(GivenLibrary { platform, given_as: path.display().to_string(), path });
        }
    }
    libraries.extend(added);
    Ok(libraries)
}

fn modified(path: &Path) -> std::io::Result<std::time::SystemTime> {
    std::fs::metadata(path)?.modified()
}
