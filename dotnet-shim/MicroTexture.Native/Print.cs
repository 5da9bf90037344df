// Printable solids over the C ABI (mt_print_solid): a texture's watertight solid at a lateral
// scale, its relief exaggerated separately, on a base, with its mesh in print mm and its files
// (binary STL or 3MF, the report) as microtexture print writes them.
using System;
using System.Threading;

namespace MicroTexture.Native
{
    /// <summary>The defaults are microtexture print's: 5:1, true relief, a 2 mm base, the top adaptive
    /// to 5 µm at print scale, no nozzle filter.</summary>
    public sealed class PrintOptions
    {
        /// <summary>Print mm per object mm (5: 5:1).</summary>
        public double Scale { get; set; } = 5.0;
        public double ReliefExaggeration { get; set; } = 1.0;
        public double BaseMm { get; set; } = 2.0;
        /// <summary>The top within this many µm (print scale) of every pixel centre; 0: the full grid.</summary>
        public double MaxErrorUm { get; set; } = 5.0;
        /// <summary>With MaxErrorUm above 0, stop at this many top triangles (0: no budget).</summary>
        public int MaxTriangles { get; set; }
        /// <summary>The printer's smallest lateral feature, print mm (the S-filter); 0: none.</summary>
        public double NozzleMm { get; set; }

        internal NativePrintOptions ToNative()
        {
            if (MaxTriangles < 0)
            {
                throw new ArgumentOutOfRangeException(nameof(MaxTriangles), MaxTriangles, "must not be negative");
            }
            var native = UnsafeNativeMethods.mt_print_options_default();
            native.Scale = Scale;
            native.ReliefExaggeration = ReliefExaggeration;
            native.BaseMm = BaseMm;
            native.MaxErrorUm = MaxErrorUm;
            native.MaxTriangles = (UIntPtr)MaxTriangles;
            native.NozzleMm = NozzleMm;
            return native;
        }
    }

    /// <summary>A printable solid: a closed, consistently oriented mesh in print mm and what was
    /// measured on it.</summary>
    public sealed class Solid : IDisposable
    {
        private readonly SolidHandle handle;

        internal Solid(SolidHandle handle)
        {
            this.handle = handle;
            MicroTextureException.Check(UnsafeNativeMethods.mt_solid_get_info(handle, out NativeSolidInfo info));
            TopTriangles = (int)info.TopTriangles;
            DeviationUm = info.DeviationUm;
            VolumeMm3 = info.VolumeMm3;
            ExtentsMm = new[] { info.ExtentXMm, info.ExtentYMm, info.ExtentZMm };
            using (MeshHandle mesh = MeshHandle.Borrow(handle))
            {
                Mesh = MeshData.Copy(mesh);
            }
        }

        /// <summary>Vertices in print mm; the first TopTriangles are the top.</summary>
        public MeshData Mesh { get; }
        public int TopTriangles { get; }
        /// <summary>Largest deviation of the top from the print-scale heights, µm (0 for the grid).</summary>
        public double DeviationUm { get; }
        public double VolumeMm3 { get; }
        /// <summary>Extents along x, y, z, mm.</summary>
        public double[] ExtentsMm { get; }

        /// <summary>Writes the solid (.stl binary or .3mf by the extension) and, unless reportPath is
        /// null, its report in the same folder, together; existing files only with replace.</summary>
        public void Write(string path, string reportPath = null, bool replace = false)
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_solid_write(handle, Utf8.NulTerminated(path, nameof(path)),
                reportPath == null ? null : Utf8.NulTerminated(reportPath, nameof(reportPath)),
                UnsafeNativeMethods.Flag(replace)));
        }

        public void Dispose() => handle.Dispose();
    }

    public sealed partial class Texture
    {
        /// <summary>The printable solid of this texture. progress and cancel as in Capture.Reconstruct.</summary>
        public Solid PrintSolid(PrintOptions options = null, Action<double, string> progress = null,
            CancellationToken cancel = default(CancellationToken))
        {
            var native = (options ?? new PrintOptions()).ToNative();
            using (var run = new NativeRun(progress, cancel))
            {
                Status status = UnsafeNativeMethods.mt_print_solid(Handle, ref native, run.Callback, IntPtr.Zero,
                    run.CancelFlag, out SolidHandle solid);
                run.Finish(status, solid);
                return new Solid(solid);
            }
        }
    }
}
