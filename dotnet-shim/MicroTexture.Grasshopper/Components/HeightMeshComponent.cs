using System;
using Grasshopper.Kernel;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Scan → Rhino mesh in model units, with UVs and albedo vertex colours.</summary>
    public class HeightMeshComponent : ScanComponent
    {
        public HeightMeshComponent()
            : base("Height Mesh", "HMesh",
                "The scan's height field as a mesh in model units (converted from mm), with UVs for its maps and vertex colours from the albedo.")
        {
        }

        public override Guid ComponentGuid => new Guid("C7A2D93E-1F4B-4B8E-A6D1-2E5F8C0B3D21");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("HeightMesh");

        protected override void RegisterOptions(GH_InputParamManager pManager)
        {
            pManager.AddIntegerParameter("Step", "St", "Use every Step-th pixel row and column", GH_ParamAccess.item, 4);
            pManager.AddNumberParameter("Relief", "Rx", "Relief exaggeration (1 = true scale)", GH_ParamAccess.item, 1.0);
            pManager.AddNumberParameter("Base mm", "B", "Solid base below the lowest point, mm (0 = open sheet)", GH_ParamAccess.item, 0.0);
        }

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddMeshParameter("Mesh", "M", "Height mesh in model units", GH_ParamAccess.item);
        }

        protected override void Solve(IGH_DataAccess DA, Scan scan)
        {
            int step = 4;
            double relief = 1.0, baseMm = 0.0;
            DA.GetData(1, ref step);
            DA.GetData(2, ref relief);
            DA.GetData(3, ref baseMm);
            var options = new MeshOptions { Step = step, ReliefExaggeration = relief, BaseThicknessMm = baseMm };
            MeshData mesh = scan.Reconstruction.BuildMesh(options);
            DA.SetData(0, MeshConversion.ToRhino(mesh, Tab.ModelUnitsPerMm()));
            Message = mesh.VertexCount + " vertices";
        }
    }
}
