// Displacement onto a design over the C ABI (mt_displace): a CAD mesh's arrays refined and moved
// along its normals by a texture's height, returned in the design's units.
using System;
using System.Runtime.InteropServices;
using System.Threading;

namespace MicroTexture.Native
{
    /// <summary>How the texture's coordinates are found on the design (mt_mapping).</summary>
    public enum DisplaceMapping : uint
    {
        Planar = 0,
        Box = 1,
        Cylindrical = 2,
        Spherical = 3,
        /// <summary>The design's own texture coordinates: one UV unit is one tile.</summary>
        Uv = 4,
    }

    /// <summary>A coordinate axis of the design (mt_axis).</summary>
    public enum DisplaceAxis : uint
    {
        X = 0,
        Y = 1,
        Z = 2,
    }

    /// <summary>A design to displace: Positions (3 per vertex, in the design's units), Triangles
    /// (3 vertex indices each, counter-clockwise from outside) and optional Uvs (2 per vertex).</summary>
    public sealed class Design
    {
        public double[] Positions { get; set; }
        public int[] Triangles { get; set; }
        public double[] Uvs { get; set; }
    }

    /// <summary>The defaults are microtexture displace's; OriginMm null is the bounding box's centre,
    /// RadiusMm 0 the design's largest, TileHeightMm 0 the tile's aspect ratio.</summary>
    public sealed class DisplaceOptions
    {
        public DisplaceMapping Mapping { get; set; } = DisplaceMapping.Planar;
        public DisplaceAxis Axis { get; set; } = DisplaceAxis.Z;
        public double[] OriginMm { get; set; }
        public double RadiusMm { get; set; }
        public double TileWidthMm { get; set; } = 10.0;
        public double TileHeightMm { get; set; }
        public bool WholePeriods { get; set; }
        public double ReliefExaggeration { get; set; } = 1.0;
        /// <summary>Most triangles of the result; 0: the library's default.</summary>
        public long MaxFaces { get; set; }
        /// <summary>mm per unit of the design's coordinates (1: mm).</summary>
        public double UnitMm { get; set; } = 1.0;

        internal NativeDisplaceOptions ToNative()
        {
            var native = UnsafeNativeMethods.mt_displace_options_default();
            native.Mapping = (uint)Mapping;
            native.Axis = (uint)Axis;
            if (OriginMm != null)
            {
                if (OriginMm.Length != 3)
                {
                    throw new ArgumentException("OriginMm: " + OriginMm.Length + " values; expected x, y, z");
                }
                native.OriginGiven = 1;
                native.OriginXMm = OriginMm[0];
                native.OriginYMm = OriginMm[1];
                native.OriginZMm = OriginMm[2];
            }
            native.RadiusMm = RadiusMm;
            native.TileWidthMm = TileWidthMm;
            native.TileHeightMm = TileHeightMm;
            native.WholePeriods = UnsafeNativeMethods.Flag(WholePeriods);
            native.ReliefExaggeration = ReliefExaggeration;
            if (MaxFaces < 0)
            {
                throw new ArgumentOutOfRangeException(nameof(MaxFaces), MaxFaces, "must not be negative");
            }
            if (MaxFaces > 0)
            {
                native.MaxFaces = (UIntPtr)(ulong)MaxFaces;
            }
            native.UnitMm = UnitMm;
            return native;
        }
    }

    /// <summary>What a displacement did (mt_displace_report).</summary>
    public sealed class DisplaceReport
    {
        public int Passes { get; internal set; }
        public double TexturePixelMm { get; internal set; }
        public double LongestEdgeMm { get; internal set; }
        public bool StoppedAtFaceBudget { get; internal set; }
        public double TileWidthMm { get; internal set; }
        public double TileHeightMm { get; internal set; }
        public double OffsetMinMm { get; internal set; }
        public double OffsetMaxMm { get; internal set; }
    }

    public sealed partial class Texture
    {
        /// <summary>The design displaced by this texture's height, tiled seamlessly: welded, refined
        /// until its edges are one texture pixel or MaxFaces, each vertex moved along its normal (a
        /// closed design stays closed). Vertices come back in the design's units, without UVs or
        /// colours. progress and cancel as in Capture.Reconstruct.</summary>
        public MeshData Displace(Design design, DisplaceOptions options, out DisplaceReport report,
            Action<double, string> progress = null, CancellationToken cancel = default(CancellationToken))
        {
            var native = (options ?? new DisplaceOptions()).ToNative();
            NativeDisplaceReport r = default(NativeDisplaceReport);
            MeshData result = Pinned(design, nativeDesign =>
            {
                using (var run = new NativeRun(progress, cancel))
                {
                    Status status = UnsafeNativeMethods.mt_displace(Handle, ref nativeDesign, ref native, run.Callback,
                        IntPtr.Zero, run.CancelFlag, out MeshHandle mesh, out r);
                    run.Finish(status, mesh);
                    using (mesh)
                    {
                        return MeshData.Copy(mesh);
                    }
                }
            });
            report = new DisplaceReport
            {
                Passes = (int)r.Passes,
                TexturePixelMm = r.TexturePixelMm,
                LongestEdgeMm = r.LongestEdgeMm,
                StoppedAtFaceBudget = r.StoppedAtFaceBudget == 1,
                TileWidthMm = r.TileWidthMm,
                TileHeightMm = r.TileHeightMm,
                OffsetMinMm = r.OffsetMinMm,
                OffsetMaxMm = r.OffsetMaxMm,
            };
            return result;
        }

