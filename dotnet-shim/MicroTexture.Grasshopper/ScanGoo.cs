using System;
using GH_IO.Serialization;
using Grasshopper.Kernel.Types;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper
{
    /// <summary>A use of a scan's or a texture's native texture: dispose it when the native calls
    /// are done.</summary>
    internal sealed class TextureLease : IDisposable
    {
        private readonly IDisposable lease;

        internal TextureLease(Texture texture, IDisposable lease)
        {
            Texture = texture;
            this.lease = lease;
        }

        internal Texture Texture { get; }

        public void Dispose() => lease.Dispose();
    }

    /// <summary>A scan on the wires: the request that makes it and its reconstruction, whose outputs
    /// are in a folder cached by the request's key. The component that made it releases the
    /// reconstruction's memory when it shows it no more; a goo still holding the scan (a Data Dam,
    /// internalised data) reconstructs it again on its next use, from the cache, writing nothing.</summary>
    public sealed class Scan
    {
        private readonly Revivable<CachedReconstruction> result;
        private readonly object gate = new object();
        private string outputFolder;
        private bool? reusedOutputs;

        /// <param name="made">Its reconstruction, when the caller has just made it (null: made on
        /// first use, as a scan read from a file).</param>
        public Scan(ReconstructRequest request, CachedReconstruction made)
        {
            Request = request;
            if (made != null)
            {
                Made(made);
            }
            result = new Revivable<CachedReconstruction>(Open, made);
        }

        public ReconstructRequest Request { get; }
        /// <summary>Tells one made scan from another, also with equal requests.</summary>
        public Guid Id { get; } = Guid.NewGuid();

        private CachedReconstruction Open()
        {
            CachedReconstruction made = Request.Run();
            Made(made);
            return made;
        }

        private void Made(CachedReconstruction made)
        {
            lock (gate)
            {
                outputFolder = made.OutputFolder;
                reusedOutputs = reusedOutputs ?? made.ReusedOutputs;
            }
        }

        /// <summary>The folder of its outputs (normals.png, albedo.png, height.png, …); a scan not yet
        /// made is reconstructed first, on the calling thread (a worker's).</summary>
        public string OutputFolder
        {
            get
            {
                lock (gate)
                {
                    if (outputFolder != null)
                    {
                        return outputFolder;
                    }
                }
                using (Acquire())
                {
                    return outputFolder;
                }
            }
        }

        /// <summary>Whether its first making found the outputs already written (nothing written).</summary>
        public bool ReusedOutputs => reusedOutputs ?? false;

        /// <summary>The path of one output file of OutputFolder.</summary>
        public string MapPath(string file) => System.IO.Path.Combine(OutputFolder, file);

        internal TextureLease Acquire()
        {
            Revivable<CachedReconstruction>.Lease lease = result.Acquire();
            return new TextureLease(lease.Value.Reconstruction.Texture, lease);
        }

        /// <summary>Its maker shows it no more (see the class summary).</summary>
        internal void Release() => result.Release();

        /// <summary>Whether its reconstruction's native memory is held now.</summary>
        internal bool IsHeld => result.IsHeld;
    }

    /// <summary>A Scan travelling along Grasshopper wires; internalised or saved, it keeps its
    /// request — capture folder, profile, output folder and options, the options by the names the
    /// command line uses — not the maps: opened again, it reconstructs on first use, from the cache.</summary>
    public sealed class ScanGoo : GH_Goo<Scan>
    {
        public ScanGoo() { }

        public ScanGoo(Scan scan) : base(scan) { }

        public override bool IsValid => Value != null;
        public override string TypeName => "MicroTexture scan";
        public override string TypeDescription => "A photometric-stereo reconstruction with its maps on disk";

        // The scan is immutable, so a duplicate may share it.
        public override IGH_Goo Duplicate() => new ScanGoo(Value);

        public override string ToString() => Value == null ? "empty scan" : "scan of " + Value.Request.CaptureFolder;

        public override bool Write(GH_IWriter writer)
        {
            if (Value == null)
            {
                return true;
            }
            ReconstructRequest request = Value.Request;
            writer.SetString("capture", request.CaptureFolder);
            if (request.Profile != null)
            {
                writer.SetString("profile", request.Profile);
            }
            if (request.OutputFolder != null)
            {
                writer.SetString("output", request.OutputFolder);
            }
            writer.SetString("solver", request.Options.Solver ?? Tab.DefaultSolver);
            writer.SetString("integration", Tab.Hyphenated(request.Options.Integration));
            writer.SetString("encoding", Tab.Hyphenated(request.Options.Encoding));
            writer.SetBoolean("remove_plane", request.Options.RemovePlane);
            writer.SetString("form", Tab.Hyphenated(request.Options.Form));
            writer.SetInt32("form_degree", request.Options.FormDegree);
            writer.SetDouble("l_filter_mm", request.Options.LFilterMm);
            writer.SetBoolean("reflectance", request.Options.Reflectance);
            writer.SetString("normal_convention", Tab.Hyphenated(request.NormalConvention));
            writer.SetInt32("mesh_step", request.Mesh.Step);
            writer.SetDouble("relief_exaggeration", request.Mesh.ReliefExaggeration);
            writer.SetDouble("base_thickness_mm", request.Mesh.BaseThicknessMm);
            writer.SetString("meshes", request.Meshes.ToString());
            writer.SetBoolean("replace", request.Replace);
            return true;
        }

        public override bool Read(GH_IReader reader)
        {
            if (!reader.ItemExists("capture"))
            {
                Value = null;
                return true;
            }
            Func<string, string, string> text = (item, fallback) => reader.ItemExists(item) ? reader.GetString(item) : fallback;
            var request = new ReconstructRequest
            {
                CaptureFolder = reader.GetString("capture"),
                Profile = text("profile", null),
                OutputFolder = text("output", null),
                Options = new ReconstructOptions
                {
                    Solver = Tab.Solver(reader.GetString("solver"), "solver"),
                    Integration = Tab.Option<Integration>(reader.GetString("integration"), "integration"),
                    Encoding = Tab.Option<CaptureEncoding>(reader.GetString("encoding"), "encoding"),
                    RemovePlane = reader.GetBoolean("remove_plane"),
                    Form = Tab.Option<SurfaceForm>(text("form", "none"), "form"),
                    FormDegree = reader.ItemExists("form_degree") ? reader.GetInt32("form_degree") : 1,
                    LFilterMm = reader.ItemExists("l_filter_mm") ? reader.GetDouble("l_filter_mm") : 0.0,
                    Reflectance = reader.ItemExists("reflectance") && reader.GetBoolean("reflectance"),
                },
                NormalConvention = Tab.Option<NormalConvention>(reader.GetString("normal_convention"), "normal_convention"),
                Mesh = new MeshOptions
                {
                    Step = reader.GetInt32("mesh_step"),
                    ReliefExaggeration = reader.GetDouble("relief_exaggeration"),
                    BaseThicknessMm = reader.GetDouble("base_thickness_mm"),
                },
                Meshes = MeshFormats.Parse(text("meshes", "none")),
                Replace = reader.GetBoolean("replace"),
            };
            Value = new Scan(request, null);
            return true;
        }
    }
}
