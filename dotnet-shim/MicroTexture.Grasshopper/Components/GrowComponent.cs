using System;
using System.Collections.Generic;
using Grasshopper.Kernel;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Scan or texture → a texture of any size in mm (microtexture remix grow).</summary>
    public class GrowComponent : RemixComponent
    {
        public GrowComponent()
            : base("Grow", "Grow",
                "Synthesises a texture of any size in mm from a scan: random-phase (stochastic: sandpaper, leather), quilting (structured: weaves, prints) or by-example (any), as microtexture remix grow.")
        {
        }

        public override Guid ComponentGuid => new Guid("A3E95F14-7C28-4B0D-8D61-2F4B9E7A1C52");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("Grow");

        protected override void RegisterRemixInputs(GH_InputParamManager pManager)
        {
            pManager.AddGenericParameter("Texture", "T", Tab.TextureInputDescription, GH_ParamAccess.item);
            pManager.AddNumberParameter("Width mm", "W", "Output width (along x), mm", GH_ParamAccess.item, 20.0);
            pManager.AddNumberParameter("Height mm", "H", "Output height (along y), mm", GH_ParamAccess.item, 20.0);
            pManager.AddTextParameter("Method", "M", "auto (by the source's structure: quilting for repeats and cells, random-phase for Gaussian-like finishes), random-phase (keeps the spectrum, makes heights Gaussian), quilting (copies blocks: keeps cells and repeats) or by-example (blends jittered cells)", GH_ParamAccess.item, Tab.Hyphenated(GrowMethod.Auto));
            pManager.AddIntegerParameter("Seed", "S", "The same seed gives the same texture", GH_ParamAccess.item, 1);
            pManager.AddNumberParameter("Patch mm", "P", "Quilting block or by-example cell side, mm (0: from the source's size)", GH_ParamAccess.item, 0.0);
        }

        protected override bool ReadRemix(IGH_DataAccess DA, RemixRequest request)
        {
            TextureSource source = ReadSource(DA, 0, "Texture");
            if (source == null)
            {
                return false;
            }
            double widthMm = 20.0, heightMm = 20.0, patchMm = 0.0;
            string method = null;
            DA.GetData(1, ref widthMm);
            DA.GetData(2, ref heightMm);
            DA.GetData(3, ref method);
            ulong seed = ReadSeed(DA, 4);
            DA.GetData(5, ref patchMm);
            var options = new GrowOptions
            {
                WidthMm = widthMm,
                HeightMm = heightMm,
                Method = Tab.Option<GrowMethod>(method, "Method"),
                Seed = seed,
                PatchMm = patchMm,
            };
            request.Sources.Add(source);
            request.Options = options;
            request.OptionsKey = string.Join(" ", Number(widthMm), Number(heightMm), options.Method, seed, Number(patchMm));
            return true;
        }

        protected override Texture Remix(IReadOnlyList<Texture> sources, RemixRequest request,
            out string description, out object[] extras)
        {
            var options = (GrowOptions)request.Options;
            description = "grow " + Tab.Hyphenated(options.Method) + " " + Number(options.WidthMm) + "×" + Number(options.HeightMm) + " mm seed " + options.Seed;
            extras = new object[0];
            return sources[0].Grow(options);
        }
    }
}