        /// <summary>What a renderer needs to put Displace's relief on the design at render time
        /// (mt_displace_render): the seamless tile, whose height.png (Write) is the displacement
        /// image, and how to map it. options.MaxFaces is the renderer's face limit.</summary>
        public RenderDisplacement DisplaceAtRenderTime(Design design, DisplaceOptions options)
        {
            var native = (options ?? new DisplaceOptions()).ToNative();
            NativeRenderMapping m = default(NativeRenderMapping);
            TextureHandle tile = Pinned(design, nativeDesign =>
            {
                MicroTextureException.Check(UnsafeNativeMethods.mt_displace_render(Handle, ref nativeDesign, ref native,
                    out TextureHandle handle, out m));
                return handle;
            });
            return new RenderDisplacement(new Texture(tile), m);
        }

        /// <summary>use called with design's arrays pinned as an mt_design.</summary>
        private static T Pinned<T>(Design design, Func<NativeDesign, T> use)
        {
            if (design == null || design.Positions == null || design.Triangles == null)
            {
                throw new ArgumentNullException(nameof(design), "a design needs Positions and Triangles");
            }
            if (design.Positions.Length % 3 != 0 || design.Triangles.Length % 3 != 0
                || (design.Uvs != null && design.Uvs.Length != design.Positions.Length / 3 * 2))
            {
                throw new ArgumentException("design: 3 coordinates per vertex, 3 indices per triangle and 2 UVs per vertex expected");
            }
            GCHandle positions = GCHandle.Alloc(design.Positions, GCHandleType.Pinned);
            GCHandle triangles = GCHandle.Alloc(design.Triangles, GCHandleType.Pinned);
            GCHandle uvs = GCHandle.Alloc(design.Uvs ?? new double[0], GCHandleType.Pinned);
            try
            {
                return use(new NativeDesign
                {
                    Positions = positions.AddrOfPinnedObject(),
                    VertexCount = (UIntPtr)(design.Positions.Length / 3),
                    Triangles = triangles.AddrOfPinnedObject(),
                    TriangleCount = (UIntPtr)(design.Triangles.Length / 3),
                    Uvs = design.Uvs == null ? IntPtr.Zero : uvs.AddrOfPinnedObject(),
                });
            }
            finally
            {
                positions.Free();
                triangles.Free();
                uvs.Free();
            }
        }
    }

    /// <summary>A Rhino texture mapping and displacement amounts that reproduce Texture.Displace at
    /// render time (mt_render_mapping): TextureMapping.CreatePlaneMapping(plane(Origin, XAxis,
    /// YAxis), XInterval, YInterval, ZInterval), CreateBoxMapping(…, capped: true),
    /// CreateCylinderMapping(cylinder of Radius on that plane, ZInterval's height, capped: false),
    /// CreateSphereMapping(sphere of Radius on that plane) or the mesh's own coordinates; then the
    /// UVW transform u' = Repeat[0]·u + Offset[0], v' = Repeat[1]·v + Offset[1]; height.png's black
    /// moves BlackMm, white WhiteMm along the normal. Lengths in mm in the design's frame.</summary>
    public sealed class RenderDisplacement : IDisposable
    {
        internal unsafe RenderDisplacement(Texture tile, NativeRenderMapping m)
        {
            Tile = tile;
            Mapping = (DisplaceMapping)m.Mapping;
            Func<IntPtr, int, double[]> copy = (values, count) =>
            {
                var array = new double[count];
                Marshal.Copy(values, array, 0, count);
                return array;
            };
            OriginMm = copy((IntPtr)m.OriginMm, 3);
            XAxis = copy((IntPtr)m.XAxis, 3);
            YAxis = copy((IntPtr)m.YAxis, 3);
            XIntervalMm = copy((IntPtr)m.XIntervalMm, 2);
            YIntervalMm = copy((IntPtr)m.YIntervalMm, 2);
            ZIntervalMm = copy((IntPtr)m.ZIntervalMm, 2);
            RadiusMm = m.RadiusMm;
            Repeat = copy((IntPtr)m.Repeat, 2);
            Offset = copy((IntPtr)m.Offset, 2);
            Exact = m.Exact == 1;
            TileWidthMm = m.TileWidthMm;
            TileHeightMm = m.TileHeightMm;
            BlackMm = m.BlackMm;
            WhiteMm = m.WhiteMm;
        }

        /// <summary>The seamless tile: its height.png is the displacement image.</summary>
        public Texture Tile { get; }
        public DisplaceMapping Mapping { get; }
        public double[] OriginMm { get; }
        public double[] XAxis { get; }
        public double[] YAxis { get; }
        public double[] XIntervalMm { get; }
        public double[] YIntervalMm { get; }
        public double[] ZIntervalMm { get; }
        public double RadiusMm { get; }
        public double[] Repeat { get; }
        public double[] Offset { get; }
        /// <summary>False for a box with a tile that is not square: squeezed on its top and bottom.</summary>
        public bool Exact { get; }
        public double TileWidthMm { get; }
        public double TileHeightMm { get; }
        public double BlackMm { get; }
        public double WhiteMm { get; }

        public void Dispose() => Tile.Dispose();
    }
}
