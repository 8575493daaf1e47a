//! The macOS binaries every FMU carries: the FMU library cross-built here for both of a Mac's
//! machines with cargo-zigbuild and LLD (`scripts/cross.sh darwin64`), joined into one universal
//! file, and packaged by `shutter-fmu package` without flags: whole in FMI 2.0's `darwin64`, as its
//! thin parts in FMI 3.0's `x86_64-darwin` and `aarch64-darwin`.
//!
//! No Mac runs here, so these tests check what dyld and the kernel check before running a line of
//! it, in each machine's part: a dynamic library of that machine, for macOS, whose export trie holds
//! exactly the FMI functions, whose install name is relative (@rpath), which links only the
//! system's libraries, and whose ad-hoc code signature is valid: every page's SHA-256 recomputed
//! against the code directory. The binaries are structure-checked, not run, until a Mac runs the
//! same importer (docs/platforms.md).

// The macOS binaries are not run: of the shared module, only the build and the packaging serve here.
#[allow(dead_code)]
mod cross_platform;

use cross_platform::{entry, native_programs, package_as_a_user, Packaged};
use goblin::mach::constants::cputype::{CPU_TYPE_ARM64, CPU_TYPE_X86_64};
use goblin::mach::header::MH_DYLIB;
use goblin::mach::load_command::CommandVariant;
use goblin::mach::{Mach, MachO};
use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const WORKSPACE: &str = env!("CARGO_MANIFEST_DIR");

/// LC_BUILD_VERSION's platform number of macOS (mach-o/loader.h, PLATFORM_MACOS).
const PLATFORM_MACOS: u32 = 1;

struct Build {
    /// target/universal2-apple-darwin/release/libfmu_models.dylib.
    universal: PathBuf,
    /// The FMUs, packaged by `shutter-fmu package --chain` and `--fmi 3` without flags.
    packaged: PathBuf,
    packaged_fmi3: PathBuf,
    /// The command line built for this machine.
    cli: PathBuf,
    scratch: tempfile::TempDir,
}

fn build() -> &'static Build {
    static BUILD: OnceLock<Build> = OnceLock::new();
    BUILD.get_or_init(|| {
        let workspace = Path::new(WORKSPACE);
        let (cli, _) = native_programs();
        // cargo-zigbuild joins the two machines' libraries after cargo is done, so the universal
        // file is not among cargo's artifacts: it has a fixed place.
        let cross = Command::new("bash").current_dir(workspace).args(["scripts/cross.sh", "darwin64"]).output().unwrap();
        assert!(cross.status.success(), "scripts/cross.sh darwin64: {}", String::from_utf8_lossy(&cross.stderr));
        let universal = workspace.join("target/universal2-apple-darwin/release/libfmu_models.dylib");

        let scratch = tempfile::tempdir().unwrap();
        let Packaged { chain: packaged, chain_said, chain_warned, fmi3: packaged_fmi3, .. } = package_as_a_user(&cli, scratch.path());
        assert!(chain_said.contains("darwin64"), "package did not take the universal library by itself:\n{chain_said}");
        assert!(!chain_warned.contains("install name"), "package warned of the cross-built library:\n{chain_warned}");
        Build { universal, packaged, packaged_fmi3, cli, scratch }
    })
}

/// The universal file's parts: (CPU type, bytes).
fn parts(universal: &[u8]) -> Vec<(u32, Vec<u8>)> {
    match Mach::parse(universal).expect("a Mach-O file") {
        Mach::Fat(fat) => fat
            .iter_arches()
            .map(|arch| {
                let arch = arch.unwrap();
                (arch.cputype, universal[arch.offset as usize..(arch.offset + arch.size) as usize].to_vec())
            })
            .collect(),
        Mach::Binary(_) => panic!("a thin Mach-O where a universal one was built"),
    }
}

fn thin(bytes: &[u8]) -> MachO<'_> {
    match Mach::parse(bytes).expect("a Mach-O file") {
        Mach::Binary(macho) => macho,
        Mach::Fat(_) => panic!("a universal Mach-O where a thin one was expected"),
    }
}

