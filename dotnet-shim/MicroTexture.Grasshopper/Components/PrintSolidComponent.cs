using System;
using System.Globalization;
using System.Threading;
using Grasshopper.Kernel;
using Grasshopper.Kernel.Types;
using MicroTexture.Native;
using Rhino.Geometry;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>A scan or texture → its watertight printable solid (microtexture print): previewed
    /// as a mesh on a plane, written as STL or 3MF when the Write button is pressed.</summary>
    public class PrintSolidComponent : BackgroundComponent<PrintSolidComponent.Request, PrintSolidComponent.Result>
    {
        private readonly ButtonPresses presses = new ButtonPresses();

        public PrintSolidComponent()
            : base("Print Solid", "Print",
                "A watertight solid of the texture for 3D printing: enlarged (5 = 5:1), the relief exaggerated separately, on a base, optionally smoothed to the printer's nozzle; written as binary STL or 3MF (with its report) when Write is pressed, as microtexture print.",
                Tab.Remix)
        {
        }

        public override Guid ComponentGuid => new Guid("2A9E6D31-84C7-4F05-B1D8-5C3F7E90A416");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("PrintSolid");
        protected override bool HoldsLastResult => false;

        protected override void RegisterInputParams(GH_InputParamManager pManager)
        {
            pManager.AddGenericParameter("Texture", "T", Tab.TextureInputDescription, GH_ParamAccess.item);
            pManager.AddNumberParameter("Scale", "S", "Print mm per object mm (5 = 5:1)", GH_ParamAccess.item, 5.0);
            pManager.AddNumberParameter("Relief", "Rx", "Relief exaggeration on top of the scale (1 = true shape)", GH_ParamAccess.item, 1.0);
            pManager.AddNumberParameter("Base mm", "B", "Base below the lowest point, print mm", GH_ParamAccess.item, 2.0);
            pManager.AddNumberParameter("Error µm", "E", "The top within this many µm (print scale) of every pixel centre; 0 = the full grid", GH_ParamAccess.item, 5.0);
            pManager.AddNumberParameter("Nozzle mm", "N", "The printer's smallest lateral feature, print mm (0 = no smoothing)", GH_ParamAccess.item, 0.0);
            pManager.AddTextParameter("File", "F", "Where Write puts the solid: .stl or .3mf (the report beside it as .json)", GH_ParamAccess.item);
            pManager[6].Optional = true;
            pManager.AddBooleanParameter("Write", "W", "Writes the file when it turns true: connect a button", GH_ParamAccess.item, false);
            pManager.AddBooleanParameter("Replace", "R", "Replace an existing file", GH_ParamAccess.item, false);
            pManager.AddPlaneParameter("Plane", "Pl", "Where the preview lies: the solid's centre at the origin, heights along the normal", GH_ParamAccess.item, Plane.WorldXY);
        }

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddMeshParameter("Mesh", "M", "The solid in model units (converted from print mm)", GH_ParamAccess.item);
            pManager.AddNumberParameter("Volume mm³", "V", "Enclosed volume, print mm³", GH_ParamAccess.item);
            pManager.AddNumberParameter("Deviation µm", "Dv", "Largest deviation of the top from the print-scale heights, µm", GH_ParamAccess.item);
            pManager.AddTextParameter("Written", "Wf", "The file written by the last press (none before)", GH_ParamAccess.item);
        }

        public sealed class Request
        {
            public TextureSource Source;
            public PrintOptions Options;
            public string File;
            public bool Replace;
            public Plane Plane;
            public double ModelUnitsPerMm;
            public string Key;
        }

        public sealed class Result
        {
            public Mesh Mesh;
            public double VolumeMm3;
            public double DeviationUm;
            public string Written;
        }

        protected override Request Read(IGH_DataAccess DA)
        {
            IGH_Goo goo = null;
            double scale = 5.0, relief = 1.0, baseMm = 2.0, errorUm = 5.0, nozzleMm = 0.0;
            string file = null;
            bool write = false, replace = false;
            Plane plane = Plane.WorldXY;
            TextureSource source = DA.GetData(0, ref goo) ? TextureSource.Of(goo, "Texture") : null;
            DA.GetData(7, ref write);
            int press = presses.Record(DA.Iteration, write);
            if (source == null)
            {
                return null;
            }
            DA.GetData(1, ref scale);
            DA.GetData(2, ref relief);
            DA.GetData(3, ref baseMm);
            DA.GetData(4, ref errorUm);
            DA.GetData(5, ref nozzleMm);
            DA.GetData(6, ref file);
            DA.GetData(8, ref replace);
            DA.GetData(9, ref plane);
            Func<double, string> number = v => v.ToString("R", CultureInfo.InvariantCulture);
            var request = new Request
            {
                Source = source,
                Options = new PrintOptions { Scale = scale, ReliefExaggeration = relief, BaseMm = baseMm, MaxErrorUm = errorUm, NozzleMm = nozzleMm },
                // Written only on a press: a recompute with the button up previews and writes nothing.
                File = write ? file : null,
                Replace = replace,
                Plane = plane,
                ModelUnitsPerMm = Tab.ModelUnitsPerMm(),
            };
            request.Key = string.Join(" ", source.Id, number(scale), number(relief), number(baseMm), number(errorUm),
                number(nozzleMm), plane, number(request.ModelUnitsPerMm), request.File == null ? "-" : file + "#" + press + replace);
            return request;
        }

        protected override string Key(Request request) => request.Key;

        protected override Result Work(Request request, Action<string> progress, CancellationToken cancel)
        {
            using (Solid solid = request.Source.Texture.PrintSolid(request.Options, (fraction, stage) => progress(stage), cancel))
            {
                string written = null;
                if (request.File != null)
                {
                    progress("writing");
                    string report = System.IO.Path.ChangeExtension(request.File, ".json");
                    solid.Write(request.File, report, request.Replace);
                    written = request.File;
                }
                return new Result
                {
                    Mesh = MeshConversion.ToRhino(solid.Mesh, request.ModelUnitsPerMm, request.Plane),
                    VolumeMm3 = solid.VolumeMm3,
                    DeviationUm = solid.DeviationUm,
                    Written = written,
                };
            }
        }

        protected override void Show(IGH_DataAccess DA, Result result)
        {
            DA.SetData(0, result.Mesh);
            DA.SetData(1, result.VolumeMm3);
            DA.SetData(2, result.DeviationUm);
            DA.SetData(3, result.Written);
        }
    }
}
