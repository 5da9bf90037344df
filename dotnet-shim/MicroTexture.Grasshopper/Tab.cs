// What every MicroTexture component shares: the tab, icons, unit conversion and error reporting.
using System;
using System.Drawing;
using Grasshopper.Kernel;
using MicroTexture.Native;
using Rhino;

namespace MicroTexture.Grasshopper
{
    internal static class Tab
    {
        internal const string Name = "MicroTexture";
        internal const string Scan = "Scan";

        /// <summary>A 24×24 icon embedded as MicroTexture.Grasshopper.Icons.NAME.png.</summary>
        internal static Bitmap Icon(string name)
        {
            var stream = typeof(Tab).Assembly.GetManifestResourceStream("MicroTexture.Grasshopper.Icons." + name + ".png");
            return stream == null ? null : new Bitmap(stream);
        }

        /// <summary>Model units per millimetre of the active document (1 without one).</summary>
        internal static double ModelUnitsPerMm()
        {
            RhinoDoc doc = RhinoDoc.ActiveDoc;
            return doc == null ? 1.0 : RhinoMath.UnitScale(UnitSystem.Millimeters, doc.ModelUnitSystem);
        }

        /// <summary>Shows a failure on the component instead of letting it reach Rhino.</summary>
        internal static void Report(GH_Component component, Exception error)
        {
            string text = error is MicroTextureException native
                ? native.Message + " (" + native.Status + ")"
                : error.GetType().Name + ": " + error.Message;
            component.AddRuntimeMessage(GH_RuntimeMessageLevel.Error, text);
        }
    }
}
