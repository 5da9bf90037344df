#!/usr/bin/env bash
# Type-checks MicroTexture.Grasshopper with Mono's mcs against the compile-only stubs of
# RhinoCommon and Grasshopper (dotnet-shim/stubs/), warnings as errors. The .gha it makes only
# proves the sources compile: the shipped one is built with `dotnet build` against the real
# Grasshopper package (dotnet-shim/README.md).
#
# usage: dotnet-shim/typecheck-grasshopper.sh OUT_DIR   (OUT_DIR holds MicroTexture.Native.dll)
set -euo pipefail
shim="$(cd "$(dirname "$0")" && pwd)"
out="$(cd "$1" && pwd)"
stubs="$out/stubs"
mkdir -p "$stubs"
csc=(mcs -langversion:7.2 -warn:4 -warnaserror -nologo -target:library)
"${csc[@]}" -out:"$stubs/RhinoCommon.dll" -r:System.Drawing.dll "$shim/stubs/RhinoCommon.cs"
"${csc[@]}" -out:"$stubs/Grasshopper.dll" -r:System.Drawing.dll -r:"$stubs/RhinoCommon.dll" "$shim/stubs/Grasshopper.cs"
resources=()
for icon in "$shim"/MicroTexture.Grasshopper/Icons/*.png; do
    resources+=("-resource:$icon,MicroTexture.Grasshopper.Icons.$(basename "$icon")")
done
"${csc[@]}" -out:"$stubs/MicroTexture.Grasshopper.gha" -r:"$stubs/RhinoCommon.dll" -r:"$stubs/Grasshopper.dll" \
    -r:"$out/MicroTexture.Native.dll" -r:System.Drawing.dll "${resources[@]}" \
    -recurse:"$shim/MicroTexture.Grasshopper/*.cs"
echo "mcs: MicroTexture.Grasshopper compiles against the stubs with no warnings"
