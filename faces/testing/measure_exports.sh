#!/bin/bash
# Every export of every test sentence of a corpus, and the goals measured on them: the lowest r of
# jawOpen (ARKit), open_jaw (FAP 3) and the glTF JA weight with JA, and the bilabials on cue A.
#   bash faces/testing/measure_exports.sh LABIAL CORPUS_DIR SPEAKER.h5 OUT_DIR
# e.g. after `labial simulate --preset paper --seed 1 --no-render --out paper` and
# `labial train paper/manifest.yaml --out speaker.h5`:
#   bash faces/testing/measure_exports.sh build/release/cli/labial paper speaker.h5 exports
set -euo pipefail
labial=$1 corpus=$2 refset=$3 out=$4
mkdir -p "$out"
for id in $(grep -B2 "split: test" "$corpus/manifest.yaml" | grep -o "id: [A-Za-z0-9_]*" | cut -d' ' -f2); do
  ann=$corpus/ann/$id.TextGrid
  synth() { "$labial" synth --refset "$refset" --in "$ann" "$@" > /dev/null; }
  synth --out "$out/$id.csv"
  synth --format arkit --out "$out/${id}_arkit.csv"
  synth --format fap --manifest "$corpus/manifest.yaml" --out "$out/$id.fap"
  synth --format rhubarb --out "$out/${id}_cues.json"
  synth --format gltf --out "$out/$id.glb"
done
python3 "$(dirname "$0")/measure_exports.py" "$corpus" "$out"
