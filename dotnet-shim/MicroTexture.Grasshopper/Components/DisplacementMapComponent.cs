using System;
using Grasshopper.Kernel;
using MicroTexture.Native;
using Rhino;
using Rhino.Display;
using Rhino.DocObjects;
using Rhino.Render;
using RhinoTexture = Rhino.DocObjects.Texture;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>Scan or texture → a Rhino physically based material of its maps, and the 16-bit height image
    /// with its black and white points in model units for Rhino's displacement.</summary>
    public class DisplacementMapComponent : ScanComponent
    {
        public DisplacementMapComponent()
            : base("Scan Material", "Mat",
                "A physically based material of the scan's maps (albedo as base colour, normal map as bump/normal, height as displacement) and the height image's black and white points in model units.")
        {
        }

        public override Guid ComponentGuid => new Guid("4E8B1C57-9A3D-4D62-B0F7-71C2A5E9D834");
        protected override System.Drawing.Bitmap Icon => Tab.Icon("DisplacementMap");

        protected override void RegisterOutputParams(GH_OutputParamManager pManager)
        {
            pManager.AddTextParameter("Image", "I", "height.png: 16-bit grey, lowest height black, highest white", GH_ParamAccess.item);
            pManager.AddNumberParameter("Black", "B", "Height of black (0) in model units: the displacement's black point", GH_ParamAccess.item);
            pManager.AddNumberParameter("White", "W", "Height of white (65535) in model units: the displacement's white point", GH_ParamAccess.item);
            pManager.AddGenericParameter("Material", "M", "Render material (physically based): albedo.png as base colour, normals.png as bump/normal, height.png as displacement", GH_ParamAccess.item);
            pManager.AddGenericParameter("Preview", "P", "Display material for Custom Preview: albedo.png as texture, normals.png as bump", GH_ParamAccess.item);
        }

        protected override void Solve(IGH_DataAccess DA, TextureSource source)
        {
            double unitsPerMm = Tab.ModelUnitsPerMm();
            string maps = source.MapsFolder;
            Func<string, string> MapPath = file => System.IO.Path.Combine(maps, file);
            DA.SetData(0, MapPath("height.png"));
            DA.SetData(1, source.Texture.HeightMinMm * unitsPerMm);
            DA.SetData(2, source.Texture.HeightMaxMm * unitsPerMm);

            var material = new Material { Name = "microtexture " + source.Name };
            material.ToPhysicallyBased();
            material.PhysicallyBased.SetTexture(new RhinoTexture { FileName = MapPath("albedo.png") }, TextureType.PBR_BaseColor);
            material.PhysicallyBased.SetTexture(new RhinoTexture { FileName = MapPath("normals.png") }, TextureType.Bump);
            material.PhysicallyBased.SetTexture(new RhinoTexture { FileName = MapPath("height.png") }, TextureType.PBR_Displacement);
            DA.SetData(3, RenderMaterial.FromMaterial(material, RhinoDoc.ActiveDoc));

            var preview = new DisplayMaterial();
            preview.SetBitmapTexture(MapPath("albedo.png"), true);
            preview.SetBumpTexture(MapPath("normals.png"), true);
            DA.SetData(4, preview);
        }
    }
}
