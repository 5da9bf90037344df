using System;
using Grasshopper.Kernel;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Scan → Rhino mesh in model units, with UVs and albedo vertex colours.</summary>
    public class HeightMeshComponent : GH_Component
    {
        public HeightMeshComponent()
            : base("Height Mesh", "HMesh",
                "The scan's height field as a mesh in model units (converted from mm), with UVs for its maps and vertex colours from the albedo.",
                Tab.Name, Tab.Scan)
        {
        }

        public override Guid ComponentGuid => new Guid("C7A2D93E-1F4B-4B8E-A6D1-2E5F8C0B3D21");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("HeightMesh");

        protected override void RegisterInputParams(GH_InputParamManager pManager)
        {
            pManager.AddGenericParameter("Scan", "S", "A scan from Reconstruct", GH_ParamAccess.item);
            pManager.AddIntegerParameter("Step", "St", "Use every Step-th pixel row and column", GH_ParamAccess.item, 4);
            pManager.AddNumberParameter("Relief", "Rx", "Relief exaggeration (1 = true scale)", GH_ParamAccess.item, 1.0);
            pManager.AddNumberParameter("Base mm", "B", "Solid base below the lowest point, mm (0 = open sheet)", GH_ParamAccess.item, 0.0);
        }

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddMeshParameter("Mesh", "M", "Height mesh in model units", GH_ParamAccess.item);
        }

        protected override void SolveInstance(IGH_DataAccess DA)
        {
            ScanGoo scan = null;
            int step = 4;
            double relief = 1.0, baseMm = 0.0;
            if (!DA.GetData(0, ref scan) || !scan.IsValid)
            {
                return;
            }
            DA.GetData(1, ref step);
            DA.GetData(2, ref relief);
            DA.GetData(3, ref baseMm);
            try
            {
                var options = new MeshOptions { Step = step, ReliefExaggeration = relief, BaseThicknessMm = baseMm };
                MeshData mesh = scan.Value.Reconstruction.BuildMesh(options);
                DA.SetData(0, MeshConversion.ToRhino(mesh, Tab.ModelUnitsPerMm()));
                Message = mesh.VertexCount + " vertices";
            }
            catch (Exception error)
            {
                Tab.Report(this, error);
            }
        }
    }
}
