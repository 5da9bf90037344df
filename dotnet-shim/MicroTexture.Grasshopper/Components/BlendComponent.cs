using System;
using System.Collections.Generic;
using System.Linq;
using Grasshopper.Kernel;
using MicroTexture.Native;
using Rhino.Geometry;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Two scans or textures → their blend (microtexture remix blend).</summary>
    public class BlendComponent : RemixComponent
    {
        public BlendComponent()
            : base("Blend", "Blend",
                "Blends two textures of one pixel size: B's weight t everywhere, or pulled towards B around attractor points, or from a grey mask image; spectral (stochastic pairs) or histogram-preserving (structured), as microtexture remix blend.")
        {
        }

        public override Guid ComponentGuid => new Guid("E2D47B96-1A53-4C8E-B7F0-6D3A9C2E5B18");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("Blend");

        protected override void RegisterRemixInputs(GH_InputParamManager pManager)
        {
            pManager.AddGenericParameter("A", "A", Tab.TextureInputDescription + " (weight 0)", GH_ParamAccess.item);
            pManager.AddGenericParameter("B", "B", Tab.TextureInputDescription + " (weight 1)", GH_ParamAccess.item);
            pManager.AddNumberParameter("t", "t", "Weight of B everywhere, 0..1 (used without attractors or mask)", GH_ParamAccess.item, 0.5);
            pManager.AddPointParameter("Attractors", "At", "Points pulling towards B, projected onto Plane (its origin is the texture's centre)", GH_ParamAccess.list);
            pManager[3].Optional = true;
            pManager.AddNumberParameter("Radius mm", "R", "Each attractor's reach, mm", GH_ParamAccess.item, 2.0);
            pManager.AddTextParameter("Mask", "Mk", "A grey image of B's weight per pixel (black A, white B), the size of the common window at full resolution", GH_ParamAccess.item);
            pManager[5].Optional = true;
            pManager.AddTextParameter("Method", "M", "auto (histogram if either is structured), spectral or histogram", GH_ParamAccess.item, Tab.Hyphenated(BlendMethod.Auto));
            pManager.AddIntegerParameter("Seed", "S", "Seed of the shared random phase (spectral blends)", GH_ParamAccess.item, 1);
        }

        protected override void RegisterExtraOutputs(GH_OutputParamManager pManager)
        {
            pManager.AddTextParameter("Method used", "Mu", "spectral or histogram", GH_ParamAccess.item);
        }

        private sealed class Options
        {
            internal BlendOptions Blend;
            internal List<Point3d> Points;
            internal double RadiusMm;
        }

        protected override bool ReadRemix(IGH_DataAccess DA, RemixRequest request)
        {
            TextureSource a = ReadSource(DA, 0, "A"), b = ReadSource(DA, 1, "B");
            if (a == null || b == null)
            {
                return false;
            }
            double t = 0.5, radiusMm = 2.0;
            var points = new List<Point3d>();
            string mask = null, method = null;
            DA.GetData(2, ref t);
            DA.GetDataList(3, points);
            DA.GetData(4, ref radiusMm);
            DA.GetData(5, ref mask);
            DA.GetData(6, ref method);
            ulong seed = ReadSeed(DA, 7);
            var options = new BlendOptions
            {
                T = t,
                MaskPath = mask,
                Method = Tab.Option<BlendMethod>(method, "Method"),
                Seed = seed,
            };
            request.Sources.Add(a);
            request.Sources.Add(b);
            request.Options = new Options { Blend = options, Points = points, RadiusMm = radiusMm };
            request.OptionsKey = string.Join(" ", Number(t), string.Join(";", points.Select(p => Number(p.X) + "," + Number(p.Y) + "," + Number(p.Z))),
                Number(radiusMm), mask, options.Method, seed);
            return true;
        }

        protected override Texture Remix(IReadOnlyList<Texture> sources, RemixRequest request,
            out string description, out object[] extras)
        {
            var options = (Options)request.Options;
            BlendOptions blend = options.Blend;
            // Model units on the plane → mm on the sample plane (origin at the centre, y up).
            blend.Attractors = options.Points.Select(p =>
            {
                request.Plane.ClosestParameter(p, out double s, out double t);
                return new Attractor(s / request.ModelUnitsPerMm, t / request.ModelUnitsPerMm, options.RadiusMm);
            }).ToList();
            Texture blended = Texture.Blend(sources[0], sources[1], blend, out BlendMethod used);
            string weight = blend.MaskPath != null ? "mask" : blend.Attractors.Count > 0 ? blend.Attractors.Count + " attractors" : "t " + Number(blend.T);
            description = Tab.Hyphenated(used) + " blend, " + weight;
            extras = new object[] { Tab.Hyphenated(used) };
            return blended;
        }
    }
}
