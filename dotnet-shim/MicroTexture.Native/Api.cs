// The managed API over the C ABI: argument checks, then one native call, with results copied
// into managed arrays. Units are in the names (mm); the frame is the library's (x right,
// y up, z toward the camera).
using System;
using System.Linq;
using System.Runtime.ExceptionServices;
using System.Runtime.InteropServices;
using System.Threading;

namespace MicroTexture.Native
{
    /// <summary>A photometric-stereo solver of the library, by the name ReconstructOptions.Solver
    /// takes (mt_solver_get).</summary>
    public sealed class SolverInfo
    {
        public string Name { get; internal set; }
        /// <summary>What it does, in one line.</summary>
        public string Summary { get; internal set; }
        /// <summary>Whether a reconstruction uses it when ReconstructOptions.Solver is null.</summary>
        public bool IsDefault { get; internal set; }
    }

    /// <summary>The library's solvers.</summary>
    public static class Solvers
    {
        private static readonly Lazy<SolverInfo[]> all = new Lazy<SolverInfo[]>(() =>
            Enumerable.Range(0, (int)UnsafeNativeMethods.mt_solver_count()).Select(i =>
            {
                MicroTextureException.Check(UnsafeNativeMethods.mt_solver_get((UIntPtr)i, out NativeSolverInfo info));
                return new SolverInfo
                {
                    Name = Utf8.FromNative(info.Name),
                    Summary = Utf8.FromNative(info.Summary),
                    IsDefault = info.IsDefault != 0,
                };
            }).ToArray());

        /// <summary>Every solver, least squares (the baseline) first.</summary>
        public static System.Collections.Generic.IReadOnlyList<SolverInfo> All => all.Value;

        /// <summary>The name of the solver a reconstruction uses when none is named.</summary>
        public static string Default => all.Value.First(s => s.IsDefault).Name;
    }

    public enum Integration : uint
    {
        /// <summary>Least squares with Neumann boundary (Simchony et al. 1990).</summary>
        Poisson = 0,
        /// <summary>Periodic Fourier projection (Frankot &amp; Chellappa 1988).</summary>
        FrankotChellappa = 1,
        /// <summary>Poisson weighted by the solve's per-pixel confidence.</summary>
        WeightedPoisson = 2,
        /// <summary>Bilateral normal integration (Cao et al. 2022): steps are cut, not smeared.</summary>
        Bilateral = 3,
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
        /// <summary>The solver by name (Solvers.All: "least-squares", "robust", "dichromatic",
        /// "auto", …); null for the library's default (Solvers.Default). The library checks it.</summary>
        public string Solver { get; set; }
        public Integration Integration { get; set; } = Integration.Poisson;
        public CaptureEncoding Encoding { get; set; } = CaptureEncoding.FromCapture;
        /// <summary>Subtract the least-squares plane from the height: the same as Form =
        /// SurfaceForm.Plane (then Form must be None or Plane).</summary>
        public bool RemovePlane { get; set; }
        /// <summary>The F-operator applied to the height before it is stored, as the analysis applies
        /// it (default None: only the mean).</summary>
        public SurfaceForm Form { get; set; } = SurfaceForm.None;
        /// <summary>The polynomial's degree for SurfaceForm.Polynomial (1–10; the library checks).</summary>
        public int FormDegree { get; set; } = 1;
        /// <summary>L-filter nesting index λc, mm: wavelengths longer than this are removed from the
        /// height after the form (ISO 16610-61 Gaussian, 50 % at λc); 0 for none.</summary>
        public double LFilterMm { get; set; }
        /// <summary>Fit the reflectance after the solve: per-pixel F₀, GGX roughness and
        /// confidence (Texture.Reflectance), and the albedo as the fitted diffuse colour where a
        /// lobe is found. It takes 10–20 times the default solve; default false (no specular
        /// maps).</summary>
        public bool Reflectance { get; set; }

