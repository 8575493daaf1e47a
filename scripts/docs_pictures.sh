#!/usr/bin/env bash
# Draws the pictures of README.md and the book that show the model's own results, from the release
# command, into docs/: run it after a change to the model, and look at each picture before it is
# committed. The study pictures come from their studies (docs/studies.md says which command).
#   stroke.png               the plate loads of the default stroke
#   spectrum_ring.png        the ring after the start ramp: the rocking lines in Fz, My and Mz
#   waterfall_Fy.png         Fy over the paper's eight constant speeds
#   waterfall_stroke_My.png  My over strokes to the same speeds, impacts included
#   chain_los_psd.png        the line of sight's PSD over the exposure, with the pointing modes
#   chain.png                the chain through libcosim and fmpy (scripts/chain.py)
set -euo pipefail
cd "$(dirname "$0")/.."
B=target/release/shutter-fmu
# The records stay in out/ (pictures' titles name them), the pictures go to docs/.
work=out/docs-pictures
rm -rf "$work" && mkdir -p "$work"

$B simulate --out "$work/stroke.csv" --plot docs/stroke.png
$B spectrum --in "$work/stroke.csv" --from 0.11 --to 1.11 --channels Fz,My,Mz --plot docs/spectrum_ring.png \
    --out "$work/ring.csv"
$B waterfall --quiet --out "$work/wf"
cp "$work/wf/waterfall_Fy.png" docs/waterfall_Fy.png
$B waterfall --quiet --run stroke --record 7 --out "$work/wf-stroke"
cp "$work/wf-stroke/waterfall_My.png" docs/waterfall_stroke_My.png
$B chain --psd 2420 --window uniform --psd-plot docs/chain_los_psd.png --out "$work/chain.csv"
$B package --chain --host-only --out "$work/fmus" >/dev/null
.venv/bin/python scripts/chain.py --dir "$work/fmus" --out "$work/chain" --step 1e-3 >/dev/null
cp "$work/chain/chain.png" docs/chain.png
echo "drew docs/stroke.png, spectrum_ring.png, waterfall_Fy.png, waterfall_stroke_My.png, chain_los_psd.png, chain.png"