#[test]
fn the_universal_library_holds_both_machines_and_each_fmu_the_parts_its_version_names() {
    let b = build();
    let universal = std::fs::read(&b.universal).unwrap();
    let parts = parts(&universal);
    let machines: BTreeSet<u32> = parts.iter().map(|(cpu, _)| *cpu).collect();
    assert_eq!(machines, BTreeSet::from([CPU_TYPE_X86_64, CPU_TYPE_ARM64]), "the universal file's machines");
    for model in ["ShutterMicrovibration", "TelescopePointing"] {
        // FMI 2.0 has one folder for both Macs, which fmpy loads on either.
        let fmu = b.packaged.join(format!("{model}.fmu"));
        assert_eq!(entry(&fmu, &format!("binaries/darwin64/{model}.dylib")).as_deref(), Some(universal.as_slice()), "{model}.fmu");
        let inner = entry(&b.packaged.join("ShutterPointing.ssp"), &format!("resources/{model}.fmu")).unwrap();
        assert_eq!(inner, std::fs::read(&fmu).unwrap(), "the SSP's copy of {model}.fmu");
    }
    // FMI 3.0 names one machine a folder: each gets its own part, byte for byte.
    let fmi3 = b.packaged_fmi3.join("ShutterMicrovibration-fmi3.fmu");
    for (cpu, bytes) in &parts {
        let folder = if *cpu == CPU_TYPE_ARM64 { "aarch64-darwin" } else { "x86_64-darwin" };
        assert_eq!(entry(&fmi3, &format!("binaries/{folder}/ShutterMicrovibration.dylib")).as_ref(), Some(bytes), "{folder}");
    }
    assert!(entry(&fmi3, "binaries/darwin64/ShutterMicrovibration.dylib").is_none(), "FMI 2.0's folder names have no place in FMI 3.0");
}

#[test]
fn each_machines_library_is_a_macos_dylib_that_exports_exactly_the_fmi_functions() {
    let expected: BTreeSet<String> = fmi2_host::standard::CO_SIMULATION_FUNCTIONS
        .iter()
        .chain(&fmi2_host::standard::MODEL_EXCHANGE_FUNCTIONS)
        .chain(&fmi2_host::standard::FMI3_FUNCTIONS)
        .map(|name| format!("_{name}")) // Mach-O's C names carry a leading underscore
        .collect();
    for (cpu, bytes) in parts(&std::fs::read(&build().universal).unwrap()) {
        let macho = thin(&bytes);
        assert_eq!((macho.header.cputype, macho.header.filetype), (cpu, MH_DYLIB), "a dynamic library of its machine");
        // The export trie is what dyld resolves dlsym against.
        let exports: BTreeSet<String> = macho.exports().unwrap().into_iter().map(|e| e.name).collect();
        assert_eq!(exports, expected, "CPU type {cpu:#x}: the export trie");
        let macos = macho.load_commands.iter().any(|lc| match &lc.command {
            CommandVariant::BuildVersion(v) => v.platform == PLATFORM_MACOS,
            CommandVariant::VersionMinMacosx(_) => true,
            _ => false,
        });
        assert!(macos, "CPU type {cpu:#x}: no load command names macOS as the platform");
    }
}

