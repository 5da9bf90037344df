using System;
using System.Collections.Generic;
using System.Threading;
using Grasshopper.Kernel;
using Grasshopper.Kernel.Types;
using Rhino;
using Rhino.DocObjects;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Scan or texture → a Rhino physically based material of its maps, a display material
    /// for previews, and the 16-bit height image with its black and white points in model units for
    /// Rhino's displacement. The maps are found (a scan reconstructing first, a remix's written to
    /// the cache) in the background; the materials are made on the UI thread once per result.</summary>
    public class DisplacementMapComponent : BackgroundComponent<DisplacementMapComponent.Request, DisplacementMapComponent.Result>
    {
        public DisplacementMapComponent()
            : base("Scan Material", "Mat",
                "A physically based material of the scan's maps (albedo as base colour, normal map in the Bump / Normal slot, height as displacement), a display material for previews, and the height image's black and white points in model units.")
        {
        }

        public override Guid ComponentGuid => new Guid("4E8B1C57-9A3D-4D62-B0F7-71C2A5E9D834");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("DisplacementMap");

        protected override void RegisterInputParams(GH_InputParamManager pManager)
        {
            pManager.AddGenericParameter("Scan", "S", Tab.TextureInputDescription, GH_ParamAccess.item);
        }

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddTextParameter("Image", "I", "height.png: 16-bit grey, lowest height black, highest white", GH_ParamAccess.item);
            pManager.AddNumberParameter("Black", "B", "Height of black (0) in model units: the displacement's black point", GH_ParamAccess.item);
            pManager.AddNumberParameter("White", "W", "Height of white (65535) in model units: the displacement's white point", GH_ParamAccess.item);
            pManager.AddGenericParameter("Material", "M", "Render material (physically based): albedo.png as base colour, normals.png in the Bump / Normal slot, height.png as displacement (and roughness.png as roughness, specular.png as specular where the folder has them: a scan reconstructed with Reflectance)", GH_ParamAccess.item);
            pManager.AddGenericParameter("Preview", "P", "Display material for Custom Preview: albedo.png as texture, height.png as bump", GH_ParamAccess.item);
        }

        public sealed class Request
        {
            public TextureSource Source;
            public double ModelUnitsPerMm;
            public RhinoDoc Document;
        }

        public sealed class Result
        {
            public string Name;
            public string HeightImage;
            public double BlackMm;
            public double WhiteMm;
            public double ModelUnitsPerMm;
            public RhinoDoc Document;
            public List<KeyValuePair<TextureType, string>> Maps;
            /// <summary>Made on the first Show (UI thread), then shown as they are.</summary>
            public GH_Material Render;
            public GH_Material Preview;
        }

        protected override Request Read(IGH_DataAccess DA)
        {
            IGH_Goo goo = null;
            TextureSource source = DA.GetData(0, ref goo) ? TextureSource.Of(goo, "Scan") : null;
            return source == null ? null : new Request
            {
                Source = source,
                ModelUnitsPerMm = Tab.ModelUnitsPerMm(),
                Document = RhinoDoc.ActiveDoc,
            };
        }

        protected override string Key(Request request) =>
            request.Source.Id + " " + request.ModelUnitsPerMm.ToString("R", System.Globalization.CultureInfo.InvariantCulture);

        protected override Result Work(Request request, Action<string> progress, CancellationToken cancel)
        {
            progress("finding the maps");
            var result = new Result { Name = "microtexture " + request.Source.Name, ModelUnitsPerMm = request.ModelUnitsPerMm, Document = request.Document };
            using (TextureLease source = request.Source.Acquire())
            {
                result.BlackMm = source.Texture.HeightMinMm;
                result.WhiteMm = source.Texture.HeightMaxMm;
            }
            cancel.ThrowIfCancellationRequested();
            string folder = request.Source.MapsFolder;
            result.HeightImage = System.IO.Path.Combine(folder, "height.png");
            result.Maps = MaterialConversion.MapsOf(folder);
            return result;
        }

        protected override void Show(IGH_DataAccess DA, Result result)
        {
            if (result.Render == null)
            {
                result.Render = MaterialConversion.ToRender(result.Name, result.Maps, result.Document);
                result.Preview = MaterialConversion.ToPreview(result.Maps);
            }
            DA.SetData(0, result.HeightImage);
            DA.SetData(1, result.BlackMm * result.ModelUnitsPerMm);
            DA.SetData(2, result.WhiteMm * result.ModelUnitsPerMm);
            DA.SetData(3, result.Render);
            DA.SetData(4, result.Preview);
        }
    }
}
