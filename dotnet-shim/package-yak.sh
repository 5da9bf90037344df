#!/usr/bin/env bash
# Lays out the per-OS Yak packages: for each OS, a folder with manifest.yml, the icon, and per
# framework (net48, net7.0) the .gha with MicroTexture.Native.dll and the OS's native library
# beside it. Then, where Rhino's `yak` tool exists: cd dist/rh8_0-win && yak build --platform win.
#
# usage: dotnet-shim/package-yak.sh BUILD_DIR WIN_NATIVE MAC_NATIVE [OUT]
#   BUILD_DIR   MicroTexture.Grasshopper/bin/Release (holds net48/ and net7.0/)
#   WIN_NATIVE  microtexture.dll built for x86_64-pc-windows-msvc
#   MAC_NATIVE  libmicrotexture.dylib (universal: aarch64 + x86_64 apple-darwin, lipo)
#   OUT         default dotnet-shim/dist
set -euo pipefail
shim="$(cd "$(dirname "$0")" && pwd)"
build="$1" win_native="$2" mac_native="$3" out="${4:-$shim/dist}"
for tag_native in "rh8_0-win:$win_native" "rh8_0-mac:$mac_native"; do
    tag="${tag_native%%:*}" native="${tag_native#*:}"
    [ -f "$native" ] || { echo "$native: native library not found" >&2; exit 1; }
    rm -rf "${out:?}/$tag"
    for framework in net48 net7.0; do
        # Rhino for Mac runs .NET 7 only; Windows loads either.
        if [ "$tag" = rh8_0-mac ] && [ "$framework" = net48 ]; then continue; fi
        dir="$out/$tag/$framework"
        mkdir -p "$dir"
        for file in MicroTexture.Grasshopper.gha MicroTexture.Native.dll; do
            [ -f "$build/$framework/$file" ] || { echo "$build/$framework/$file: not built" >&2; exit 1; }
            cp "$build/$framework/$file" "$dir/"
        done
        cp "$native" "$dir/"
    done
    cp "$shim/yak/manifest.yml" "$out/$tag/"
    cp "$shim/MicroTexture.Grasshopper/Icons/MicroTexture.png" "$out/$tag/icon.png"
    echo "$out/$tag:"
    (cd "$out/$tag" && find . -type f | sort | sed 's/^/  /')
done
