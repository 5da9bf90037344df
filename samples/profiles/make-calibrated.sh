#!/usr/bin/env bash
# Regenerates calibrated.json the way a user calibrates a device (docs/guide/calibration.md), on a
# rendered device instead of a real one: an 8-LED ring as built (LEDs up to ~0.5 mm off the
# drawn ring), ±20 % LED gains, a cos^1.5 emission lobe and 25 % vignetting.
#
# usage: samples/profiles/make-calibrated.sh   (from the repository root; needs the CLI built:
#        cargo build --release -p microtexture-cli)
set -euo pipefail
cd "$(dirname "$0")/../.."
mt=target/release/microtexture
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
device=(--ring-jitter-mm 0.3 --led-gain-spread 0.2 --led-lobe-exponent 1.5 --vignetting 0.25 --seed 7)
# 1. A 3 mm chrome ball at four places: the LED positions.
places=("-2.6,1.5" "2.6,-1.5" "2.6,1.5" "-2.6,-1.5")
balls=()
for i in "${!places[@]}"; do
    "$mt" synth --out "$work/ball_$i" "${device[@]}" "--chrome-ball-at-mm=${places[$i]}" 2>/dev/null
    balls+=("$work/ball_$i")
done
"$mt" calibrate ring "${balls[@]}" --ball-diameter-mm 3 --pixel-size-mm 0.015 --dark dark.png \
    --profile "$work/profile.json" --out "$work/calibration.json"
# 2. A white card under the same LEDs, with stray light and its dark frame: the flat field.
"$mt" synth --out "$work/white" "${device[@]}" --surface white-card --dark --ambient 0.02 2>/dev/null
"$mt" calibrate flat "$work/white" --profile "$work/profile.json" --out samples/profiles/calibrated.json --force