#[test]
fn each_machines_library_has_a_relative_install_name_and_links_only_system_libraries() {
    for (cpu, bytes) in parts(&std::fs::read(&build().universal).unwrap()) {
        let macho = thin(&bytes);
        // dyld takes a library whose absolute install name matches one already loaded for that
        // one: two FMUs of this project, of two versions, would run one binary.
        assert_eq!(macho.name, Some("@rpath/libfmu_models.dylib"), "CPU type {cpu:#x}: the install name (LC_ID_DYLIB)");
        // Every kind of load command that makes dyld load another library.
        let linked: Vec<String> = macho
            .load_commands
            .iter()
            .filter_map(|lc| match &lc.command {
                CommandVariant::LoadDylib(d)
                | CommandVariant::LoadWeakDylib(d)
                | CommandVariant::ReexportDylib(d)
                | CommandVariant::LazyLoadDylib(d)
                | CommandVariant::LoadUpwardDylib(d) => {
                    let name = &bytes[lc.offset + d.dylib.name as usize..lc.offset + d.cmdsize as usize];
                    Some(String::from_utf8_lossy(&name[..name.iter().position(|b| *b == 0).unwrap()]).into_owned())
                }
                _ => None,
            })
            .collect();
        assert_eq!(linked, ["/usr/lib/libSystem.B.dylib"], "CPU type {cpu:#x}: the libraries it links");
        assert!(macho.rpaths.is_empty(), "CPU type {cpu:#x}: run paths {:?}", macho.rpaths);
        // Nothing of the machine it was built on: no load command names the build folder.
        let workspace = WORKSPACE.as_bytes();
        let header_end = macho.load_commands.last().map(|lc| lc.offset + lc.command.cmdsize()).unwrap();
        assert!(
            !bytes[..header_end].windows(workspace.len()).any(|w| w == workspace),
            "CPU type {cpu:#x}: a load command names {WORKSPACE}"
        );
    }
}

#[test]
fn package_warns_of_a_library_whose_install_name_is_an_absolute_path() {
    // What a Mac's own `cargo build` gives without the book's flag: the same library with the
    // build folder as its install name (here one of the same length, written over the name).
    let b = build();
    let (_, arm) = parts(&std::fs::read(&b.universal).unwrap()).into_iter().find(|(cpu, _)| *cpu == CPU_TYPE_ARM64).unwrap();
    let (relative, absolute) = (b"@rpath/libfmu_models.dylib\0", b"/usr/x/libfmu_models.dylib\0");
    let at = arm.windows(relative.len()).position(|w| w == relative).expect("the install name in the load commands");
    let mut patched = arm.clone();
    patched[at..at + absolute.len()].copy_from_slice(absolute);
    let library = b.scratch.path().join("absolute.dylib");
    std::fs::write(&library, &patched).unwrap();
    let spec = format!("darwin64={}", library.display());
    let out = Command::new(&b.cli)
        .args(["package", "--fmi", "2,3", "--add-binary", &spec, "--out"])
        .arg(b.scratch.path().join("absolute"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "a warning, not a refusal: {stderr}");
    let expected =
        format!("warning: --add-binary {spec}: the aarch64 library's install name is the absolute path /usr/x/libfmu_models.dylib: dyld");
    assert!(stderr.contains(&expected), "{stderr}");
    assert!(stderr.contains("link it with -install_name @rpath/libfmu_models.dylib"), "{stderr}");
    assert_eq!(stderr.matches("install name is the absolute path").count(), 1, "once, not once per FMI version: {stderr}");
}

/// Reads a big-endian u32 of a code signature blob.
fn be32(bytes: &[u8], at: usize) -> u32 {
    u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap())
}

