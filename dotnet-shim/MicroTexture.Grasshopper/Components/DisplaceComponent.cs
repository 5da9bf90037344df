using System;
using System.Globalization;
using System.Threading;
using Grasshopper.Kernel;
using Grasshopper.Kernel.Types;
using MicroTexture.Native;
using Rhino.Geometry;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>A design's mesh (or a Brep, meshed by Grasshopper) + a scan or texture → the design
    /// with the texture's relief as geometry, in model units (microtexture displace).</summary>
    public class DisplaceComponent : BackgroundComponent<DisplaceComponent.Request, DisplaceComponent.Result>
    {
        public DisplaceComponent()
            : base("Displace", "Disp",
                "Puts a texture's relief on a design: the mesh (a Brep is meshed by Grasshopper) refined until its edges are one texture pixel or the face budget, each vertex moved along its normal by the seamlessly tiled height, seams closed; as microtexture displace.",
                Tab.Remix)
        {
        }

        public override Guid ComponentGuid => new Guid("C4F82A17-6B3E-4E95-9D20-8A1E7C3B5F64");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("Displace");

        protected override void RegisterInputParams(GH_InputParamManager pManager)
        {
            pManager.AddGenericParameter("Texture", "T", Tab.TextureInputDescription, GH_ParamAccess.item);
            pManager.AddMeshParameter("Design", "D", "The design's mesh in model units (a Brep connected here is meshed by Grasshopper)", GH_ParamAccess.item);
            pManager.AddTextParameter("Mapping", "M", "planar, box, cylindrical, spherical or uv (the mesh's texture coordinates, one unit = one tile)", GH_ParamAccess.item, Tab.Hyphenated(DisplaceMapping.Box));
            pManager.AddTextParameter("Axis", "Ax", "x, y or z: the planar projection's direction, the cylinder's axis, the sphere's pole", GH_ParamAccess.item, "z");
            pManager.AddNumberParameter("Tile mm", "Tw", "What one texture tile covers on the design along the texture's x, mm", GH_ParamAccess.item, 10.0);
            pManager.AddNumberParameter("Tile height mm", "Th", "The same along the texture's y, mm (0: the tile's own aspect ratio)", GH_ParamAccess.item, 0.0);
            pManager.AddNumberParameter("Relief", "Rx", "Relief exaggeration (1 = true scale)", GH_ParamAccess.item, 1.0);
            pManager.AddIntegerParameter("Max faces", "F", "Most triangles of the result", GH_ParamAccess.item, 1 << 20);
            pManager.AddBooleanParameter("Whole periods", "W", "Tile whole repeats of a weave or knit", GH_ParamAccess.item, false);
            pManager.AddBooleanParameter("Cancel", "X", "Cancels the running displacement while true: connect a button", GH_ParamAccess.item, false);
        }

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddMeshParameter("Mesh", "M", "The displaced design in model units", GH_ParamAccess.item);
            pManager.AddTextParameter("Report", "R", "Triangles, refinement and the offsets' range (mm)", GH_ParamAccess.item);
        }

        protected override int CancelInput => 9;

        public sealed class Request
        {
            public TextureSource Source;
            public Design Design;
            public DisplaceOptions Options;
            public string Key;
        }

        public sealed class Result
        {
            public Mesh Mesh;
            public string Report;
        }

        protected override Request Read(IGH_DataAccess DA)
        {
            IGH_Goo goo = null;
            Mesh design = null;
            string mapping = null, axis = null;
            double tileMm = 10.0, tileHeightMm = 0.0, relief = 1.0;
            int maxFaces = 1 << 20;
            bool wholePeriods = false;
            TextureSource source = DA.GetData(0, ref goo) ? TextureSource.Of(goo, "Texture") : null;
            if (source == null || !DA.GetData(1, ref design) || design == null)
            {
                return null;
            }
            DA.GetData(2, ref mapping);
            DA.GetData(3, ref axis);
            DA.GetData(4, ref tileMm);
            DA.GetData(5, ref tileHeightMm);
            DA.GetData(6, ref relief);
            DA.GetData(7, ref maxFaces);
            DA.GetData(8, ref wholePeriods);
            if (maxFaces < 1)
            {
                throw new ArgumentException("Max faces: " + maxFaces + "; expected at least 1");
            }
            Point3d[] points = design.Vertices.ToPoint3dArray();
            var positions = new double[3 * points.Length];
            for (int v = 0; v < points.Length; ++v)
            {
                positions[3 * v] = points[v].X;
                positions[3 * v + 1] = points[v].Y;
                positions[3 * v + 2] = points[v].Z;
            }
            double[] uvs = null;
            if (design.TextureCoordinates.Count == points.Length)
            {
                float[] coordinates = design.TextureCoordinates.ToFloatArray();
                uvs = Array.ConvertAll(coordinates, c => (double)c);
            }
            var options = new DisplaceOptions
            {
                Mapping = Tab.Option<DisplaceMapping>(mapping, "Mapping"),
                Axis = Tab.Option<DisplaceAxis>(axis, "Axis"),
                TileWidthMm = tileMm,
                TileHeightMm = tileHeightMm,
                ReliefExaggeration = relief,
                MaxFaces = maxFaces,
                WholePeriods = wholePeriods,
                UnitMm = 1.0 / Tab.ModelUnitsPerMm(),
            };
            var request = new Request
            {
                Source = source,
                Design = new Design { Positions = positions, Triangles = design.Faces.ToIntArray(true), Uvs = uvs },
                Options = options,
            };
            Func<double, string> number = v => v.ToString("R", CultureInfo.InvariantCulture);
            request.Key = string.Join(" ", source.Id, design.GetHashCode(), positions.Length, options.Mapping, options.Axis,
                number(tileMm), number(tileHeightMm), number(relief), maxFaces, wholePeriods, number(options.UnitMm));
            return request;
        }

        protected override string Key(Request request) => request.Key;

        protected override Result Work(Request request, Action<string> progress, CancellationToken cancel)
        {
            Texture texture = request.Source.Texture;
            MeshData displaced = texture.Displace(request.Design, request.Options, out DisplaceReport report,
                (fraction, stage) => progress(stage + " " + (100 * fraction).ToString("F0", CultureInfo.InvariantCulture) + " %"), cancel);
            cancel.ThrowIfCancellationRequested();
            Func<double, string> mm = v => v.ToString("G4", CultureInfo.InvariantCulture);
            return new Result
            {
                // Vertices come back in the design's (model) units.
                Mesh = MeshConversion.ToRhino(displaced, 1.0, Plane.WorldXY),
                Report = displaced.TriangleCount + " triangles after " + report.Passes + " refinement passes, longest edge "
                    + mm(report.LongestEdgeMm) + " mm (texture pixel " + mm(report.TexturePixelMm) + " mm"
                    + (report.StoppedAtFaceBudget ? ", stopped at the face budget" : "") + "); tile "
                    + mm(report.TileWidthMm) + " × " + mm(report.TileHeightMm) + " mm; offsets "
                    + mm(report.OffsetMinMm) + " … " + mm(report.OffsetMaxMm) + " mm",
            };
        }

        protected override void Show(IGH_DataAccess DA, Result result)
        {
            DA.SetData(0, result.Mesh);
            DA.SetData(1, result.Report);
        }
    }
}
