using System;
using Grasshopper.Kernel;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Distant light directions from one chrome ball (microtexture calibrate lights).</summary>
    public class CalibrateLightsComponent : CalibrateComponent
    {
        public CalibrateLightsComponent()
            : base("Calibrate Lights", "CalLights",
                "Light directions from images of a chrome ball, one per light: calibration.json with the lights for capture.json, and optionally a device profile.")
        {
        }

        public override Guid ComponentGuid => new Guid("D466BB44-DDE9-468F-B27F-9266E140DD6C");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("CalibrateLights");

        protected override void RegisterOptions(GH_InputParamManager pManager)
        {
            pManager.AddTextParameter("Chrome ball", "B", "Folder of chrome-ball images, one per light (those its capture.json names, or every image but masks and dark frames, in natural order)", GH_ParamAccess.item);
            pManager.AddTextParameter("Mask", "M", "Silhouette of the ball (0/255, same size); omit to find the ball in the images", GH_ParamAccess.item);
            pManager[2].Optional = true;
            pManager.AddTextParameter("Calibration", "C", "calibration.json to write (default: in the chrome-ball folder)", GH_ParamAccess.item);
            pManager[3].Optional = true;
            pManager.AddTextParameter("Profile", "P", "Also write a device profile of these lights here (needs Pixel size)", GH_ParamAccess.item);
            pManager[4].Optional = true;
            pManager.AddNumberParameter("Pixel size", "Px", "Object-space size of one pixel, mm (for the profile)", GH_ParamAccess.item, 0.0);
            pManager.AddTextParameter("Encoding", "E", "srgb or linear: how the device's images relate to radiance (for the profile)", GH_ParamAccess.item, "srgb");
            pManager.AddTextParameter("Dark", "D", "File name of the device's dark frame in its captures (for the profile); omit for none", GH_ParamAccess.item);
            pManager[7].Optional = true;
            pManager.AddBooleanParameter("Replace", "R", "Replace existing files", GH_ParamAccess.item, false);
        }

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddTextParameter("Calibration", "C", "The calibration.json written", GH_ParamAccess.item);
            pManager.AddTextParameter("Profile", "P", "The device profile written (none without Profile)", GH_ParamAccess.item);
        }

        protected override Request ReadCalibration(IGH_DataAccess DA)
        {
            string folder = Text(DA, 1), mask = Text(DA, 2), calibration = Text(DA, 3), profile = Text(DA, 4);
            bool replace = false;
            DA.GetData(8, ref replace);
            if (folder == null)
            {
                return null;
            }
            DeviceDescription device = profile == null ? null : Device(DA, 5, 6, 7);
            return new Request(
                string.Join("|", folder, mask, calibration, profile, Describe(device), replace),
                () => new[] { Calibration.CalibrateLights(folder, calibration, mask, profile, device, replace), profile });
        }
    }
}