        /// <summary>The native options; strings holds the solver's name until the call is made.</summary>
        internal NativeReconstructOptions ToNative(NativeStrings strings)
        {
            if (FormDegree < 0)
            {
                throw new ArgumentOutOfRangeException(nameof(FormDegree), FormDegree, "must not be negative");
            }
            var native = UnsafeNativeMethods.mt_reconstruct_options_default();
            native.Solver = strings.Add(Solver);
            native.Integration = (uint)Integration;
            native.Encoding = (uint)Encoding;
            native.RemovePlane = UnsafeNativeMethods.Flag(RemovePlane);
            native.Form = (uint)Form;
            native.FormDegree = (uint)FormDegree;
            native.LFilterMm = LFilterMm;
            native.Reflectance = UnsafeNativeMethods.Flag(Reflectance);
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
        /// <summary>0: the grid of Step; above 0: an adaptive mesh (Step 1) within this many µm of every
        /// pixel centre vertically.</summary>
        public double MaxErrorUm { get; set; }
        /// <summary>With MaxErrorUm above 0, stop at this many triangles (0: no budget).</summary>
        public int MaxTriangles { get; set; }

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
            if (MaxTriangles < 0)
            {
                throw new ArgumentOutOfRangeException(nameof(MaxTriangles), MaxTriangles, "must not be negative");
            }
            native.MaxErrorUm = MaxErrorUm;
            native.MaxTriangles = (UIntPtr)MaxTriangles;
            return native;
        }
    }

    /// <summary>Which mesh files WriteOutputs writes beside the maps: mesh.obj (with its material
    /// mesh.mtl), mesh.ply, mesh.stl. Written as on the command line (--meshes): "none", or the
    /// formats separated by commas ("obj,ply,stl").</summary>
    public sealed class MeshFormats
    {
        public bool Obj { get; set; }
        public bool Ply { get; set; }
        public bool Stl { get; set; }

        /// <summary>No mesh file: the maps, the preview and report.json only.</summary>
        public static MeshFormats None => new MeshFormats();
        /// <summary>Every mesh file (what the command line writes by default).</summary>
        public static MeshFormats All => new MeshFormats { Obj = true, Ply = true, Stl = true };

        /// <summary>"none", or obj, ply and stl in any subset, separated by commas; anything else is
        /// an ArgumentException naming the text.</summary>
        public static MeshFormats Parse(string text)
        {
            var formats = new MeshFormats();
            if ((text ?? "").Trim() == "none")
            {
                return formats;
            }
            foreach (string name in (text ?? "").Split(','))
            {
                switch (name.Trim())
                {
                    case "obj": formats.Obj = true; break;
                    case "ply": formats.Ply = true; break;
                    case "stl": formats.Stl = true; break;
                    default:
                        throw new ArgumentException("`" + text + "`: expected none or mesh formats among obj, ply, stl separated by commas (e.g. obj,stl)");
                }
            }
            return formats;
        }

        public override string ToString()
        {
            string names = string.Join(",", new[] { Obj ? "obj" : null, Ply ? "ply" : null, Stl ? "stl" : null }
                .Where(name => name != null));
            return names.Length == 0 ? "none" : names;
        }
    }

