using System;
using Grasshopper.Kernel;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Scan → histogram-moment texture statistics of the height (mm) and albedo.</summary>
    public class TextureStatsComponent : ScanComponent
    {
        public TextureStatsComponent()
            : base("Texture Stats", "Stats",
                "Texture descriptors of the height (mm) and of the grey albedo: standard deviation, skewness, uniformity, entropy.")
        {
        }

        public override Guid ComponentGuid => new Guid("9D3F6A80-5B2E-4E19-8C4A-06B7E1F2A945");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("TextureStats");

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddNumberParameter("Height std dev mm", "Sq", "Standard deviation of the height, mm (RMS roughness)", GH_ParamAccess.item);
            pManager.AddNumberParameter("Height skewness", "Ssk", "Third standardised moment of the height", GH_ParamAccess.item);
            pManager.AddNumberParameter("Height entropy bits", "He", "Entropy of the height histogram, bits", GH_ParamAccess.item);
            pManager.AddNumberParameter("Albedo uniformity", "Au", "Uniformity of the grey albedo histogram", GH_ParamAccess.item);
            pManager.AddNumberParameter("Albedo entropy bits", "Ae", "Entropy of the grey albedo histogram, bits", GH_ParamAccess.item);
        }

        protected override void Solve(IGH_DataAccess DA, Scan scan)
        {
            TextureStatistics height = scan.Reconstruction.Statistics(TextureMap.HeightMm);
            TextureStatistics albedo = scan.Reconstruction.Statistics(TextureMap.AlbedoGrey);
            DA.SetData(0, height.StdDev);
            DA.SetData(1, height.Skewness);
            DA.SetData(2, height.EntropyBits);
            DA.SetData(3, albedo.Uniformity);
            DA.SetData(4, albedo.EntropyBits);
        }
    }
}
