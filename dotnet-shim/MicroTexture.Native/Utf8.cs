// Strings cross the C ABI as NUL-terminated UTF-8 both ways. Marshal.PtrToStringAnsi would
// decode with the system code page on Windows (mangling non-ASCII paths and names), and
// Marshal.PtrToStringUTF8 does not exist on .NET Framework.
using System;
using System.Runtime.InteropServices;
using System.Text;

namespace MicroTexture.Native
{
    internal static class Utf8
    {
        /// <summary>text as NUL-terminated UTF-8; null is an error naming the argument.</summary>
        internal static byte[] NulTerminated(string text, string name)
        {
            if (text == null)
            {
                throw new ArgumentNullException(name);
            }
            return NulTerminatedOrNull(text);
        }

        /// <summary>text as NUL-terminated UTF-8, or null (NULL for the library) for null.</summary>
        internal static byte[] NulTerminatedOrNull(string text) => text == null ? null : Encoding.UTF8.GetBytes(text + "\0");

        /// <summary>The NUL-terminated UTF-8 string at native (null for NULL).</summary>
        internal static string FromNative(IntPtr native)
        {
            if (native == IntPtr.Zero)
            {
                return null;
            }
            int length = 0;
            while (Marshal.ReadByte(native, length) != 0)
            {
                ++length;
            }
            var bytes = new byte[length];
            Marshal.Copy(native, bytes, 0, length);
            return Encoding.UTF8.GetString(bytes);
        }
    }
}