    /// <summary>The export options of Reconstruction.WriteOutputs and Texture.Write.</summary>
    internal static class ExportOptions
    {
        /// <summary>outputs: null for every output, else the command line's --outputs text
        /// (e.g. "maps,stl" or "-meshes,-analysis"), held in strings until the call.</summary>
        internal static NativeExportOptions ToNative(NormalConvention normalConvention, MeshOptions mesh,
            bool replace, MeshFormats meshes, string outputs, NativeStrings strings)
        {
            var native = UnsafeNativeMethods.mt_export_options_default();
            native.NormalConvention = (uint)normalConvention;
            native.Mesh = (mesh ?? new MeshOptions()).ToNative();
            native.Replace = UnsafeNativeMethods.Flag(replace);
            if (meshes != null)
            {
                native.MeshObj = UnsafeNativeMethods.Flag(meshes.Obj);
                native.MeshPly = UnsafeNativeMethods.Flag(meshes.Ply);
                native.MeshStl = UnsafeNativeMethods.Flag(meshes.Stl);
            }
            native.Outputs = strings.Add(outputs);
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

    /// <summary>A mesh copied out of the library: vertices (3 per vertex: mm for a height mesh,
    /// the design's units for a displaced design), triangle indices (3 per triangle,
    /// counter-clockwise from outside), UVs (2 per vertex, v up) and 8-bit sRGB colours (3 per
    /// vertex) — both empty for a displaced design.</summary>
    public sealed class MeshData
    {
        public float[] VerticesMm { get; internal set; }
        public int[] Triangles { get; internal set; }
        public float[] Uvs { get; internal set; }
        public byte[] Colors { get; internal set; }
        public int VertexCount => VerticesMm.Length / 3;
        public int TriangleCount => Triangles.Length / 3;

        internal static MeshData Copy(MeshHandle mesh)
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_mesh_get_info(mesh, out NativeMeshInfo info));
            int vertices = (int)info.VertexCount, triangles = (int)info.TriangleCount;
            var data = new MeshData
            {
                VerticesMm = new float[3 * vertices],
                Triangles = new int[3 * triangles],
                Uvs = new float[info.HasUvs == 1 ? 2 * vertices : 0],
                Colors = new byte[info.HasColors == 1 ? 3 * vertices : 0],
            };
            MicroTextureException.Check(UnsafeNativeMethods.mt_mesh_copy_vertices_mm(mesh, data.VerticesMm,
                (UIntPtr)data.VerticesMm.Length));
            MicroTextureException.Check(UnsafeNativeMethods.mt_mesh_copy_triangles(mesh, data.Triangles,
                (UIntPtr)data.Triangles.Length));
            if (data.Uvs.Length > 0)
            {
                MicroTextureException.Check(UnsafeNativeMethods.mt_mesh_copy_uvs(mesh, data.Uvs, (UIntPtr)data.Uvs.Length));
            }
            if (data.Colors.Length > 0)
            {
                MicroTextureException.Check(UnsafeNativeMethods.mt_mesh_copy_colors(mesh, data.Colors,
                    (UIntPtr)data.Colors.Length));
            }
            return data;
        }
    }

    /// <summary>A capture (capture.json and its images), opened by the library.</summary>
    public sealed class Capture : IDisposable
    {
        internal readonly CaptureHandle Handle;

        private Capture(CaptureHandle handle)
        {
            Handle = handle;
            handle.AddMemoryPressure(Info().MemoryBytes);
        }

        public static string LibraryVersion => Utf8.FromNative(UnsafeNativeMethods.mt_version());

