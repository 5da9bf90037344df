using System;
using System.IO;
using Grasshopper.Kernel.Types;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper
{
    /// <summary>A remixed texture on the wires (Tile, Grow, Blend, Match), or a material library
    /// record's (Find Similar, Library Browse): the native texture, what made it, and its maps — the
    /// record's folder, or written to the per-user cache on first use (Scan Material).</summary>
    public sealed class RemixedTexture : IDisposable
    {
        private readonly object gate = new object();
        private string mapsFolder;

        /// <summary>mapsFolder: a folder that holds this texture's maps already (a library record's);
        /// null writes them to the cache on first use.</summary>
        public RemixedTexture(Texture texture, string description, string mapsFolder = null)
        {
            Texture = texture;
            Description = description;
            this.mapsFolder = mapsFolder;
        }

        public Texture Texture { get; }
        /// <summary>What made it, e.g. "grow by-example 20×20 mm seed 1 (preview ×2)".</summary>
        public string Description { get; }
        /// <summary>Tells one result from another, also with equal inputs.</summary>
        public Guid Id { get; } = Guid.NewGuid();

        /// <summary>The folder of its maps (height.png, normals.png, albedo.png, report.json): a
        /// folder of ReconstructRequest.DefaultCacheRoot named by Id, written on first use on the
        /// calling thread.</summary>
        public string MapsFolder
        {
            get
            {
                lock (gate)
                {
                    if (mapsFolder == null)
                    {
                        string folder = Path.Combine(ReconstructRequest.DefaultCacheRoot, "remix-" + Id.ToString("N"));
                        Texture.Write(folder, replace: true, meshes: MeshFormats.None);
                        mapsFolder = folder;
                    }
                    return mapsFolder;
                }
            }
        }

        public void Dispose() => Texture.Dispose();
    }

    /// <summary>A RemixedTexture travelling along Grasshopper wires. It lives in the session: saved,
    /// a definition keeps the inputs that make it, not the texture.</summary>
    public sealed class TextureGoo : GH_Goo<RemixedTexture>
    {
        public TextureGoo() { }

        public TextureGoo(RemixedTexture texture) : base(texture) { }

        public override bool IsValid => Value != null;
        public override string TypeName => "MicroTexture texture";
        public override string TypeDescription => "A remixed texture: height (mm), normals and albedo";

        // The texture is immutable, so a duplicate may share it.
        public override IGH_Goo Duplicate() => new TextureGoo(Value);

        public override string ToString() => Value == null ? "empty texture" : Value.Description;
    }

    /// <summary>What a texture input gives a component: a scan from Reconstruct or a texture from a
    /// remix component, read on the UI thread, resolved (a scan reconstructs on first use) on the
    /// worker.</summary>
    public sealed class TextureSource
    {
        private readonly Func<Texture> texture;
        private readonly Func<string> mapsFolder;

        private TextureSource(Guid id, string name, Func<Texture> texture, Func<string> mapsFolder)
        {
            Id = id;
            Name = name;
            this.texture = texture;
            this.mapsFolder = mapsFolder;
        }

        public Guid Id { get; }
        public string Name { get; }
        public Texture Texture => texture();
        /// <summary>The folder holding its height.png, normals.png and albedo.png.</summary>
        public string MapsFolder => mapsFolder();

        /// <summary>The texture of a ScanGoo or TextureGoo; null for no data; anything else is an
        /// ArgumentException naming the input.</summary>
        public static TextureSource Of(IGH_Goo goo, string input)
        {
            if (goo == null || !goo.IsValid)
            {
                return null;
            }
            if (goo is ScanGoo scanGoo)
            {
                Scan scan = scanGoo.Value;
                return new TextureSource(scan.Id, Path.GetFileName(scan.Request.CaptureFolder),
                    () => scan.Reconstruction.Texture, () => scan.Result.OutputFolder);
            }
            if (goo is TextureGoo textureGoo)
            {
                RemixedTexture remixed = textureGoo.Value;
                return new TextureSource(remixed.Id, remixed.Description, () => remixed.Texture, () => remixed.MapsFolder);
            }
            throw new ArgumentException(input + ": expected a scan from Reconstruct or a texture from Tile, Grow, Blend or Match, not " + goo.TypeName);
        }
    }
}
