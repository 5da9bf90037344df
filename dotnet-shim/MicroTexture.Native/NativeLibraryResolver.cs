#if NET7_0_OR_GREATER
// .NET 7+: find the native library in runtimes/<rid>/native/ beside this assembly (the NuGet
// and Yak layout) before the default probing. .NET Framework and Mono probe the assembly's
// folder, where the packaging script puts the library for them.
using System;
using System.IO;
using System.Reflection;
using System.Runtime.CompilerServices;
using System.Runtime.InteropServices;

namespace MicroTexture.Native
{
    internal static class NativeLibraryResolver
    {
        [ModuleInitializer]
        internal static void Register()
        {
            NativeLibrary.SetDllImportResolver(typeof(NativeLibraryResolver).Assembly, Resolve);
        }

        private static IntPtr Resolve(string name, Assembly assembly, DllImportSearchPath? searchPath)
        {
            if (name != UnsafeNativeMethods.Library)
            {
                return IntPtr.Zero;
            }
            string file = OperatingSystem.IsWindows() ? "microtexture.dll"
                : OperatingSystem.IsMacOS() ? "libmicrotexture.dylib"
                : "libmicrotexture.so";
            string folder = Path.GetDirectoryName(assembly.Location) ?? "";
            string candidate = Path.Combine(folder, "runtimes", RuntimeInformation.RuntimeIdentifier, "native", file);
            return NativeLibrary.TryLoad(candidate, out IntPtr library) ? library : IntPtr.Zero;
        }
    }
}
#endif
