using System;
using Grasshopper.Kernel;
using MicroTexture.Native;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>The per-LED flat field from a white card (microtexture calibrate flat).</summary>
    public class CalibrateFlatComponent : CalibrateComponent
    {
        public CalibrateFlatComponent()
            : base("Calibrate Flat", "CalFlat",
                "The flat field of each LED (brightness, lobe, vignetting) from a capture of a white card taken with the device: the profile with its flat_field.")
        {
        }

        public override Guid ComponentGuid => new Guid("BB759594-068E-44AF-B984-E8FD415837E9");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("CalibrateFlat");

        protected override void RegisterOptions(GH_InputParamManager pManager)
        {
            pManager.AddTextParameter("White card", "W", "Folder of white-card images named as in the profile (with its dark frame, if it names one)", GH_ParamAccess.item);
            pManager.AddTextParameter("Profile", "P", "The device profile the images were taken with", GH_ParamAccess.item);
            pManager.AddTextParameter("Output", "O", "The profile with its flat field to write (or set In place)", GH_ParamAccess.item);
            pManager[3].Optional = true;
            pManager.AddBooleanParameter("In place", "In", "Write the flat field into Profile itself instead of Output", GH_ParamAccess.item, false);
            pManager.AddIntegerParameter("Degree", "Dg", "Total degree of each LED's gain polynomial (0–8)", GH_ParamAccess.item, Calibration.DefaultFlatFieldDegree);
            pManager.AddBooleanParameter("Replace", "R", "Replace an existing Output file", GH_ParamAccess.item, false);
        }

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddTextParameter("Profile", "P", "The profile written, with its flat field", GH_ParamAccess.item);
        }

        protected override Request ReadCalibration(IGH_DataAccess DA)
        {
            string white = Text(DA, 1), profile = Text(DA, 2), output = Text(DA, 3);
            bool inPlace = false, replace = false;
            int degree = Calibration.DefaultFlatFieldDegree;
            DA.GetData(4, ref inPlace);
            DA.GetData(5, ref degree);
            DA.GetData(6, ref replace);
            if (white == null || profile == null)
            {
                return null;
            }
            if ((output == null) == !inPlace)
            {
                throw new ArgumentException(inPlace
                    ? "Output and In place: give one of them (a new profile file, or In place to rewrite Profile)"
                    : "Output: name the profile to write, or set In place to rewrite Profile");
            }
            if (degree < 0 || degree > 8)
            {
                throw new ArgumentException("Degree: " + degree + "; expected 0 to 8");
            }
            return new Request(
                string.Join("|", white, profile, output, inPlace, degree, replace),
                () =>
                {
                    if (inPlace)
                    {
                        Calibration.CalibrateFlatInPlace(white, profile, degree);
                        return new[] { profile };
                    }
                    Calibration.CalibrateFlat(white, profile, output, degree, replace);
                    return new[] { output };
                });
        }
    }
}
