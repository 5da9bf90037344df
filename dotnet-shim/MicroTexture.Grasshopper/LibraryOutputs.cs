// What the material library components (Library Add, Find Similar, Library Browse) share: the
// library file input, the key that changes when the file does, and a record's outputs — its
// thumbnail as a PNG file, its texture on the wires.
using System;
using System.Collections.Generic;
using System.IO;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper
{
    internal static class LibraryOutputs
    {
        internal const string PathDescription = "The library file (.mtlib, as microtexture library init makes it)";

        /// <summary>The folder of the thumbnails written for the components' outputs.</summary>
        private static string ThumbnailFolder => Path.Combine(ReconstructRequest.DefaultCacheRoot, "library-thumbnails");

        /// <summary>Changes when the library file is written (by this process or another):
        /// its path with the modification times and sizes of the file and of its write-ahead log
        /// when that holds anything. SQLite makes an empty log while a connection is open (another
        /// component's search): that is no change, and must not make a solution run twice.</summary>
        internal static string FileKey(string path)
        {
            Func<string, string> stamp = file =>
            {
                var info = new FileInfo(file);
                return info.Exists && info.Length > 0 ? info.LastWriteTimeUtc.Ticks + ":" + info.Length : "-";
            };
            return path + "#" + stamp(path) + "#" + stamp(path + "-wal");
        }

        /// <summary>The record's thumbnail as a PNG file named by its content hash (written once;
        /// the same scan has the same thumbnail).</summary>
        internal static string ThumbnailFile(LibraryRecord record)
        {
            string file = Path.Combine(ThumbnailFolder, record.ContentHash.Substring(0, 16) + ".png");
            if (!File.Exists(file))
            {
                Directory.CreateDirectory(ThumbnailFolder);
                // Complete or absent: written beside it, then moved into place.
                string partial = file + "." + Guid.NewGuid().ToString("N") + ".tmp";
                File.WriteAllBytes(partial, record.ThumbnailPng);
                try
                {
                    File.Move(partial, file);
                }
                catch (IOException)
                {
                    // Another component wrote it first: the same bytes.
                    File.Delete(partial);
                }
            }
            return file;
        }

        /// <summary>Frees the records' textures (null where a folder had gone).</summary>
        internal static void Release(IEnumerable<TextureGoo> textures)
        {
            foreach (TextureGoo texture in textures)
            {
                texture?.Value.Release();
            }
        }

        /// <summary>The record's texture for the other components (its maps are its folder's, read
        /// now: a folder that has gone is an error here, not downstream).</summary>
        internal static TextureGoo TextureOf(LibraryRecord record) =>
            new TextureGoo(RemixedTexture.FromFolder(record.Folder, "library: " + record, record.OpenTexture()));
    }
}
