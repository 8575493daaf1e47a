//! Writes the seed inputs of `fmu_fuzz::seeds` to `fuzz/seeds/<target>/`, replacing what is there.
//! Run it after changing an encoding: `cargo run -p fmu-fuzz --example write_seeds`.

use std::path::Path;

fn main() -> std::io::Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/seeds");
    for (target, seeds) in [
        ("call_sequence", fmu_fuzz::seeds::call_sequence()),
        ("state_bytes", fmu_fuzz::seeds::state_bytes()),
        ("fmi3_sequence", fmu_fuzz::seeds::fmi3_sequence()),
    ] {
        let dir = root.join(target);
        if dir.exists() {
            std::fs::remove_dir_all(&dir)?;
        }
        std::fs::create_dir_all(&dir)?;
        for (name, bytes) in seeds {
            std::fs::write(dir.join(&name), bytes)?;
        }
        println!("{}", dir.display());
    }
    Ok(())
}
