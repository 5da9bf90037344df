using System;
using System.IO;
using Grasshopper.Kernel;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Capture folder → reconstruction, its maps written beside it. Runs as a task.</summary>
    public class ReconstructComponent : ScanTaskComponent<ReconstructComponent.Request>
    {
        public ReconstructComponent()
            : base("Reconstruct", "Recon",
                "Reconstructs normals, albedo and height (mm) from a capture folder (capture.json) and writes the maps.")
        {
        }

        public override Guid ComponentGuid => new Guid("B1F4E1A2-6C0D-4F7B-8E0A-5D9C3A7E2F10");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("Reconstruct");

        protected override void RegisterInputParams(GH_InputParamManager pManager)
        {
            pManager.AddTextParameter("Capture", "C", "Capture folder: capture.json and one image per LED, or only the images with a Profile", GH_ParamAccess.item);
            pManager.AddTextParameter("Profile", "P", "Device profile (profile.json) describing the folder's images; omit to read its capture.json", GH_ParamAccess.item);
            pManager[1].Optional = true;
            pManager.AddTextParameter("Output", "O", "Folder for the maps and meshes (default: CAPTURE/microtexture)", GH_ParamAccess.item);
            pManager[2].Optional = true;
            pManager.AddTextParameter("Integration", "I", "poisson or frankot-chellappa (textures that tile)", GH_ParamAccess.item, "poisson");
            pManager.AddBooleanParameter("Replace", "R", "Replace outputs that exist already", GH_ParamAccess.item, false);
        }

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddGenericParameter("Scan", "S", "The reconstruction, for the other MicroTexture components", GH_ParamAccess.item);
            pManager.AddTextParameter("Normals", "N", "normals.png: OpenGL normal map (+Y up)", GH_ParamAccess.item);
            pManager.AddTextParameter("Albedo", "A", "albedo.png: colour without shading (sRGB)", GH_ParamAccess.item);
            pManager.AddTextParameter("Height", "H", "height.png: 16-bit height, black and white points from Displacement Map", GH_ParamAccess.item);
        }

        protected override void Show(IGH_DataAccess DA, Result result)
        {
            Scan scan = result.Scan;
            Message = scan.Reconstruction.Width + "×" + scan.Reconstruction.Height;
            DA.SetData(0, new ScanGoo(scan));
            DA.SetData(1, scan.MapPath("normals.png"));
            DA.SetData(2, scan.MapPath("albedo.png"));
            DA.SetData(3, scan.MapPath("height.png"));
        }

        public sealed class Request
        {
            public string Capture, Profile, Output;
            public Integration Integration;
            public bool Replace;
        }

        protected override Request Read(IGH_DataAccess DA)
        {
            var request = new Request();
            string integration = "poisson";
            if (!DA.GetData(0, ref request.Capture))
            {
                return null;
            }
            DA.GetData(1, ref request.Profile);
            if (!DA.GetData(2, ref request.Output))
            {
                request.Output = Path.Combine(request.Capture, "microtexture");
            }
            DA.GetData(3, ref integration);
            DA.GetData(4, ref request.Replace);
            switch (integration)
            {
                case "poisson": request.Integration = Integration.Poisson; break;
                case "frankot-chellappa": request.Integration = Integration.FrankotChellappa; break;
                default:
                    AddRuntimeMessage(GH_RuntimeMessageLevel.Error,
                        "Integration: unknown method `" + integration + "`; expected poisson or frankot-chellappa");
                    return null;
            }
            return request;
        }

        protected override Result Work(Request request)
        {
            using (var capture = string.IsNullOrEmpty(request.Profile)
                       ? Capture.Open(request.Capture)
                       : Capture.OpenWithProfile(request.Capture, request.Profile))
            {
                var options = new ReconstructOptions { Integration = request.Integration };
                var reconstruction = capture.Reconstruct(options, null, CancelToken);
                reconstruction.WriteOutputs(request.Output, replace: request.Replace);
                return new Result { Scan = new Scan(reconstruction, request.Output), CaptureFolder = request.Capture };
            }
        }
    }
}
