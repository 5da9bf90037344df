// The managed API over the C ABI: argument checks, then one native call, with results copied
// into managed arrays. Units are in the names (mm); the frame is the library's (x right,
// y up, z toward the camera).
using System;
using System.Runtime.ExceptionServices;
using System.Runtime.InteropServices;
using System.Threading;

namespace MicroTexture.Native
{
    public enum Solver : uint
    {
        /// <summary>Per-pixel least squares (Woodham 1980).</summary>
        LeastSquares = 0,
        /// <summary>Shadows and highlights rejected per pixel, then least squares.</summary>
        Robust = 1,
    }

    public enum Integration : uint
    {
        /// <summary>Least squares with Neumann boundary (Simchony et al. 1990).</summary>
        Poisson = 0,
        /// <summary>Periodic Fourier projection (Frankot &amp; Chellappa 1988).</summary>
        FrankotChellappa = 1,
        /// <summary>Poisson weighted by the solve's per-pixel confidence.</summary>
        WeightedPoisson = 2,
    }

    public enum CaptureEncoding : uint
    {
        FromCapture = 0,
        Srgb = 1,
        Linear = 2,
    }

    public enum NormalConvention : uint
    {
        OpenGl = 0,
        DirectX = 1,
    }

    public enum TextureMap : uint
    {
        HeightMm = 0,
        AlbedoGrey = 1,
    }

    public sealed class ReconstructOptions
    {
        public Solver Solver { get; set; } = Solver.LeastSquares;
        public Integration Integration { get; set; } = Integration.Poisson;
        public CaptureEncoding Encoding { get; set; } = CaptureEncoding.FromCapture;
        public bool RemovePlane { get; set; }

        internal NativeReconstructOptions ToNative()
        {
            var native = UnsafeNativeMethods.mt_reconstruct_options_default();
            native.Solver = (uint)Solver;
            native.Integration = (uint)Integration;
            native.Encoding = (uint)Encoding;
            native.RemovePlane = RemovePlane;
            return native;
        }
    }

    public sealed class MeshOptions
    {
        /// <summary>Keep every Step-th pixel column and row (at least 1).</summary>
        public int Step { get; set; } = 1;
        public double ReliefExaggeration { get; set; } = 1.0;
        /// <summary>0 for an open sheet; otherwise the solid base below the lowest vertex, mm.</summary>
        public double BaseThicknessMm { get; set; }

        internal NativeMeshOptions ToNative()
        {
            if (Step < 1)
            {
                throw new ArgumentOutOfRangeException(nameof(Step), Step, "the mesh step must be at least 1");
            }
            var native = UnsafeNativeMethods.mt_mesh_options_default();
            native.Step = (UIntPtr)Step;
            native.ReliefExaggeration = ReliefExaggeration;
            native.BaseThicknessMm = BaseThicknessMm;
            return native;
        }
    }

    /// <summary>Histogram-moment texture descriptors of one map, in its unit (mm for height).</summary>
    public sealed class TextureStatistics
    {
        public double Mean { get; internal set; }
        public double Variance { get; internal set; }
        public double StdDev { get; internal set; }
        public double Skewness { get; internal set; }
        public double Uniformity { get; internal set; }
        public double EntropyBits { get; internal set; }
        public double HistogramMin { get; internal set; }
        public double HistogramMax { get; internal set; }
        public ulong[] Histogram { get; internal set; }
    }

    /// <summary>A mesh copied out of the library: vertices in mm (3 per vertex), triangle
    /// indices (3 per triangle, counter-clockwise from outside), UVs (2 per vertex, v up) and
    /// 8-bit sRGB colours (3 per vertex).</summary>
    public sealed class MeshData
    {
        public float[] VerticesMm { get; internal set; }
        public int[] Triangles { get; internal set; }
        public float[] Uvs { get; internal set; }
        public byte[] Colors { get; internal set; }
        public int VertexCount => VerticesMm.Length / 3;
        public int TriangleCount => Triangles.Length / 3;
    }

