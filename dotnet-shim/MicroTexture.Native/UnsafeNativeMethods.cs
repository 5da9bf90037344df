// P/Invoke declarations of include/microtexture.h, one to one. Structs mirror the header's
// field order and types (size_t as UIntPtr, pointers as IntPtr, uint8_t flags as byte); enums
// travel as uint, as in the header. Every struct is blittable (no bool, string or managed
// array), so .NET Framework passes it by value without marshalling: ffi/tests/csharp.rs checks
// the fields against the header, the NUnit BlittableStructs test the runtime's view.
using System;
using System.Runtime.InteropServices;

namespace MicroTexture.Native
{
    /// <summary>The library's status codes (mt_status).</summary>
    public enum Status : uint
    {
        Ok = 0,
        NullArgument = 1000,
        BufferTooSmall = 1001,
        InvalidArgument = 1002,
        Panic = 1003,
        Manifest = 2000,
        Image = 2001,
        DegenerateLights = 2002,
        Parameter = 2003,
        OutputExists = 2004,
        Io = 2005,
        Cancelled = 2006,
        Device = 2007,
        Busy = 2008,
        Budget = 2009,
        OutOfMemory = 2010,
        Library = 2011,
        Format = 2012,
        Other = 2099,
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeReconstructOptions
    {
        public IntPtr Solver;
        public uint Integration;
        public uint Encoding;
        public byte RemovePlane;
        public uint Form;
        public uint FormDegree;
        public double LFilterMm;
        public ulong MaxMemoryMib;
        public byte Reflectance;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeSolverInfo
    {
        public IntPtr Name;
        public IntPtr Summary;
        public byte IsDefault;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeScanOptions
    {
        public IntPtr RingPort;
        public IntPtr Camera;
        public uint CameraWidth;
        public uint CameraHeight;
        public uint SettleFrames;
        public uint MaxSettleFrames;
        public uint AverageFrames;
        public uint Brightness;
        public byte Replace;
        public IntPtr SimulateSurface;
        public uint SimulatedWidth;
        public uint SimulatedHeight;
        public uint SimulatedRingFault;
        public uint SimulatedCameraFault;
        public uint SimulatedFaultAfter;
        public ulong MaxMemoryMib;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeMeshOptions
    {
        public UIntPtr Step;
        public double ReliefExaggeration;
        public double BaseThicknessMm;
        public double MaxErrorUm;
        public UIntPtr MaxTriangles;
        public byte AboveNoise;
        public ulong MaxMemoryMib;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeExportOptions
    {
        public uint NormalConvention;
        public NativeMeshOptions Mesh;
        public byte Replace;
        public byte MeshObj;
        public byte MeshPly;
        public byte MeshStl;
        public IntPtr Outputs;
        public ulong MaxMemoryMib;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeDeviceDescription
    {
        public double PixelSizeMm;
        public uint Encoding;
        public IntPtr Dark;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeCaptureInfo
    {
        public UIntPtr Width;
        public UIntPtr Height;
        public UIntPtr ImageCount;
        public double PixelSizeMm;
        public UIntPtr MemoryBytes;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeReconstructionInfo
    {
        public UIntPtr MemoryBytes;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeTextureInfo
    {
        public UIntPtr Width;
        public UIntPtr Height;
        public double PixelSizeMm;
        public double HeightMinMm;
        public double HeightMaxMm;
        public UIntPtr MemoryBytes;
        public double PixelSizeYMm;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeReflectanceInfo
    {
        public byte HasMaps;
        public byte HasConfidence;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeTileOptions
    {
        public byte WholePeriods;
        public ulong MaxMemoryMib;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeTilePeriods
    {
        public double XMm;
        public double YMm;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeGrowOptions
    {
        public double WidthMm;
        public double HeightMm;
        public uint Method;
        public ulong Seed;
        public double PatchMm;
        public ulong MaxMemoryMib;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeAttractor
    {
        public double XMm;
        public double YMm;
        public double RadiusMm;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeBlendOptions
    {
        public double T;
        public IntPtr Mask;
        public IntPtr Attractors;
        public UIntPtr AttractorCount;
        public uint Method;
        public ulong Seed;
        public ulong MaxMemoryMib;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeMatchTargets
    {
        public double SqUm;
        public double Ssk;
        public double Sku;
        public double PsdSlope;
        public double Scale;
        public double Stretch;
        public double RotateDeg;
        public ulong MaxMemoryMib;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeMeshInfo
    {
        public UIntPtr VertexCount;
        public UIntPtr TriangleCount;
        public byte HasUvs;
        public byte HasColors;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativePrintOptions
    {
        public double Scale;
        public double ReliefExaggeration;
        public double BaseMm;
        public double MaxErrorUm;
        public UIntPtr MaxTriangles;
        public byte AboveNoise;
        public double NozzleMm;
        public ulong MaxMemoryMib;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeSolidInfo
    {
        public UIntPtr TopTriangles;
        public double DeviationUm;
        public double VolumeMm3;
        public double ExtentXMm;
        public double ExtentYMm;
        public double ExtentZMm;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeDesign
    {
        public IntPtr Positions;
        public UIntPtr VertexCount;
        public IntPtr Triangles;
        public UIntPtr TriangleCount;
        public IntPtr Uvs;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeDisplaceOptions
    {
        public uint Mapping;
        public uint Axis;
        public byte OriginGiven;
        public double OriginXMm;
        public double OriginYMm;
        public double OriginZMm;
        public double RadiusMm;
        public double TileWidthMm;
        public double TileHeightMm;
        public byte WholePeriods;
        public double ReliefExaggeration;
        public UIntPtr MaxFaces;
        public double UnitMm;
        public ulong MaxMemoryMib;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeDisplaceReport
    {
        public UIntPtr WeldedVertices;
        public UIntPtr Passes;
        public double TexturePixelMm;
        public double LongestEdgeMm;
        public byte StoppedAtFaceBudget;
        public double TileWidthMm;
        public double TileHeightMm;
        public double OffsetMinMm;
        public double OffsetMaxMm;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal unsafe struct NativeRenderMapping
    {
        public uint Mapping;
        public fixed double OriginMm[3];
        public fixed double XAxis[3];
        public fixed double YAxis[3];
        public fixed double XIntervalMm[2];
        public fixed double YIntervalMm[2];
        public fixed double ZIntervalMm[2];
        public double RadiusMm;
        public fixed double Repeat[2];
        public fixed double Offset[2];
        public byte Exact;
        public double TileWidthMm;
        public double TileHeightMm;
        public double BlackMm;
        public double WhiteMm;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal unsafe struct NativeTextureStatistics
    {
        public double Mean;
        public double Variance;
        public double StdDev;
        public double Skewness;
        public double Uniformity;
        public double EntropyBits;
        public double HistogramMin;
        public double HistogramMax;
        public fixed ulong Histogram[UnsafeNativeMethods.HistogramBins];
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeAnalysisOptions
    {
        public uint Form;
        public uint FormDegree;
        public double SFilterMm;
        public double LFilterMm;
        public byte IsoNesting;
        public ulong MaxMemoryMib;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeAnalysisExportOptions
    {
        public double SpeedMmS;
        public double DirectionDeg;
        public byte Plots;
        public byte Replace;
        public ulong MaxMemoryMib;
    }

    /// <summary>mt_analysis: the filters as applied, then every parameter in AnalysisParameters.Names'
    /// order.</summary>
    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeAnalysis
    {
        public double SFilterMm;
        public double LFilterMm;
        public double SaUm;
        public double SqUm;
        public double Ssk;
        public double Sku;
        public double SpUm;
        public double SvUm;
        public double SzUm;
        public double Sdq;
        public double SdrPercent;
        public double SalMm;
        public double Str;
        public double StdDeg;
        public double SkUm;
        public double SpkUm;
        public double SvkUm;
        public double Smr1Percent;
        public double Smr2Percent;
        public double VmpMlM2;
        public double VmcMlM2;
        public double VvcMlM2;
        public double VvvMlM2;
        public double SpdPerMm2;
        public double SpcPerMm;
        public double DominantPeriodMm;
        public double DominantDirectionDeg;
        public double LayDirectionDeg;
        public double PsdSlope;
        public double HurstExponent;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeLibraryEntry
    {
        public IntPtr Name;
        public IntPtr Material;
        public IntPtr Tags;
        public UIntPtr TagCount;
        public IntPtr Notes;
        public IntPtr Sample;
        public IntPtr Date;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeLibraryAdded
    {
        public long Id;
        public byte Relinked;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeLibraryRecord
    {
        public long Id;
        public IntPtr Name;
        public IntPtr Material;
        public IntPtr Tags;
        public UIntPtr TagCount;
        public IntPtr Notes;
        public IntPtr Sample;
        public IntPtr Date;
        public IntPtr AddedUtc;
        public IntPtr Folder;
        public IntPtr ContentHash;
        public UIntPtr Width;
        public UIntPtr Height;
        public double PixelSizeMm;
        public double SaUm;
        public double SqUm;
        public double Ssk;
        public double Sku;
        public double SzUm;
        public double Sdq;
        public double SalMm;
        public double Str;
        public double DominantPeriodMm;
        public double LayDirectionDeg;
        public double PsdSlope;
        public UIntPtr ThumbnailPngBytes;
        public IntPtr Json;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeLibraryMatch
    {
        public long Id;
        public IntPtr Name;
        public IntPtr Material;
        public double Distance;
        public double GeometryDistance;
        public double ColourDistance;
        public IntPtr Reasons;
        public UIntPtr ReasonCount;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeSearchOptions
    {
        public UIntPtr K;
        public double ParameterWeight;
        public double SpectrumWeight;
        public double LayWeight;
        public double ColourWeight;
        public ulong MaxMemoryMib;
    }

    [UnmanagedFunctionPointer(CallingConvention.Cdecl)]
    internal delegate void NativeProgressCallback(IntPtr userData, double fraction, IntPtr stage);

    internal static class UnsafeNativeMethods
    {
        /// <summary>The library's file name without prefix and extension: libmicrotexture.so,
        /// libmicrotexture.dylib, microtexture.dll.</summary>
        internal const string Library = "microtexture";
        internal const int HistogramBins = 256;

        /// <summary>A flag field's value: 1 or 0.</summary>
        internal static byte Flag(bool value) => value ? (byte)1 : (byte)0;

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern IntPtr mt_version();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern UIntPtr mt_last_error_length();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_last_error([Out] byte[] buffer, UIntPtr bufferLen);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_capture_open(byte[] folder, out CaptureHandle capture);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_capture_open_with_profile(byte[] folder, byte[] profile,
            out CaptureHandle capture);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_capture_get_info(CaptureHandle capture, out NativeCaptureInfo info);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern void mt_capture_free(IntPtr capture);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern UIntPtr mt_solver_count();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_solver_get(UIntPtr index, out NativeSolverInfo info);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeReconstructOptions mt_reconstruct_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_reconstruct(CaptureHandle capture, ref NativeReconstructOptions options,
            NativeProgressCallback progress, IntPtr userData, IntPtr cancel, out ReconstructionHandle reconstruction);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeScanOptions mt_scan_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_scan(byte[] profile, byte[] outFolder, ref NativeScanOptions options,
            NativeProgressCallback progress, IntPtr userData, IntPtr cancel, out CaptureHandle capture);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_reconstruction_get_info(ReconstructionHandle reconstruction,
            out NativeReconstructionInfo info);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern void mt_reconstruction_free(IntPtr reconstruction);

        /// <summary>Borrowed: valid while the reconstruction is, never freed.</summary>
        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern IntPtr mt_reconstruction_texture(ReconstructionHandle reconstruction);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_texture_open(byte[] folder, out TextureHandle texture);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_texture_get_info(TextureHandle texture, out NativeTextureInfo info);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_texture_copy_normals(TextureHandle texture, [Out] float[] buffer,
            UIntPtr bufferLen);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_texture_copy_albedo(TextureHandle texture, [Out] float[] buffer,
            UIntPtr bufferLen);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_texture_reflectance_info(TextureHandle texture, out NativeReflectanceInfo info);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_texture_copy_reflectance(TextureHandle texture, uint map, [Out] float[] buffer,
            UIntPtr bufferLen);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_texture_copy_height_mm(TextureHandle texture, [Out] float[] buffer,
            UIntPtr bufferLen);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_texture_map_statistics(TextureHandle texture, uint map,
            out NativeTextureStatistics statistics);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_texture_downsample(TextureHandle texture, UIntPtr factor,
            out TextureHandle downsampled);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_texture_write(TextureHandle texture, byte[] folder,
            ref NativeExportOptions options);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern void mt_texture_free(IntPtr texture);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeTileOptions mt_tile_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeGrowOptions mt_grow_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeBlendOptions mt_blend_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeMatchTargets mt_match_targets_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_remix_tile(TextureHandle texture, ref NativeTileOptions options,
            out TextureHandle tile, out NativeTilePeriods periods);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_remix_grow(TextureHandle texture, ref NativeGrowOptions options,
            out TextureHandle grown);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_remix_blend(TextureHandle a, TextureHandle b, ref NativeBlendOptions options,
            out TextureHandle blended, out uint method);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_remix_match(TextureHandle texture, ref NativeMatchTargets targets,
            out TextureHandle matched);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeExportOptions mt_export_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_write_outputs(ReconstructionHandle reconstruction, byte[] folder,
            ref NativeExportOptions options);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeAnalysisOptions mt_analysis_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeAnalysisExportOptions mt_analysis_export_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_analyze(TextureHandle texture, ref NativeAnalysisOptions options,
            out NativeAnalysis analysis);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_write_analysis(TextureHandle texture,
            ref NativeAnalysisOptions options, byte[] folder, ref NativeAnalysisExportOptions exportOptions);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeDisplaceOptions mt_displace_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_displace(TextureHandle texture, ref NativeDesign design,
            ref NativeDisplaceOptions options, NativeProgressCallback progress, IntPtr userData, IntPtr cancel,
            out MeshHandle mesh, out NativeDisplaceReport report);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_displace_render(TextureHandle texture, ref NativeDesign design,
            ref NativeDisplaceOptions options, out TextureHandle tile, out NativeRenderMapping mapping);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativePrintOptions mt_print_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_print_solid(TextureHandle texture, ref NativePrintOptions options,
            NativeProgressCallback progress, IntPtr userData, IntPtr cancel, out SolidHandle solid);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_solid_get_info(SolidHandle solid, out NativeSolidInfo info);

        /// <summary>Borrowed: valid while the solid is, never freed.</summary>
        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern IntPtr mt_solid_mesh(SolidHandle solid);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_solid_write(SolidHandle solid, byte[] output, byte[] report, byte replace);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern void mt_solid_free(IntPtr solid);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeMeshOptions mt_mesh_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_mesh_build(TextureHandle texture, ref NativeMeshOptions options,
            out MeshHandle mesh);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_mesh_get_info(MeshHandle mesh, out NativeMeshInfo info);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_mesh_copy_vertices_mm(MeshHandle mesh, [Out] float[] buffer, UIntPtr bufferLen);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_mesh_copy_triangles(MeshHandle mesh, [Out] int[] buffer, UIntPtr bufferLen);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_mesh_copy_uvs(MeshHandle mesh, [Out] float[] buffer, UIntPtr bufferLen);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_mesh_copy_colors(MeshHandle mesh, [Out] byte[] buffer, UIntPtr bufferLen);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern void mt_mesh_free(IntPtr mesh);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeDeviceDescription mt_device_description_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_calibrate_lights(byte[] sphereFolder, byte[] mask, byte[] outCalibration,
            byte[] outProfile, ref NativeDeviceDescription device, byte replace);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_calibrate_ring(IntPtr[] sphereFolders, UIntPtr sphereFolderCount,
            double ballDiameterMm, byte[] outProfile, ref NativeDeviceDescription device, byte[] outCalibration,
            byte replace);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_calibrate_flat(byte[] whiteFolder, byte[] profile, uint degree,
            byte[] outProfile, byte inPlace, byte replace);
        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_create(byte[] path, out LibraryHandle library);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_open(byte[] path, out LibraryHandle library);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_add(LibraryHandle library, byte[] folder, ref NativeLibraryEntry entry,
            out NativeLibraryAdded added);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_count(LibraryHandle library, out UIntPtr count);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_list(LibraryHandle library, out LibraryRecordsHandle records);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_find(LibraryHandle library, byte[] name, out LibraryRecordsHandle records);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_remove(LibraryHandle library, byte[] name);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_export(LibraryHandle library, byte[] path, uint format, byte replace);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern void mt_library_free(IntPtr library);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_records_count(LibraryRecordsHandle records, out UIntPtr count);

        /// <summary>The record's strings are the records handle's: read them before it is released.</summary>
        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_records_get(LibraryRecordsHandle records, UIntPtr index,
            out NativeLibraryRecord record);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_records_copy_thumbnail_png(LibraryRecordsHandle records, UIntPtr index,
            [Out] byte[] buffer, UIntPtr bufferLen);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern void mt_library_records_free(IntPtr records);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeSearchOptions mt_search_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_search_folder(LibraryHandle library, byte[] folder,
            ref NativeSearchOptions options, out LibraryMatchesHandle matches);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_search_texture(LibraryHandle library, TextureHandle texture,
            ref NativeSearchOptions options, out LibraryMatchesHandle matches);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_matches_count(LibraryMatchesHandle matches, out UIntPtr count);

        /// <summary>The match's strings are the matches handle's: read them before it is released.</summary>
        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_library_matches_get(LibraryMatchesHandle matches, UIntPtr index,
            out NativeLibraryMatch match);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern void mt_library_matches_free(IntPtr matches);
    }
}