        /// <summary>Opens a capture folder (capture.json, format microtexture-capture/1).</summary>
        public static Capture Open(string folder)
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_capture_open(
                Utf8.NulTerminated(folder, nameof(folder)), out CaptureHandle handle));
            return new Capture(handle);
        }

        /// <summary>Opens a folder of images described by a device profile (profile.json, format
        /// microtexture-profile/1) instead of its capture.json.</summary>
        public static Capture OpenWithProfile(string folder, string profile)
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_capture_open_with_profile(
                Utf8.NulTerminated(folder, nameof(folder)),
                Utf8.NulTerminated(profile, nameof(profile)), out CaptureHandle handle));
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
            using (var strings = new NativeStrings())
            using (var run = new NativeRun(progress, cancel))
            {
                var native = (options ?? new ReconstructOptions()).ToNative(strings);
                Status status = UnsafeNativeMethods.mt_reconstruct(Handle, ref native, run.Callback, IntPtr.Zero,
                    run.CancelFlag, out ReconstructionHandle handle);
                run.Finish(status, handle);
                return new Reconstruction(handle);
            }
        }

        /// <summary>Scans a sample into the capture folder outFolder with the device profile
        /// (profile.json): the LED ring and camera, or simulated ones (ScanOptions.SimulateSurface).
        /// progress (may be null) receives the fraction done before each image; cancelling the token
        /// stops the scan between frames. On any failure the LEDs are off and no folder is left.</summary>
        public static Capture Scan(string profile, string outFolder, ScanOptions options = null,
            Action<double, string> progress = null, CancellationToken cancel = default(CancellationToken))
        {
            byte[] profilePath = Utf8.NulTerminated(profile, nameof(profile));
            byte[] folder = Utf8.NulTerminated(outFolder, nameof(outFolder));
            using (var strings = new NativeStrings())
            using (var run = new NativeRun(progress, cancel))
            {
                var native = (options ?? new ScanOptions()).ToNative(strings);
                Status status = UnsafeNativeMethods.mt_scan(profilePath, folder, ref native, run.Callback, IntPtr.Zero,
                    run.CancelFlag, out CaptureHandle handle);
                run.Finish(status, handle);
                return new Capture(handle);
            }
        }

        public void Dispose() => Handle.Dispose();
    }

    /// <summary>The result of a reconstruction: its Texture (maps row-major, top image row first)
    /// and the fit's diagnostics, which WriteOutputs writes beside the maps.</summary>
    public sealed class Reconstruction : IDisposable
    {
        internal readonly ReconstructionHandle Handle;

        internal Reconstruction(ReconstructionHandle handle)
        {
            Handle = handle;
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_reconstruction_get_info(Handle, out NativeReconstructionInfo info));
            handle.AddMemoryPressure(info.MemoryBytes);
            Texture = new Texture(TextureHandle.Borrow(handle));
        }

        /// <summary>The reconstructed surface: maps, meshes, analysis and remixing. Part of this
        /// reconstruction: disposed with it.</summary>
        public Texture Texture { get; }

        /// <summary>Writes the outputs (height.tiff, height.png, normals.png, albedo.png, the meshes of
        /// meshes — null: every one, as the command line — report.json, …) into folder, all or
        /// nothing. With replace, this library's outputs of an earlier run that this set does not
        /// write (meshes left out now) are removed with the old set. outputs selects the outputs as
        /// the command line's --outputs does (null: every one); meshes narrows its mesh files.</summary>
        public void WriteOutputs(string folder, NormalConvention normalConvention = NormalConvention.OpenGl,
            MeshOptions mesh = null, bool replace = false, MeshFormats meshes = null, string outputs = null)
        {
            using (var strings = new NativeStrings())
            {
                var native = ExportOptions.ToNative(normalConvention, mesh, replace, meshes, outputs, strings);
                MicroTextureException.Check(UnsafeNativeMethods.mt_write_outputs(Handle,
                    Utf8.NulTerminated(folder, nameof(folder)), ref native));
            }
        }

        public void Dispose()
        {
            Texture.Dispose();
            Handle.Dispose();
        }
    }

    /// <summary>What and how to scan; the defaults are those of mt_scan_options_default.</summary>
    public sealed class ScanOptions
    {
        /// <summary>Serial port of the LED ring; null finds the port that answers the handshake.</summary>
        public string RingPort { get; set; }
        /// <summary>Camera index or a part of its name; null is camera 0.</summary>
        public string Camera { get; set; }
        /// <summary>Requested camera resolution in pixels; 0 × 0 is the camera's highest.</summary>
        public int CameraWidth { get; set; }
        public int CameraHeight { get; set; }
        /// <summary>Frames always discarded after each LED change.</summary>
        public int SettleFrames { get; set; } = 1;
        /// <summary>Further frames discarded at most while the image still changes (0: no check).</summary>
        public int MaxSettleFrames { get; set; } = 8;
        public int AverageFrames { get; set; } = 2;
        /// <summary>Brightness of the lit LED, 1–255.</summary>
        public int Brightness { get; set; } = 255;
        public bool Replace { get; set; }
        /// <summary>null scans the real devices; a synthetic surface (twill, sandpaper, fdm,
        /// jacquard, white-card) scans simulated ones.</summary>
        public string SimulateSurface { get; set; }
        public int SimulatedWidth { get; set; } = 640;
        public int SimulatedHeight { get; set; } = 480;

        internal NativeScanOptions ToNative(NativeStrings strings)
        {
            var native = UnsafeNativeMethods.mt_scan_options_default();
            native.RingPort = strings.Add(RingPort);
            native.Camera = strings.Add(Camera);
            native.CameraWidth = Unsigned(CameraWidth, nameof(CameraWidth));
            native.CameraHeight = Unsigned(CameraHeight, nameof(CameraHeight));
            native.SettleFrames = Unsigned(SettleFrames, nameof(SettleFrames));
            native.MaxSettleFrames = Unsigned(MaxSettleFrames, nameof(MaxSettleFrames));
            native.AverageFrames = Unsigned(AverageFrames, nameof(AverageFrames));
            native.Brightness = Unsigned(Brightness, nameof(Brightness));
            native.Replace = UnsafeNativeMethods.Flag(Replace);
            native.SimulateSurface = strings.Add(SimulateSurface);
            native.SimulatedWidth = Unsigned(SimulatedWidth, nameof(SimulatedWidth));
            native.SimulatedHeight = Unsigned(SimulatedHeight, nameof(SimulatedHeight));
            return native;
        }

        private static uint Unsigned(int value, string name)
        {
            if (value < 0)
            {
                throw new ArgumentOutOfRangeException(name, value, "must not be negative");
            }
            return (uint)value;
        }
    }

    /// <summary>NUL-terminated UTF-8 copies of strings for native structs, freed together.</summary>
    internal sealed class NativeStrings : IDisposable
    {
        private readonly System.Collections.Generic.List<IntPtr> allocations = new System.Collections.Generic.List<IntPtr>();

        internal IntPtr Add(string text)
        {
            if (text == null)
            {
                return IntPtr.Zero;
            }
            byte[] bytes = Utf8.NulTerminated(text, nameof(text));
            IntPtr memory = Marshal.AllocHGlobal(bytes.Length);
            allocations.Add(memory);
            Marshal.Copy(bytes, 0, memory, bytes.Length);
            return memory;
        }

        /// <summary>A native array of the strings' copies (IntPtr.Zero for none); a null string is
        /// a NULL element.</summary>
        internal IntPtr AddArray(System.Collections.Generic.IList<string> texts)
        {
            if (texts.Count == 0)
            {
                return IntPtr.Zero;
            }
            IntPtr array = Marshal.AllocHGlobal(texts.Count * IntPtr.Size);
            allocations.Add(array);
            for (int i = 0; i < texts.Count; ++i)
            {
                Marshal.WriteIntPtr(array, i * IntPtr.Size, Add(texts[i]));
            }
            return array;
        }

        public void Dispose()
        {
            foreach (IntPtr memory in allocations)
            {
                Marshal.FreeHGlobal(memory);
            }
            allocations.Clear();
        }
    }

    /// <summary>A native call's progress callback and cancel flag. An exception of the caller's
    /// progress action must not unwind through native frames: it is kept, the run is cancelled at
    /// the next check, and Finish rethrows it.</summary>
    internal sealed class NativeRun : IDisposable
    {
        internal readonly IntPtr CancelFlag = Marshal.AllocHGlobal(sizeof(int));
        internal readonly NativeProgressCallback Callback;
        private readonly CancellationTokenRegistration registration;
        private Exception callbackError;

        internal NativeRun(Action<double, string> progress, CancellationToken cancel)
        {
            Marshal.WriteInt32(CancelFlag, 0);
            if (progress != null)
            {
                Callback = (userData, fraction, stage) =>
                {
                    try
                    {
                        progress(fraction, Utf8.FromNative(stage));
                    }
                    catch (Exception e)
                    {
                        callbackError = callbackError ?? e;
                        Marshal.WriteInt32(CancelFlag, 1);
                    }
                };
            }
            registration = cancel.Register(() => Marshal.WriteInt32(CancelFlag, 1));
        }

        /// <summary>Rethrows the progress action's exception (releasing the result), else turns
        /// the status into an exception.</summary>
        internal void Finish(Status status, SafeHandle result)
        {
            if (callbackError != null)
            {
                result.Dispose();
                ExceptionDispatchInfo.Capture(callbackError).Throw();
            }
            MicroTextureException.Check(status);
        }

        public void Dispose()
        {
            // The token must not write the flag once it is freed.
            registration.Dispose();
            GC.KeepAlive(Callback);
            Marshal.FreeHGlobal(CancelFlag);
        }
    }
}