    /// <summary>A capture (capture.json and its images), opened by the library.</summary>
    public sealed class Capture : IDisposable
    {
        internal readonly CaptureHandle Handle;

        private Capture(CaptureHandle handle)
        {
            Handle = handle;
        }

        public static string LibraryVersion => Marshal.PtrToStringAnsi(UnsafeNativeMethods.mt_version());

        /// <summary>Opens a capture folder (capture.json, format microtexture-capture/1).</summary>
        public static Capture Open(string folder)
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_capture_open(
                MicroTextureException.Utf8Path(folder, nameof(folder)), out CaptureHandle handle));
            return new Capture(handle);
        }

        /// <summary>Opens a folder of images described by a device profile (profile.json, format
        /// microtexture-profile/1) instead of its capture.json.</summary>
        public static Capture OpenWithProfile(string folder, string profile)
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_capture_open_with_profile(
                MicroTextureException.Utf8Path(folder, nameof(folder)),
                MicroTextureException.Utf8Path(profile, nameof(profile)), out CaptureHandle handle));
            return new Capture(handle);
        }

        public int Width => (int)Info().Width;
        public int Height => (int)Info().Height;
        public int ImageCount => (int)Info().ImageCount;
        public double PixelSizeMm => Info().PixelSizeMm;

        private NativeCaptureInfo Info()
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_capture_get_info(Handle, out NativeCaptureInfo info));
            return info;
        }

        /// <summary>Reconstructs normals, albedo and height. progress (may be null) receives the
        /// fraction done and the stage before each stage; cancelling the token stops the run
        /// between stages with Status.Cancelled.</summary>
        public Reconstruction Reconstruct(ReconstructOptions options = null, Action<double, string> progress = null,
            CancellationToken cancel = default(CancellationToken))
        {
            var native = (options ?? new ReconstructOptions()).ToNative();
            IntPtr flag = Marshal.AllocHGlobal(sizeof(int));
            Exception callbackError = null;
            NativeProgressCallback callback = null;
            if (progress != null)
            {
                // An exception must not unwind through native frames: keep it, stop the run at
                // the next stage, and rethrow it here.
                callback = (userData, fraction, stage) =>
                {
                    try
                    {
                        progress(fraction, Marshal.PtrToStringAnsi(stage));
                    }
                    catch (Exception e)
                    {
                        callbackError = callbackError ?? e;
                        Marshal.WriteInt32(flag, 1);
                    }
                };
            }
            try
            {
                Marshal.WriteInt32(flag, 0);
                using (cancel.Register(() => Marshal.WriteInt32(flag, 1)))
                {
                    Status status = UnsafeNativeMethods.mt_reconstruct(Handle, ref native, callback, IntPtr.Zero, flag,
                        out ReconstructionHandle handle);
                    GC.KeepAlive(callback);
                    if (callbackError != null)
                    {
                        handle.Dispose();
                        ExceptionDispatchInfo.Capture(callbackError).Throw();
                    }
                    MicroTextureException.Check(status);
                    return new Reconstruction(handle);
                }
            }
            finally
            {
                Marshal.FreeHGlobal(flag);
            }
        }

        public void Dispose() => Handle.Dispose();
    }

    /// <summary>The result of a reconstruction; maps are row-major, top image row first.</summary>
    public sealed class Reconstruction : IDisposable
    {
        internal readonly ReconstructionHandle Handle;

        internal Reconstruction(ReconstructionHandle handle)
        {
            Handle = handle;
        }

        public int Width => (int)Info().Width;
        public int Height => (int)Info().Height;
        public double PixelSizeMm => Info().PixelSizeMm;
        /// <summary>Lowest height, mm: the black point of height.png.</summary>
        public double HeightMinMm => Info().HeightMinMm;
        /// <summary>Highest height, mm: the white point of height.png.</summary>
        public double HeightMaxMm => Info().HeightMaxMm;

        private NativeReconstructionInfo Info()
        {
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_reconstruction_get_info(Handle, out NativeReconstructionInfo info));
            return info;
        }

        /// <summary>Height in mm, Width × Height values, positive toward the camera.</summary>
        public float[] CopyHeightMm()
        {
            var values = new float[Width * Height];
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_reconstruction_copy_height_mm(Handle, values, (UIntPtr)values.Length));
            return values;
        }

        /// <summary>Unit normals, Width × Height × [x, y, z].</summary>
        public float[] CopyNormals()
        {
            var values = new float[3 * Width * Height];
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_reconstruction_copy_normals(Handle, values, (UIntPtr)values.Length));
            return values;
        }

        /// <summary>Linear RGB albedo, Width × Height × [r, g, b].</summary>
        public float[] CopyAlbedo()
        {
            var values = new float[3 * Width * Height];
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_reconstruction_copy_albedo(Handle, values, (UIntPtr)values.Length));
            return values;
        }

        public MeshData BuildMesh(MeshOptions options = null)
        {
            var native = (options ?? new MeshOptions()).ToNative();
            MicroTextureException.Check(UnsafeNativeMethods.mt_mesh_build(Handle, ref native, out MeshHandle mesh));
            using (mesh)
            {
                MicroTextureException.Check(UnsafeNativeMethods.mt_mesh_get_info(mesh, out NativeMeshInfo info));
                int vertices = (int)info.VertexCount, triangles = (int)info.TriangleCount;
                var data = new MeshData
                {
                    VerticesMm = new float[3 * vertices],
                    Triangles = new int[3 * triangles],
                    Uvs = new float[2 * vertices],
                    Colors = new byte[3 * vertices],
                };
                MicroTextureException.Check(UnsafeNativeMethods.mt_mesh_copy_vertices_mm(mesh, data.VerticesMm,
                    (UIntPtr)data.VerticesMm.Length));
                MicroTextureException.Check(UnsafeNativeMethods.mt_mesh_copy_triangles(mesh, data.Triangles,
                    (UIntPtr)data.Triangles.Length));
                MicroTextureException.Check(UnsafeNativeMethods.mt_mesh_copy_uvs(mesh, data.Uvs, (UIntPtr)data.Uvs.Length));
                MicroTextureException.Check(UnsafeNativeMethods.mt_mesh_copy_colors(mesh, data.Colors,
                    (UIntPtr)data.Colors.Length));
                return data;
            }
        }

        /// <summary>Writes every output (height.tiff, height.png, normals.png, albedo.png, meshes,
        /// report.json, …) into folder, all or nothing.</summary>
        public void WriteOutputs(string folder, NormalConvention normalConvention = NormalConvention.OpenGl,
            MeshOptions mesh = null, bool replace = false)
        {
            var native = UnsafeNativeMethods.mt_export_options_default();
            native.NormalConvention = (uint)normalConvention;
            native.Mesh = (mesh ?? new MeshOptions()).ToNative();
            native.Replace = replace;
            MicroTextureException.Check(UnsafeNativeMethods.mt_write_outputs(Handle,
                MicroTextureException.Utf8Path(folder, nameof(folder)), ref native));
        }

        public TextureStatistics Statistics(TextureMap map)
        {
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_reconstruction_statistics(Handle, (uint)map, out NativeTextureStatistics s));
            return new TextureStatistics
            {
                Mean = s.Mean,
                Variance = s.Variance,
                StdDev = s.StdDev,
                Skewness = s.Skewness,
                Uniformity = s.Uniformity,
                EntropyBits = s.EntropyBits,
                HistogramMin = s.HistogramMin,
                HistogramMax = s.HistogramMax,
                Histogram = s.Histogram,
            };
        }

        public void Dispose() => Handle.Dispose();
    }
}
