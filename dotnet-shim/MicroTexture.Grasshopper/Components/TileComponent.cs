using System;
using System.Collections.Generic;
using Grasshopper.Kernel;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Scan or texture → a seamless tile (microtexture remix tile).</summary>
    public class TileComponent : RemixComponent
    {
        public TileComponent()
            : base("Tile", "Tile",
                "A seamless tile of the texture (periodic + smooth decomposition), optionally cropped to whole repeats of a weave or knit, as microtexture remix tile.")
        {
        }

        public override Guid ComponentGuid => new Guid("5B0C7E21-3D94-4A6F-9E1B-8F2A6C4D7E30");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("Tile");

        protected override void RegisterRemixInputs(GH_InputParamManager pManager)
        {
            pManager.AddGenericParameter("Texture", "T", Tab.TextureInputDescription, GH_ParamAccess.item);
            pManager.AddBooleanParameter("Whole periods", "W", "Crop to a whole number of the texture's repeats first (woven, knitted), so the tile repeats the structure", GH_ParamAccess.item, false);
        }

        protected override void RegisterExtraOutputs(GH_OutputParamManager pManager)
        {
            pManager.AddNumberParameter("Period x mm", "Px", "The repeat found along x (image right), mm; 0 if none", GH_ParamAccess.item);
            pManager.AddNumberParameter("Period y mm", "Py", "The repeat found along y (image up), mm; 0 if none", GH_ParamAccess.item);
        }

        protected override bool ReadRemix(IGH_DataAccess DA, RemixRequest request)
        {
            TextureSource source = ReadSource(DA, 0, "Texture");
            if (source == null)
            {
                return false;
            }
            bool wholePeriods = false;
            DA.GetData(1, ref wholePeriods);
            request.Sources.Add(source);
            request.Options = wholePeriods;
            request.OptionsKey = wholePeriods.ToString();
            return true;
        }

        protected override Texture Remix(IReadOnlyList<Texture> sources, RemixRequest request,
            out string description, out object[] extras)
        {
            bool wholePeriods = (bool)request.Options;
            Texture tile = sources[0].Tile(wholePeriods, out double periodXMm, out double periodYMm);
            description = wholePeriods ? "tile of whole periods" : "tile";
            extras = new object[] { periodXMm, periodYMm };
            return tile;
        }
    }
}
