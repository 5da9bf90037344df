// A reconstruction whose written outputs are cached: one folder per distinct capture, options
// and library version, identified by a hash of them, so a second identical solve (a reopened
// Grasshopper definition, a recompute upstream that changed nothing) reconstructs in memory but
// writes nothing. The default folders live in a per-user cache, never inside the capture.
using System;
using System.Globalization;
using System.IO;
using System.Linq;
using System.Security.Cryptography;
using System.Text;
using System.Threading;

namespace MicroTexture.Native
{
    /// <summary>What to reconstruct, how, and where its outputs go.</summary>
    public sealed class ReconstructRequest
    {
        /// <summary>The file beside the outputs holding the key of the inputs they were made from.</summary>
        public const string KeyFile = "microtexture-inputs.sha256";

        /// <summary>Where outputs go when no OutputFolder is given: the user's local application
        /// data (Windows %LOCALAPPDATA%, macOS ~/Library/Application Support, Linux
        /// ~/.local/share), microtexture/outputs.</summary>
        public static string DefaultCacheRoot { get; } = Path.Combine(
            Environment.GetFolderPath(Environment.SpecialFolder.LocalApplicationData), "microtexture", "outputs");

        /// <summary>A capture folder: capture.json and its images, or only images with a Profile.</summary>
        public string CaptureFolder { get; set; }
        /// <summary>A device profile (profile.json) describing the folder's images; null reads capture.json.</summary>
        public string Profile { get; set; }
        public ReconstructOptions Options { get; set; } = new ReconstructOptions();
        public NormalConvention NormalConvention { get; set; } = NormalConvention.OpenGl;
        /// <summary>How the meshes written with the maps are built.</summary>
        public MeshOptions Mesh { get; set; } = new MeshOptions();
        /// <summary>The mesh files written with the maps: none unless asked for (Rhino meshes are
        /// built in memory from the reconstruction; these are files for other programs).</summary>
        public MeshFormats Meshes { get; set; } = MeshFormats.None;
        /// <summary>null: a folder of CacheRoot named by the key.</summary>
        public string OutputFolder { get; set; }
        /// <summary>Replace outputs in OutputFolder that other inputs made (the cache's own
        /// folders are replaced when incomplete).</summary>
        public bool Replace { get; set; }
        public string CacheRoot { get; set; } = DefaultCacheRoot;

        /// <summary>SHA-256 (hex) of the library version, every option, and the name, size and
        /// modification time of the profile and of each file directly in the capture folder
        /// (the images and capture.json; subfolders such as outputs are not inputs). Stamps, not
        /// contents, so that it is cheap enough to compute on every solve: a touched file counts
        /// as changed.</summary>
        public string Key()
        {
            var text = new StringBuilder();
            text.Append("microtexture ").Append(Capture.LibraryVersion).Append('\n');
            text.Append(Options.Solver ?? Solvers.Default).Append(' ').Append(Options.Integration).Append(' ').Append(Options.Encoding)
                .Append(" remove-plane=").Append(Options.RemovePlane)
                .Append(" form=").Append(Options.Form).Append(':').Append(Options.FormDegree)
                .Append(" l-filter-mm=").Append(Options.LFilterMm.ToString("R", CultureInfo.InvariantCulture))
                .Append(" reflectance=").Append(Options.Reflectance)
                .Append('\n');
            text.Append(NormalConvention).Append(" mesh step=").Append(Mesh.Step)
                .Append(" relief=").Append(Mesh.ReliefExaggeration.ToString("R", CultureInfo.InvariantCulture))
                .Append(" base-mm=").Append(Mesh.BaseThicknessMm.ToString("R", CultureInfo.InvariantCulture))
                .Append(" meshes=").Append(Meshes).Append('\n');
            if (Profile != null)
            {
                AppendStamp(text, "profile", new FileInfo(Profile));
            }
            if (Directory.Exists(CaptureFolder))
            {
                foreach (FileInfo file in new DirectoryInfo(CaptureFolder).GetFiles()
                             .OrderBy(f => f.Name, StringComparer.Ordinal))
                {
                    AppendStamp(text, file.Name, file);
                }
            }
            using (var sha = SHA256.Create())
            {
                byte[] hash = sha.ComputeHash(Encoding.UTF8.GetBytes(text.ToString()));
                return string.Concat(hash.Select(b => b.ToString("x2", CultureInfo.InvariantCulture)));
            }
        }

        private static void AppendStamp(StringBuilder text, string name, FileInfo file)
        {
            text.Append(name).Append(' ');
            if (file.Exists)
            {
                text.Append(file.Length).Append(' ').Append(file.LastWriteTimeUtc.Ticks);
            }
            text.Append('\n');
        }

        /// <summary>Reconstructs the capture and writes its outputs unless the output folder holds
        /// those of the same key already. progress and cancel as in Capture.Reconstruct.</summary>
        public CachedReconstruction Run(Action<double, string> progress = null,
            CancellationToken cancel = default(CancellationToken))
        {
            if (CaptureFolder == null)
            {
                throw new ArgumentNullException(nameof(CaptureFolder));
            }
            using (var capture = Profile == null ? Capture.Open(CaptureFolder) : Capture.OpenWithProfile(CaptureFolder, Profile))
            {
                string key = Key();
                string folder = OutputFolder ?? Path.Combine(CacheRoot, key.Substring(0, 16));
                string keyFile = Path.Combine(folder, KeyFile);
                Reconstruction reconstruction = capture.Reconstruct(Options, progress, cancel);
                try
                {
                    bool reused = File.Exists(keyFile) && File.ReadAllText(keyFile) == key;
                    if (!reused)
                    {
                        reconstruction.WriteOutputs(folder, NormalConvention, Mesh, Replace || OutputFolder == null, Meshes);
                        File.WriteAllText(keyFile, key);
                    }
                    return new CachedReconstruction(reconstruction, folder, reused);
                }
                catch
                {
                    reconstruction.Dispose();
                    throw;
                }
            }
        }
    }

    /// <summary>A reconstruction and the folder holding its outputs.</summary>
    public sealed class CachedReconstruction : IDisposable
    {
        public Reconstruction Reconstruction { get; }
        public string OutputFolder { get; }
        /// <summary>True when the folder held the outputs of the same inputs and nothing was written.</summary>
        public bool ReusedOutputs { get; }

        internal CachedReconstruction(Reconstruction reconstruction, string outputFolder, bool reusedOutputs)
        {
            Reconstruction = reconstruction;
            OutputFolder = outputFolder;
            ReusedOutputs = reusedOutputs;
        }

        /// <summary>The path of one output file (normals.png, albedo.png, height.png, …).</summary>
        public string MapPath(string file) => Path.Combine(OutputFolder, file);

        public void Dispose() => Reconstruction.Dispose();
    }
}
