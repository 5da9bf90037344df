using System;
using System.Collections.Generic;
using Grasshopper.Kernel;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Scan or texture → the texture steered to target roughness (microtexture remix
    /// match), with the achieved values.</summary>
    public class MatchComponent : RemixComponent
    {
        public MatchComponent()
            : base("Match", "Match",
                "Steers a texture to target roughness: the features scaled, stretched along the lay and rotated, then the heights remapped to a target Sq (µm), Ssk, Sku and PSD slope; outputs the achieved values, as microtexture remix match.")
        {
        }

        public override Guid ComponentGuid => new Guid("7F1A3C58-9E26-4D0B-A4C7-3B8E5D1F6A94");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("Match");

        protected override void RegisterRemixInputs(GH_InputParamManager pManager)
        {
            pManager.AddGenericParameter("Texture", "T", Tab.TextureInputDescription, GH_ParamAccess.item);
            pManager.AddNumberParameter("Sq µm", "Sq", "Target RMS height, µm (omit to keep)", GH_ParamAccess.item);
            pManager[1].Optional = true;
            pManager.AddNumberParameter("Ssk", "Ssk", "Target skewness (omit to keep)", GH_ParamAccess.item);
            pManager[2].Optional = true;
            pManager.AddNumberParameter("Sku", "Sku", "Target kurtosis, 3 for a Gaussian (omit to keep)", GH_ParamAccess.item);
            pManager[3].Optional = true;
            pManager.AddNumberParameter("PSD slope", "β", "Target slope of the log–log radial PSD, negative (omit to keep)", GH_ParamAccess.item);
            pManager[4].Optional = true;
            pManager.AddNumberParameter("Scale", "Sc", "Lateral scale of the features (2: twice as large)", GH_ParamAccess.item, 1.0);
            pManager.AddNumberParameter("Stretch", "St", "Stretch along the lay direction", GH_ParamAccess.item, 1.0);
            pManager.AddNumberParameter("Rotate deg", "Rot", "Rotation of the features, degrees counter-clockwise", GH_ParamAccess.item, 0.0);
        }

        protected override void RegisterExtraOutputs(GH_OutputParamManager pManager)
        {
            pManager.AddNumberParameter("Sq µm achieved", "Sq'", "The result's Sq, µm (plane removed, as Texture Stats)", GH_ParamAccess.item);
            pManager.AddNumberParameter("Ssk achieved", "Ssk'", "The result's Ssk", GH_ParamAccess.item);
            pManager.AddNumberParameter("Sku achieved", "Sku'", "The result's Sku", GH_ParamAccess.item);
            pManager.AddNumberParameter("PSD slope achieved", "β'", "The result's PSD slope (NaN where undefined)", GH_ParamAccess.item);
        }

        private static double? Optional(IGH_DataAccess DA, int index)
        {
            double value = 0.0;
            return DA.GetData(index, ref value) ? value : (double?)null;
        }

        protected override bool ReadRemix(IGH_DataAccess DA, RemixRequest request)
        {
            TextureSource source = ReadSource(DA, 0, "Texture");
            if (source == null)
            {
                return false;
            }
            double scale = 1.0, stretch = 1.0, rotateDeg = 0.0;
            DA.GetData(5, ref scale);
            DA.GetData(6, ref stretch);
            DA.GetData(7, ref rotateDeg);
            var targets = new MatchTargets
            {
                SqUm = Optional(DA, 1),
                Ssk = Optional(DA, 2),
                Sku = Optional(DA, 3),
                PsdSlope = Optional(DA, 4),
                Scale = scale,
                Stretch = stretch,
                RotateDeg = rotateDeg,
            };
            Func<double?, string> text = v => v.HasValue ? Number(v.Value) : "-";
            request.Sources.Add(source);
            request.Options = targets;
            request.OptionsKey = string.Join(" ", text(targets.SqUm), text(targets.Ssk), text(targets.Sku),
                text(targets.PsdSlope), Number(scale), Number(stretch), Number(rotateDeg));
            return true;
        }

        protected override Texture Remix(IReadOnlyList<Texture> sources, RemixRequest request,
            out string description, out object[] extras)
        {
            Texture matched = sources[0].Match((MatchTargets)request.Options);
            AnalysisParameters achieved = matched.Analyze();
            description = "match Sq " + Number(achieved["Sq_um"]) + " µm";
            extras = new object[] { achieved["Sq_um"], achieved["Ssk"], achieved["Sku"], achieved["psd_slope"] };
            return matched;
        }
    }
}
