// One SafeHandle per opaque handle of the C API: the runtime releases each exactly once, also
// when the managed object is finalised, and never while a P/Invoke call is using it.
using System;
using System.Runtime.InteropServices;

namespace MicroTexture.Native
{
    /// <summary>A handle returned by the C API; NULL (never written on failure) is invalid.</summary>
    internal abstract class NativeHandle : SafeHandle
    {
        private long memoryBytes;

        protected NativeHandle() : base(IntPtr.Zero, true) { }

        public override bool IsInvalid => handle == IntPtr.Zero;

        /// <summary>Tells the garbage collector how much native memory this handle keeps alive
        /// (the library's memory_bytes), so that abandoned handles are collected as soon as
        /// their native size warrants, not only when managed memory runs short. Once, right
        /// after the handle is made; released with the handle.</summary>
        internal void AddMemoryPressure(UIntPtr bytes)
        {
            memoryBytes = (long)bytes;
            if (memoryBytes > 0)
            {
                GC.AddMemoryPressure(memoryBytes);
            }
        }

        protected abstract void Free(IntPtr native);

        protected sealed override bool ReleaseHandle()
        {
            Free(handle);
            if (memoryBytes > 0)
            {
                GC.RemoveMemoryPressure(memoryBytes);
            }
            return true;
        }
    }

    internal sealed class CaptureHandle : NativeHandle
    {
        protected override void Free(IntPtr native) => UnsafeNativeMethods.mt_capture_free(native);
    }

    internal sealed class ReconstructionHandle : NativeHandle
    {
        protected override void Free(IntPtr native) => UnsafeNativeMethods.mt_reconstruction_free(native);
    }

    /// <summary>A texture: owned (from mt_texture_open, a downsample or a remix; freed with
    /// mt_texture_free) or a reconstruction's (borrowed: the reconstruction's handle is kept alive
    /// by reference count until this one is released, and nothing is freed).</summary>
    internal sealed class TextureHandle : NativeHandle
    {
        private ReconstructionHandle owner;

        internal static TextureHandle Borrow(ReconstructionHandle owner)
        {
            var texture = new TextureHandle();
            bool added = false;
            owner.DangerousAddRef(ref added);
            texture.owner = owner;
            texture.SetHandle(UnsafeNativeMethods.mt_reconstruction_texture(owner));
            return texture;
        }

        protected override void Free(IntPtr native)
        {
            if (owner != null)
            {
                owner.DangerousRelease();
            }
            else
            {
                UnsafeNativeMethods.mt_texture_free(native);
            }
        }
    }

    internal sealed class MeshHandle : NativeHandle
    {
        protected override void Free(IntPtr native) => UnsafeNativeMethods.mt_mesh_free(native);
    }
}
