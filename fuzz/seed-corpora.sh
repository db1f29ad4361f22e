#!/usr/bin/env bash
# Seed fuzz/corpus/<target>/ for the scenario, path-file and run-directory
# targets from the repository's scenarios and one short run of the release
# binary. The corpora are not committed (fuzz/corpus is ignored).
#
#   cargo build --release -p isac-cli
#   fuzz/seed-corpora.sh [path/to/isac]      # from the repository root
set -euo pipefail

isac=${1:-target/release/isac}
root=$(pwd)
corpus=$root/fuzz/corpus
run=$(mktemp -d)/run
trap 'rm -rf "$(dirname "$run")"' EXIT

mkdir -p "$corpus"/{scenario_overrides,path_file,detections_jsonl,tracks_csv}

# scenario_overrides: every scenario as is, and each with a few `--set`
# overrides after a NUL (the target's input layout).
for f in scenarios/*.toml; do
    b=$(basename "$f" .toml)
    cp "$f" "$corpus/scenario_overrides/$b"
    {
        cat "$f"
        printf '\0'
        printf '%s\n' 'scene.duration_s=20' 'targets[0].rcs_dbsm=5' \
            'tracker.association=jpda' 'detector.cfar_train_range=8'
    } >"$corpus/scenario_overrides/$b-set"
done

# A short run's detections.jsonl, tracks.csv and truth.csv, whole and cut to
# their first lines (short seeds keep the fuzzer fast).
"$isac" -q run scenarios/single-target.toml --out "$run" --c2 none >/dev/null
cp "$run/detections.jsonl" "$corpus/detections_jsonl/single-target"
head -n 3 "$run/detections.jsonl" >"$corpus/detections_jsonl/single-target-3"
for f in tracks truth; do
    cp "$run/$f.csv" "$corpus/tracks_csv/$f"
    head -n 4 "$run/$f.csv" >"$corpus/tracks_csv/$f-4"
done

# path_file: `isac paths --json` of paper-3uav at 0, 8 and 16 s wrapped as
# the steps of a path file (docs/channel.md), and a one-step file.
steps=()
for t in 0 8 16; do
    steps+=("$("$isac" -q paths scenarios/paper-3uav.toml --t "$t" --json)")
done
python3 - "$corpus/path_file" "${steps[@]}" <<'EOF'
import json, sys
out = sys.argv[1]
snaps = [json.loads(s) for s in sys.argv[2:]]
def path_file(snaps):
    return {
        "format": "isac-uav-paths",
        "version": 1,
        "generator": "isac paths --json",
        "carrier_hz": snaps[0]["carrier_hz"],
        "steps": [{"t_s": s["t_s"], "paths": s["paths"]} for s in snaps],
    }
with open(f"{out}/paper-3uav-3steps", "w") as f:
    json.dump(path_file(snaps), f, indent=1)
with open(f"{out}/paper-3uav-1step", "w") as f:
    json.dump(path_file(snaps[:1]), f)
EOF

for d in "$corpus"/{scenario_overrides,path_file,detections_jsonl,tracks_csv}; do
    echo "$(basename "$d"): $(ls "$d" | wc -l) files, $(du -sk "$d" | cut -f1) kB"
done