/// What makes an ad-hoc signature valid (xnu's cs_blobs.h, the code directory of a signature
/// without a certificate): the superblob holds a code directory flagged ad hoc that hashes every
/// page of the file before the signature with SHA-256, and the hash of each special slot it
/// fills matches its blob. Returns the signing identifier.
fn verify_ad_hoc_signature(bytes: &[u8], macho: &MachO) -> Result<String, String> {
    const SUPERBLOB: u32 = 0xfade_0cc0;
    const CODE_DIRECTORY: u32 = 0xfade_0c02;
    const CS_ADHOC: u32 = 0x2;
    const HASH_SHA256: u8 = 2;
    let (offset, size) = macho
        .load_commands
        .iter()
        .find_map(|lc| match &lc.command {
            CommandVariant::CodeSignature(c) => Some((c.dataoff as usize, c.datasize as usize)),
            _ => None,
        })
        .ok_or("no LC_CODE_SIGNATURE")?;
    if offset + size > bytes.len() {
        return Err(format!("the signature ({offset}+{size}) runs past the file's end ({})", bytes.len()));
    }
    let blob = &bytes[offset..offset + size];
    if be32(blob, 0) != SUPERBLOB {
        return Err(format!("no superblob at the signature's offset (magic {:#x})", be32(blob, 0)));
    }
    let index: Vec<(u32, usize)> = (0..be32(blob, 8) as usize).map(|k| (be32(blob, 12 + 8 * k), be32(blob, 16 + 8 * k) as usize)).collect();
    let &(_, cd) = index.iter().find(|(slot, _)| *slot == 0).ok_or("no code directory in the superblob")?;
    if be32(blob, cd) != CODE_DIRECTORY {
        return Err("the code directory slot holds another blob".into());
    }
    let flags = be32(blob, cd + 12);
    let hash_offset = be32(blob, cd + 16) as usize;
    let ident_offset = be32(blob, cd + 20) as usize;
    let special_slots = be32(blob, cd + 24) as usize;
    let code_slots = be32(blob, cd + 28) as usize;
    let code_limit = be32(blob, cd + 32) as usize;
    let (hash_size, hash_type, page_shift) = (blob[cd + 36], blob[cd + 37], blob[cd + 39]);
    if flags & CS_ADHOC == 0 {
        return Err(format!("the code directory is not flagged ad hoc (flags {flags:#x})"));
    }
    if (hash_type, hash_size) != (HASH_SHA256, 32) {
        return Err(format!("hash type {hash_type} of {hash_size} bytes, not SHA-256"));
    }
    if code_limit != offset {
        return Err(format!("the code limit {code_limit} is not where the signature starts ({offset})"));
    }
    let page = 1usize << page_shift;
    if code_slots != code_limit.div_ceil(page) {
        return Err(format!("{code_slots} page hashes for {code_limit} bytes in pages of {page}"));
    }
    let hash_at = |slot: isize| -> &[u8] {
        let at = (cd + hash_offset) as isize + slot * 32;
        &blob[at as usize..at as usize + 32]
    };
    for k in 0..code_slots {
        let end = ((k + 1) * page).min(code_limit);
        if Sha256::digest(&bytes[k * page..end]).as_slice() != hash_at(k as isize) {
            return Err(format!("page {k} (bytes {}..{end}) does not match its hash", k * page));
        }
    }
    // Special slots count down from -1; a blob of type n (1: info plist, 2: requirements, …) has
    // its hash in slot -n, and a slot without a blob is all zeros.
    for slot in 1..=special_slots {
        let expected = hash_at(-(slot as isize));
        let blob_at = index.iter().find(|(t, _)| *t as usize == slot).map(|(_, at)| *at);
        let actual = match blob_at {
            Some(at) => Sha256::digest(&blob[at..at + be32(blob, at + 4) as usize]).to_vec(),
            None => vec![0; 32],
        };
        if actual != expected {
            return Err(format!("special slot -{slot} does not match"));
        }
    }
    let ident = &blob[cd + ident_offset..];
    let ident = &ident[..ident.iter().position(|b| *b == 0).ok_or("an unterminated identifier")?];
    Ok(String::from_utf8_lossy(ident).into_owned())
}

#[test]
fn each_machines_library_carries_a_valid_ad_hoc_signature() {
    // macOS on Apple silicon loads no unsigned code, and checks each page against its hash as it
    // maps it; the x86_64 part is signed the same way.
    for (cpu, bytes) in parts(&std::fs::read(&build().universal).unwrap()) {
        let macho = thin(&bytes);
        let identifier = verify_ad_hoc_signature(&bytes, &macho).unwrap_or_else(|e| panic!("CPU type {cpu:#x}: {e}"));
        assert!(!identifier.is_empty(), "CPU type {cpu:#x}: an empty signing identifier");
        // The check finds a changed byte in the code: flip one in the middle of the text.
        let mut tampered = bytes.clone();
        let middle = bytes.len() / 3;
        tampered[middle] ^= 0x40;
        let err = verify_ad_hoc_signature(&tampered, &thin(&tampered)).unwrap_err();
        assert!(err.contains("does not match its hash"), "CPU type {cpu:#x}: {err}");
    }
}
