#!/usr/bin/env bash
# The inputs of the NUnit calibration tests (CalibrationTests.cs), rendered by the CLI — a device
# as built (LEDs off the drawn ring, uneven gains, an emission lobe, vignetting): 6 mm chrome balls
# at four places, a chrome ball under distant lights and a white card with its dark frame — and
# the CLI's own calibrations of them in OUT_DIR/cli, which the wrapper's must equal byte for byte.
#
# usage: dotnet-shim/calibration-inputs.sh TARGET_DIR OUT_DIR   (TARGET_DIR holds the microtexture CLI)
set -euo pipefail
mt="$(cd "$1" && pwd)/microtexture"
out="$2"
rm -rf "$out" && mkdir -p "$out/cli"
# The CLI's report on stderr only when a step fails.
quiet() {
    local log
    log="$("$mt" "$@" 2>&1)" || { echo "$log" >&2; return 1; }
}
device=(--width 320 --height 240 --pixel-size-mm 0.03 --ring-jitter-mm 0.3 --led-gain-spread 0.2
    --led-lobe-exponent 1.5 --vignetting 0.25 --seed 7 --chrome-ball-diameter-mm 6)
places=(-1.7,0.5 1.7,-0.5 1.7,0.5 -1.7,-0.5)
for i in 0 1 2 3; do
    quiet synth --out "$out/ball_$i" "${device[@]}" "--chrome-ball-at-mm=${places[$i]}"
done
quiet synth --out "$out/distant" "${device[@]}" --lights distant --encoding linear --chrome-ball-at-mm=0,0
quiet synth --out "$out/white" "${device[@]}" --surface white-card --dark --ambient 0.02
quiet calibrate lights "$out/distant" --out "$out/cli/lights.json" \
    --profile "$out/cli/lights-profile.json" --pixel-size-mm 0.03 --encoding linear
quiet calibrate ring "$out"/ball_{0,1,2,3} --ball-diameter-mm 6 --pixel-size-mm 0.03 --dark dark.png \
    --profile "$out/cli/profile.json"
quiet calibrate flat "$out/white" --profile "$out/cli/profile.json" --out "$out/cli/flat.json"
