using System;
using System.Collections.Generic;
using Grasshopper.Kernel;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Near-field LED positions from a chrome ball at two or more places (microtexture
    /// calibrate ring).</summary>
    public class CalibrateRingComponent : CalibrateComponent
    {
        public CalibrateRingComponent()
            : base("Calibrate Ring", "CalRing",
                "LED positions from a chrome ball of known diameter resting on the sample at two or more places: a device profile with point_lights, and calibration.json with how well each LED is determined.")
        {
        }

        public override Guid ComponentGuid => new Guid("7EDE9374-0148-4C4A-88A0-0AD30DBE4DBA");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("CalibrateRing");

        protected override void RegisterOptions(GH_InputParamManager pManager)
        {
            pManager.AddTextParameter("Chrome balls", "B", "Two or more folders of chrome-ball images, the ball at a different place in each, the same image names (one per LED) in every folder", GH_ParamAccess.list);
            pManager.AddNumberParameter("Ball diameter", "Ø", "Diameter of the chrome ball, mm", GH_ParamAccess.item, 3.0);
            pManager.AddTextParameter("Profile", "P", "The device profile to write (profile.json)", GH_ParamAccess.item);
            pManager.AddTextParameter("Calibration", "C", "calibration.json to write (default: beside the profile)", GH_ParamAccess.item);
            pManager[4].Optional = true;
            pManager.AddNumberParameter("Pixel size", "Px", "Object-space size of one pixel, mm", GH_ParamAccess.item, 0.0);
            pManager.AddTextParameter("Encoding", "E", "srgb or linear: how the device's images relate to radiance", GH_ParamAccess.item, "srgb");
            pManager.AddTextParameter("Dark", "D", "File name of the device's dark frame in its captures; omit for none", GH_ParamAccess.item);
            pManager[7].Optional = true;
            pManager.AddBooleanParameter("Replace", "R", "Replace existing files", GH_ParamAccess.item, false);
        }

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddTextParameter("Profile", "P", "The device profile written", GH_ParamAccess.item);
            pManager.AddTextParameter("Calibration", "C", "The calibration.json written", GH_ParamAccess.item);
        }

        protected override Request ReadCalibration(IGH_DataAccess DA)
        {
            var balls = new List<string>();
            double diameterMm = 0;
            bool replace = false;
            string profile = Text(DA, 3), calibration = Text(DA, 4);
            DA.GetData(2, ref diameterMm);
            DA.GetData(8, ref replace);
            if (!DA.GetDataList(1, balls) || profile == null)
            {
                return null;
            }
            if (balls.Count < 2)
            {
                throw new ArgumentException("Chrome balls: " + balls.Count + " folder(s); the LEDs are triangulated from the ball at 2 or more places");
            }
            if (!(diameterMm > 0))
            {
                throw new ArgumentException("Ball diameter: " + diameterMm + " mm; expected the chrome ball's diameter in mm (> 0)");
            }
            DeviceDescription device = Device(DA, 5, 6, 7);
            return new Request(
                string.Join("|", string.Join(";", balls), diameterMm, profile, calibration, Describe(device), replace),
                () => new[] { profile, Calibration.CalibrateRing(balls, diameterMm, profile, device, calibration, replace) });
        }
    }
}
