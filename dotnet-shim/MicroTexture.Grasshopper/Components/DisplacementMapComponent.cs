using System;
using Grasshopper.Kernel;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Scan → 16-bit height image and its black/white points in model units, for
    /// Rhino's displacement or a PBR material's height channel.</summary>
    public class DisplacementMapComponent : ScanComponent
    {
        public DisplacementMapComponent()
            : base("Displacement Map", "Disp",
                "The scan's 16-bit height image with the heights of its black and white points in model units.")
        {
        }

        public override Guid ComponentGuid => new Guid("4E8B1C57-9A3D-4D62-B0F7-71C2A5E9D834");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("DisplacementMap");

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddTextParameter("Image", "I", "height.png: 16-bit grey, lowest height black, highest white", GH_ParamAccess.item);
            pManager.AddNumberParameter("Black", "B", "Height of black (0) in model units", GH_ParamAccess.item);
            pManager.AddNumberParameter("White", "W", "Height of white (65535) in model units", GH_ParamAccess.item);
        }

        protected override void Solve(IGH_DataAccess DA, Scan scan)
        {
            double unitsPerMm = Tab.ModelUnitsPerMm();
            DA.SetData(0, scan.MapPath("height.png"));
            DA.SetData(1, scan.Reconstruction.HeightMinMm * unitsPerMm);
            DA.SetData(2, scan.Reconstruction.HeightMaxMm * unitsPerMm);
        }
    }
}
