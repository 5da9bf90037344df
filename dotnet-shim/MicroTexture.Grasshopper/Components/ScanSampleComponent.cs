using System;
using System.IO;
using Grasshopper.Kernel;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Drives the LED ring and the microscope (or simulated ones) when its Scan input turns
    /// true (wire a button): a capture folder, then its reconstruction. Runs as a task; the last
    /// result stays on the outputs until the next scan.</summary>
    public class ScanSampleComponent : ScanTaskComponent<ScanSampleComponent.Request>
    {
        private Result last;

        public ScanSampleComponent()
            : base("Scan Sample", "Scan",
                "Scans a sample with the LED ring and the camera into a capture folder and reconstructs it.")
        {
        }

        public override Guid ComponentGuid => new Guid("6E2B7C41-93D5-4A0E-B8F2-1C7D5A9E3B64");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("ScanSample");

        protected override void RegisterInputParams(GH_InputParamManager pManager)
        {
            pManager.AddBooleanParameter("Scan", "S", "Scans when true: connect a button", GH_ParamAccess.item, false);
            pManager.AddTextParameter("Profile", "P", "Device profile (profile.json from microtexture calibrate)", GH_ParamAccess.item);
            pManager.AddTextParameter("Capture", "C", "Capture folder to write (images and capture.json)", GH_ParamAccess.item);
            pManager.AddTextParameter("Output", "O", "Folder for the maps and meshes (default: CAPTURE/microtexture)", GH_ParamAccess.item);
            pManager[3].Optional = true;
            pManager.AddTextParameter("Ring", "R", "Serial port of the LED ring (default: the port that answers)", GH_ParamAccess.item);
            pManager[4].Optional = true;
            pManager.AddTextParameter("Camera", "Cam", "Camera index or a part of its name (default: 0)", GH_ParamAccess.item);
            pManager[5].Optional = true;
            pManager.AddTextParameter("Simulate", "Sim", "Without hardware: scan simulated devices looking at this surface (twill, sandpaper, fdm, jacquard)", GH_ParamAccess.item);
            pManager[6].Optional = true;
            pManager.AddBooleanParameter("Replace", "Rep", "Replace an existing capture and outputs", GH_ParamAccess.item, false);
        }

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddTextParameter("Capture", "C", "The capture folder written", GH_ParamAccess.item);
            pManager.AddGenericParameter("Scan", "S", "The reconstruction, for the other MicroTexture components", GH_ParamAccess.item);
        }

        protected override Result Keep(Result result)
        {
            last = result ?? last;
            return last;
        }

        protected override void Show(IGH_DataAccess DA, Result result)
        {
            Message = Path.GetFileName(result.CaptureFolder);
            DA.SetData(0, result.CaptureFolder);
            DA.SetData(1, new ScanGoo(result.Scan));
        }

        public sealed class Request
        {
            public string Profile, Capture, Output;
            public ScanOptions Options = new ScanOptions();
        }

        /// <summary>The request when Scan is true and the required inputs are there, else null.</summary>
        protected override Request Read(IGH_DataAccess DA)
        {
            bool scan = false;
            DA.GetData(0, ref scan);
            var request = new Request();
            if (!scan || !DA.GetData(1, ref request.Profile) || !DA.GetData(2, ref request.Capture))
            {
                return null;
            }
            if (!DA.GetData(3, ref request.Output))
            {
                request.Output = Path.Combine(request.Capture, "microtexture");
            }
            string ring = null, camera = null, simulate = null;
            bool replace = false;
            DA.GetData(4, ref ring);
            DA.GetData(5, ref camera);
            DA.GetData(6, ref simulate);
            DA.GetData(7, ref replace);
            request.Options.RingPort = ring;
            request.Options.Camera = camera;
            request.Options.SimulateSurface = string.IsNullOrEmpty(simulate) ? null : simulate;
            request.Options.Replace = replace;
            return request;
        }

        protected override Result Work(Request request)
        {
            using (var capture = Capture.Scan(request.Profile, request.Capture, request.Options, null, CancelToken))
            {
                var reconstruction = capture.Reconstruct(null, null, CancelToken);
                reconstruction.WriteOutputs(request.Output, replace: request.Options.Replace);
                return new Result { CaptureFolder = request.Capture, Scan = new Scan(reconstruction, request.Output) };
            }
        }
    }
}
