#!/usr/bin/env bash
# The chain of issue 4 in one command: build, package both FMUs with the SSP and OSP system
# descriptions into target/chain, and run them with libcosim (SSP and OSP) and fmpy; writes
# out/chain/chain_*.csv and out/chain/chain.png, prints the PSF figures against their budgets.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
scripts/build.sh
target/release/shutter-fmu package --chain --out target/chain
target/release/shutter-fmu chain --out out/chain/chain_reference.csv
scripts/venv.sh
.venv/bin/python scripts/chain.py --dir target/chain --out out/chain "$@"
