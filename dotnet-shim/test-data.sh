#!/usr/bin/env bash
# Prepares every data set the C# tests read — the same for dotnet-shim/test-mono.sh (Mono, here and
# in CI) and for the release workflow's `dotnet test` — and writes OUT_DIR/test-data.env, one
# VARIABLE=value line each (absolute paths), for `set -a; . test-data.env` or $GITHUB_ENV:
#   MT_SAMPLE       the shipped sample capture (samples/twill)
#   MT_CLI_OUTPUT   the CLI's reconstruction of it (given)
#   MT_CALIBRATION  rendered chrome balls and white card with the CLI's calibrations (calibration-inputs.sh)
#   MT_REMIX        the CLI's remixes, printable solid and displaced box of MT_CLI_OUTPUT
#   MT_DESIGNS      samples/designs
#   MT_LIBRARY      the CLI's material library of MT_CLI_OUTPUT and two rendered scans, with what it
#                   lists, shows, searches and exports
#   MT_REFLECTANCE  a rendered glossy capture (capture/) and the CLI's reconstruction of it with the
#                   reflectance fit (texture/)
#
# usage: dotnet-shim/test-data.sh TARGET_DIR CLI_OUTPUT OUT_DIR
#   TARGET_DIR  holds the microtexture CLI (e.g. target/release)
#   CLI_OUTPUT  the folder where `microtexture reconstruct samples/twill` wrote its outputs
set -euo pipefail
shim="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$shim")"
target="$(cd "$1" && pwd)"
cli_output="$(cd "$2" && pwd)"
mkdir -p "$3"
out="$(cd "$3" && pwd)"
mt="$target/microtexture"

calibration="$out/calibration"
"$shim/calibration-inputs.sh" "$target" "$calibration"

# The CLI's remixes of its reconstruction, which the wrapper's (RemixTests.cs) must equal.
remix="$out/remix"
rm -rf "$remix"
for method in random-phase quilting by-example; do
    "$mt" remix grow "$cli_output" --size-mm 6x4.5 --method "$method" --seed 7 --out "$remix/$method" --quiet
done
"$mt" remix match "$cli_output" --sq-um 5 --ssk -0.3 --out "$remix/match" --quiet
# The CLI's printable solid of the sample (PrintTests.cs).
"$mt" print "$cli_output" --scale 5 --base-mm 2 --out "$remix/solid.3mf" --report "$remix/solid.json" --quiet
# The CLI's displacement of the sample box (DisplaceTests.cs).
"$mt" displace "$root/samples/designs/box.stl" --texture "$cli_output" --mapping box \
    --tile-mm 5 --relief-exaggeration 10 --max-faces 50000 --out "$remix/box-displaced.stl" --quiet

# The CLI's material library of its reconstruction and two rendered scans, with what it lists,
# shows, searches and exports (LibraryTests.cs, the Grasshopper library components).
library="$out/library"
rm -rf "$library"
for surface in sandpaper fdm; do
    "$mt" synth --out "$library/$surface-capture" --surface "$surface" --width 320 --height 240 \
        --seed 2 --force > /dev/null
    "$mt" reconstruct "$library/$surface-capture" --out "$library/$surface" --meshes none --quiet
done
"$mt" library init "$library/cli.mtlib" > /dev/null
"$mt" library add "$library/cli.mtlib" "$cli_output" --material "khaki twill" --tag woven \
    --tag cotton --sample T1 --date 2026-03-01 > /dev/null
"$mt" library add "$library/cli.mtlib" "$library/sandpaper" --material sandpaper --name P120 \
    --notes "aluminium oxide" > /dev/null
"$mt" library add "$library/cli.mtlib" "$library/fdm" --material "PLA print" > /dev/null
"$mt" library list "$library/cli.mtlib" --json > "$library/list.json"
"$mt" library show "$library/cli.mtlib" P120 --thumbnail "$library/P120.png" > "$library/P120.json"
"$mt" library search "$library/cli.mtlib" --like "$cli_output" --k 2 --json > "$library/search.json"
"$mt" library search "$library/cli.mtlib" --like "$library/sandpaper" --k 5 --colour-weight 0 \
    --json > "$library/search-geometry.json"
"$mt" library export "$library/cli.mtlib" --csv "$library/export.csv" > /dev/null

# A rendered glossy capture and the CLI's reconstruction with the reflectance fit (ReflectanceTests.cs).
reflectance="$out/reflectance"
rm -rf "$reflectance"
"$mt" synth --out "$reflectance/capture" --surface sandpaper --width 160 --height 120 --seed 3 \
    --specular 0.3 --shininess 60 --force > /dev/null
"$mt" reconstruct "$reflectance/capture" --out "$reflectance/texture" --reflectance --meshes none --quiet

cat > "$out/test-data.env" <<ENV
MT_SAMPLE=$root/samples/twill
MT_CLI_OUTPUT=$cli_output
MT_CALIBRATION=$calibration
MT_REMIX=$remix
MT_DESIGNS=$root/samples/designs
MT_LIBRARY=$library
MT_REFLECTANCE=$reflectance
ENV
echo "test data in $out (variables: $out/test-data.env)"
