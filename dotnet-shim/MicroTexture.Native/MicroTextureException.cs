using System;
using System.Text;

namespace MicroTexture.Native
{
    /// <summary>A failed call of the native library, with its status and message (which names
    /// the argument, file or field at fault).</summary>
    public sealed class MicroTextureException : Exception
    {
        public Status Status { get; }

        public MicroTextureException(Status status, string message) : base(message)
        {
            Status = status;
        }

        /// <summary>Throws for any status but Ok, with this thread's last-error message (read at
        /// once, on the thread that made the failing call).</summary>
        internal static void Check(Status status)
        {
            if (status == Status.Ok)
            {
                return;
            }
            var buffer = new byte[(int)UnsafeNativeMethods.mt_last_error_length()];
            string message = UnsafeNativeMethods.mt_last_error(buffer, (UIntPtr)buffer.Length) == Status.Ok
                ? Encoding.UTF8.GetString(buffer, 0, buffer.Length - 1)
                : "(no message)";
            throw new MicroTextureException(status, message);
        }
    }
}
