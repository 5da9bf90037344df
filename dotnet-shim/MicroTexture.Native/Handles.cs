// One SafeHandle per opaque handle of the C API: the runtime releases each exactly once, also
// when the managed object is finalised, and never while a P/Invoke call is using it.
using System;
using System.Runtime.InteropServices;

namespace MicroTexture.Native
{
    /// <summary>A handle returned by the C API; NULL (never written on failure) is invalid.</summary>
    internal abstract class NativeHandle : SafeHandle
    {
        protected NativeHandle() : base(IntPtr.Zero, true) { }

        public override bool IsInvalid => handle == IntPtr.Zero;
    }

    internal sealed class CaptureHandle : NativeHandle
    {
        protected override bool ReleaseHandle()
        {
            UnsafeNativeMethods.mt_capture_free(handle);
            return true;
        }
    }

    internal sealed class ReconstructionHandle : NativeHandle
    {
        protected override bool ReleaseHandle()
        {
            UnsafeNativeMethods.mt_reconstruction_free(handle);
            return true;
        }
    }

    internal sealed class MeshHandle : NativeHandle
    {
        protected override bool ReleaseHandle()
        {
            UnsafeNativeMethods.mt_mesh_free(handle);
            return true;
        }
    }
}
