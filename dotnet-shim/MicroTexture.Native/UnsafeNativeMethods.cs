// P/Invoke declarations of include/microtexture.h, one to one. Structs mirror the header's
// field order and types (size_t as UIntPtr); enums travel as uint, as in the header.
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
        Other = 2099,
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeReconstructOptions
    {
        public uint Solver;
        public uint Integration;
        public uint Encoding;
        [MarshalAs(UnmanagedType.U1)] public bool RemovePlane;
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
        [MarshalAs(UnmanagedType.U1)] public bool Replace;
        public IntPtr SimulateSurface;
        public uint SimulatedWidth;
        public uint SimulatedHeight;
        public uint SimulatedRingFault;
        public uint SimulatedCameraFault;
        public uint SimulatedFaultAfter;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeMeshOptions
    {
        public UIntPtr Step;
        public double ReliefExaggeration;
        public double BaseThicknessMm;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeExportOptions
    {
        public uint NormalConvention;
        public NativeMeshOptions Mesh;
        [MarshalAs(UnmanagedType.U1)] public bool Replace;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeCaptureInfo
    {
        public UIntPtr Width;
        public UIntPtr Height;
        public UIntPtr ImageCount;
        public double PixelSizeMm;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeReconstructionInfo
    {
        public UIntPtr Width;
        public UIntPtr Height;
        public double PixelSizeMm;
        public double HeightMinMm;
        public double HeightMaxMm;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeMeshInfo
    {
        public UIntPtr VertexCount;
        public UIntPtr TriangleCount;
    }

    [StructLayout(LayoutKind.Sequential)]
    internal struct NativeTextureStatistics
    {
        public double Mean;
        public double Variance;
        public double StdDev;
        public double Skewness;
        public double Uniformity;
        public double EntropyBits;
        public double HistogramMin;
        public double HistogramMax;
        [MarshalAs(UnmanagedType.ByValArray, SizeConst = UnsafeNativeMethods.HistogramBins)]
        public ulong[] Histogram;
    }

    [UnmanagedFunctionPointer(CallingConvention.Cdecl)]
    internal delegate void NativeProgressCallback(IntPtr userData, double fraction, IntPtr stage);

    internal static class UnsafeNativeMethods
    {
        /// <summary>The library's file name without prefix and extension: libmicrotexture.so,
        /// libmicrotexture.dylib, microtexture.dll.</summary>
        internal const string Library = "microtexture";
        internal const int HistogramBins = 256;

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
        internal static extern Status mt_reconstruction_copy_normals(ReconstructionHandle reconstruction,
            [Out] float[] buffer, UIntPtr bufferLen);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_reconstruction_copy_albedo(ReconstructionHandle reconstruction,
            [Out] float[] buffer, UIntPtr bufferLen);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_reconstruction_copy_height_mm(ReconstructionHandle reconstruction,
            [Out] float[] buffer, UIntPtr bufferLen);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern void mt_reconstruction_free(IntPtr reconstruction);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_reconstruction_statistics(ReconstructionHandle reconstruction, uint map,
            out NativeTextureStatistics statistics);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeExportOptions mt_export_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_write_outputs(ReconstructionHandle reconstruction, byte[] folder,
            ref NativeExportOptions options);

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern NativeMeshOptions mt_mesh_options_default();

        [DllImport(Library, CallingConvention = CallingConvention.Cdecl)]
        internal static extern Status mt_mesh_build(ReconstructionHandle reconstruction, ref NativeMeshOptions options,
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
    }
}
