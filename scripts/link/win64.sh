#!/usr/bin/env bash
# The linker of the x86_64-pc-windows-gnu target (.cargo/config.toml): mingw-w64's gcc, with the
# export list rustc writes for a DLL cut down to the fmi2* and fmi3* functions. rustc exports every #[no_mangle]
# item of every crate it links into a cdylib (fmi-sys brings `callback_log`, an importer-side helper);
# on Linux a version script hides those, PE has no such thing, so the .def file is filtered here.
set -euo pipefail
for arg in "$@"; do
    def=${arg#-Wl,}
    if [[ "$def" == *.def && -f "$def" ]]; then
        # rustc writes `EXPORTS` then one `  "name"` a line; keep the header and the fmi2*/fmi3* names.
        filtered=$(awk '/^[[:space:]]*(LIBRARY|EXPORTS)/ || /^[[:space:]]+"?fmi[23]/' "$def")
        printf '%s\n' "$filtered" >"$def"
    fi
done
exec "${MINGW_GCC:-x86_64-w64-mingw32-gcc}" "$@"
