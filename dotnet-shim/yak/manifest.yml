# Yak package manifest (Rhino's package manager). package-yak.sh copies it into each package
# folder (Rhino 7 and 8, Windows and macOS); `yak build --platform win|mac` there makes the .yak
# file. check-yak.sh checks its fields.
name: microtexture
version: 0.1.0
authors:
  - microtexture
description: >
  Photometric-stereo micro-texture scans (USB microscope with a ring of LEDs) as Rhino meshes
  and displacement maps in real millimetres: Reconstruct, Scan Sample, Height Mesh, Scan
  Material and Texture Stats components in a MicroTexture tab. Rhino 7 and 8.
url: https://github.com/microtexture/microtexture
keywords:
  - texture
  - scanning
  - photometric stereo
  - displacement
icon: icon.png
