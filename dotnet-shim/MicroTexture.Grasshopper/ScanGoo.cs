using System;
using GH_IO.Serialization;
using Grasshopper.Kernel.Types;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper
{
    /// <summary>A scan on the wires: the request that makes it and, once made, its reconstruction
    /// with the folder of its outputs.</summary>
    public sealed class Scan : IDisposable
    {
        private readonly object gate = new object();
        private CachedReconstruction result;

        public Scan(ReconstructRequest request, CachedReconstruction result)
        {
            Request = request;
            this.result = result;
        }

        public ReconstructRequest Request { get; }
        /// <summary>Tells one made scan from another, also with equal requests.</summary>
        public Guid Id { get; } = Guid.NewGuid();

        /// <summary>The reconstruction. A scan read from a file reconstructs on first use (on the
        /// thread that uses it); its outputs are cached, so that writes nothing.</summary>
        public CachedReconstruction Result
        {
            get
            {
                lock (gate)
                {
                    return result ?? (result = Request.Run());
                }
            }
        }

        public Reconstruction Reconstruction => Result.Reconstruction;

        public void Dispose()
        {
            lock (gate)
            {
                result?.Dispose();
            }
        }
    }

    /// <summary>A Scan travelling along Grasshopper wires; internalised or saved, it keeps its
    /// request (the capture folder, profile and options), not the maps.</summary>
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
            writer.SetInt32("solver", (int)request.Options.Solver);
            writer.SetInt32("integration", (int)request.Options.Integration);
            writer.SetInt32("encoding", (int)request.Options.Encoding);
            writer.SetBoolean("remove_plane", request.Options.RemovePlane);
            writer.SetInt32("form", (int)request.Options.Form);
            writer.SetInt32("form_degree", request.Options.FormDegree);
            writer.SetDouble("l_filter_mm", request.Options.LFilterMm);
            writer.SetInt32("normal_convention", (int)request.NormalConvention);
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
            var request = new ReconstructRequest
            {
                CaptureFolder = reader.GetString("capture"),
                Profile = reader.ItemExists("profile") ? reader.GetString("profile") : null,
                OutputFolder = reader.ItemExists("output") ? reader.GetString("output") : null,
                Options = new ReconstructOptions
                {
                    Solver = (Solver)reader.GetInt32("solver"),
                    Integration = (Integration)reader.GetInt32("integration"),
                    Encoding = (CaptureEncoding)reader.GetInt32("encoding"),
                    RemovePlane = reader.GetBoolean("remove_plane"),
                    // Saved before the form was an option: none, the default.
                    Form = reader.ItemExists("form") ? (SurfaceForm)reader.GetInt32("form") : SurfaceForm.None,
                    FormDegree = reader.ItemExists("form_degree") ? reader.GetInt32("form_degree") : 1,
                    LFilterMm = reader.ItemExists("l_filter_mm") ? reader.GetDouble("l_filter_mm") : 0.0,
                },
                NormalConvention = (NormalConvention)reader.GetInt32("normal_convention"),
                Mesh = new MeshOptions
                {
                    Step = reader.GetInt32("mesh_step"),
                    ReliefExaggeration = reader.GetDouble("relief_exaggeration"),
                    BaseThicknessMm = reader.GetDouble("base_thickness_mm"),
                },
                // Saved before mesh files were optional: none, as Reconstruct now defaults to.
                Meshes = reader.ItemExists("meshes") ? MeshFormats.Parse(reader.GetString("meshes")) : MeshFormats.None,
                Replace = reader.GetBoolean("replace"),
            };
            Value = new Scan(request, null);
            return true;
        }
    }
}
