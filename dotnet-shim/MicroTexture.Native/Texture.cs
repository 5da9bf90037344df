// A texture over the C ABI (mt_texture): height (mm), normals and albedo on one pixel grid — a
// reconstruction's, one read from a texture folder, a preview or a remix — with its maps, meshes,
// statistics, analysis and written outputs. Remixing lives in Remix.cs.
using System;

namespace MicroTexture.Native
{
    /// <summary>Height (mm), unit normals and linear RGB albedo of one surface; maps are row-major,
    /// top image row first.</summary>
    public sealed partial class Texture : IDisposable
    {
        internal readonly TextureHandle Handle;

        internal Texture(TextureHandle handle)
        {
            Handle = handle;
        }

        /// <summary>A texture this library owns: its native memory reported to the collector.</summary>
        private static Texture Owned(TextureHandle handle)
        {
            var texture = new Texture(handle);
            handle.AddMemoryPressure(texture.Info().MemoryBytes);
            return texture;
        }

        /// <summary>Reads a reconstruction or remix folder (report.json, height.tiff, normals.tiff,
        /// albedo.png), as microtexture reconstruct and microtexture remix write them, or another
        /// instrument's file (X3P, SDF, SUR, PLU, OPD: pixel sizes from the file, non-measured
        /// points filled by Laplace interpolation, a uniform grey albedo).</summary>
        public static Texture Open(string folder)
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_texture_open(
                Utf8.NulTerminated(folder, nameof(folder)), out TextureHandle handle));
            return Owned(handle);
        }

        public int Width => (int)Info().Width;
        public int Height => (int)Info().Height;
        /// <summary>Distance between neighbouring columns (along x), mm: the pixel's size for the
        /// scanner's own textures, whose pixels are square.</summary>
        public double PixelSizeMm => Info().PixelSizeMm;
        /// <summary>Distance between neighbouring rows (along y), mm: PixelSizeMm but for another
        /// instrument's file whose pixels are not square.</summary>
        public double PixelSizeYMm => Info().PixelSizeYMm;
        /// <summary>Lowest height, mm: the black point of height.png.</summary>
        public double HeightMinMm => Info().HeightMinMm;
        /// <summary>Highest height, mm: the white point of height.png.</summary>
        public double HeightMaxMm => Info().HeightMaxMm;

        private NativeTextureInfo Info()
        {
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_texture_get_info(Handle, out NativeTextureInfo info));
            return info;
        }

        /// <summary>Height in mm, Width × Height values, positive toward the camera.</summary>
        public float[] CopyHeightMm()
        {
            var values = new float[Width * Height];
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_texture_copy_height_mm(Handle, values, (UIntPtr)values.Length));
            return values;
        }

        /// <summary>Unit normals, Width × Height × [x, y, z].</summary>
        public float[] CopyNormals()
        {
            var values = new float[3 * Width * Height];
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_texture_copy_normals(Handle, values, (UIntPtr)values.Length));
            return values;
        }

        /// <summary>Linear RGB albedo, Width × Height × [r, g, b].</summary>
        public float[] CopyAlbedo()
        {
            var values = new float[3 * Width * Height];
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_texture_copy_albedo(Handle, values, (UIntPtr)values.Length));
            return values;
        }

        public MeshData BuildMesh(MeshOptions options = null)
        {
            var native = (options ?? new MeshOptions()).ToNative();
            MicroTextureException.Check(UnsafeNativeMethods.mt_mesh_build(Handle, ref native, out MeshHandle mesh));
            using (mesh)
            {
                return MeshData.Copy(mesh);
            }
        }

        /// <summary>This texture at factor times the pixel size, for previews: each pixel the mean of a
        /// factor × factor block (normals renormalised), whole blocks only.</summary>
        public Texture Downsample(int factor)
        {
            if (factor < 1)
            {
                throw new ArgumentOutOfRangeException(nameof(factor), factor, "must be at least 1");
            }
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_texture_downsample(Handle, (UIntPtr)factor, out TextureHandle handle));
            return Owned(handle);
        }

        /// <summary>Writes the texture's outputs (height.tiff, height.png, normals.png, albedo.png, the
        /// meshes of meshes — null: every one, as the command line — and report.json with how the
        /// texture was made) into folder, all or nothing: what microtexture remix writes. outputs
        /// selects the outputs as the command line's --outputs does (null: every one); meshes
        /// narrows its mesh files.</summary>
        public void Write(string folder, NormalConvention normalConvention = NormalConvention.OpenGl,
            MeshOptions mesh = null, bool replace = false, MeshFormats meshes = null, string outputs = null)
        {
            using (var strings = new NativeStrings())
            {
                var native = ExportOptions.ToNative(normalConvention, mesh, replace, meshes, outputs, strings);
                MicroTextureException.Check(UnsafeNativeMethods.mt_texture_write(Handle,
                    Utf8.NulTerminated(folder, nameof(folder)), ref native));
            }
        }

        public unsafe TextureStatistics Statistics(TextureMap map)
        {
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_texture_map_statistics(Handle, (uint)map, out NativeTextureStatistics s));
            var histogram = new ulong[UnsafeNativeMethods.HistogramBins];
            for (int bin = 0; bin < histogram.Length; ++bin)
            {
                histogram[bin] = s.Histogram[bin];
            }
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
                Histogram = histogram,
            };
        }

        /// <summary>Every ISO 25178 parameter of the height (and the spectrum's summary), as
        /// microtexture analyze computes them.</summary>
        public AnalysisParameters Analyze(AnalysisOptions options = null)
        {
            var native = (options ?? new AnalysisOptions()).ToNative();
            MicroTextureException.Check(UnsafeNativeMethods.mt_analyze(Handle, ref native, out NativeAnalysis analysis));
            return new AnalysisParameters(analysis);
        }

        /// <summary>Writes analysis.json, haptic.json and (unless export.Plots is false) the plots
        /// and haptic.png into folder, all or nothing.</summary>
        public void WriteAnalysis(string folder, AnalysisOptions options = null, AnalysisExportOptions export = null)
        {
            var native = (options ?? new AnalysisOptions()).ToNative();
            var nativeExport = (export ?? new AnalysisExportOptions()).ToNative();
            MicroTextureException.Check(UnsafeNativeMethods.mt_write_analysis(Handle, ref native,
                Utf8.NulTerminated(folder, nameof(folder)), ref nativeExport));
        }

        public void Dispose() => Handle.Dispose();
    }
}
