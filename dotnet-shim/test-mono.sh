#!/usr/bin/env bash
# Builds MicroTexture.Native and its NUnit tests with Mono's mcs, runs them with NUnit 2.6's
# nunit-console against the real libmicrotexture.so, and type-checks MicroTexture.Grasshopper
# against the compile-only stubs. Prints "N passed, N failed, N ignored" for the tests.
#
# usage: dotnet-shim/test-mono.sh TARGET_DIR CLI_OUTPUT
#   TARGET_DIR  holds libmicrotexture.so and the microtexture CLI (e.g. target/release)
#   CLI_OUTPUT  the folder where `microtexture reconstruct samples/twill` wrote its outputs
set -euo pipefail
shim="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$shim")"
target="$(cd "$1" && pwd)"
cli_output="$(cd "$2" && pwd)"
out="$target/dotnet-shim"

rm -rf "$out" && mkdir -p "$out"
csc=(mcs -langversion:7.2 -warn:4 -warnaserror -nologo)
nunit_framework="$(ls /usr/lib/cli/nunit.framework-2.6*/nunit.framework.dll | head -n 1)"

"${csc[@]}" -unsafe -target:library -out:"$out/MicroTexture.Native.dll" -recurse:"$shim/MicroTexture.Native/*.cs"
"${csc[@]}" -target:library -out:"$out/MicroTexture.Native.Tests.dll" -r:"$out/MicroTexture.Native.dll" \
    -r:"$nunit_framework" -recurse:"$shim/MicroTexture.Native.Tests/*.cs"

if [ -d "$shim/MicroTexture.Grasshopper" ]; then
    "$shim/typecheck-grasshopper.sh" "$out"
fi

calibration="$out/calibration"
"$shim/calibration-inputs.sh" "$target" "$calibration"
# The CLI's remixes of its reconstruction, which the wrapper's (RemixTests.cs) must equal.
remix="$out/remix"
for method in random-phase quilting by-example; do
    "$target/microtexture" remix grow "$cli_output" --size-mm 6x4.5 --method "$method" --seed 7 \
        --out "$remix/$method" --quiet
done
"$target/microtexture" remix match "$cli_output" --sq-um 5 --ssk -0.3 --out "$remix/match" --quiet
# The CLI's printable solid of the sample (PrintTests.cs).
"$target/microtexture" print "$cli_output" --scale 5 --base-mm 2 --out "$remix/solid.3mf" --report "$remix/solid.json" --quiet
# The CLI's displacement of the sample box (DisplaceTests.cs).
"$target/microtexture" displace "$root/samples/designs/box.stl" --texture "$cli_output" --mapping box \
    --tile-mm 5 --relief-exaggeration 10 --max-faces 50000 --out "$remix/box-displaced.stl" --quiet
# The CLI's material library of its reconstruction and two rendered scans, with what it lists,
# shows, searches and exports (LibraryTests.cs).
library="$out/library"
for surface in sandpaper fdm; do
    "$target/microtexture" synth --out "$library/$surface-capture" --surface "$surface" --width 320 --height 240 \
        --seed 2 --force
    "$target/microtexture" reconstruct "$library/$surface-capture" --out "$library/$surface" --meshes none --quiet
done
"$target/microtexture" library init "$library/cli.mtlib"
"$target/microtexture" library add "$library/cli.mtlib" "$cli_output" --material "khaki twill" --tag woven \
    --tag cotton --sample T1 --date 2026-03-01
"$target/microtexture" library add "$library/cli.mtlib" "$library/sandpaper" --material sandpaper --name P120 \
    --notes "aluminium oxide"
"$target/microtexture" library add "$library/cli.mtlib" "$library/fdm" --material "PLA print"
"$target/microtexture" library list "$library/cli.mtlib" --json > "$library/list.json"
"$target/microtexture" library show "$library/cli.mtlib" P120 --thumbnail "$library/P120.png" > "$library/P120.json"
"$target/microtexture" library search "$library/cli.mtlib" --like "$cli_output" --k 2 --json > "$library/search.json"
"$target/microtexture" library search "$library/cli.mtlib" --like "$library/sandpaper" --k 5 --colour-weight 0 \
    --json > "$library/search-geometry.json"
"$target/microtexture" library export "$library/cli.mtlib" --csv "$library/export.csv"

cp "$target/libmicrotexture.so" "$out/"
cp "$nunit_framework" "$out/"
cd "$out"
status=0
MT_SAMPLE="$root/samples/twill" MT_CLI_OUTPUT="$cli_output" MT_CALIBRATION="$calibration" MT_REMIX="$remix" MT_DESIGNS="$root/samples/designs" MT_LIBRARY="$library" LD_LIBRARY_PATH="$out" \
    nunit-console -nologo -noshadow -xml="$out/nunit-result.xml" "$out/MicroTexture.Native.Tests.dll" \
    > "$out/nunit-console.log" 2>&1 || status=$?
# The summary comes last (after the console log when something failed).
summary="$(python3 - "$out/nunit-result.xml" <<'PY'
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
cases = root.iter("test-case")
cases = list(cases)
executed = [c for c in cases if c.get("executed") == "True"]
failed = [c for c in executed if c.get("success") != "True"]
ignored = [c for c in cases if c.get("executed") != "True"]
for case in failed:
    message = case.find("failure/message")
    print("FAILED", case.get("name"), (message.text or "").strip() if message is not None else "")
for case in ignored:
    reason = case.find("reason/message")
    print("IGNORED", case.get("name"), (reason.text or "").strip() if reason is not None else "")
print(f"NUnit: {len(executed) - len(failed)} passed, {len(failed)} failed, {len(ignored)} ignored")
sys.exit(1 if failed or not executed else 0)
PY
)" || status=1
[ "$status" -eq 0 ] || cat "$out/nunit-console.log"
echo "$summary"
exit "$status"
