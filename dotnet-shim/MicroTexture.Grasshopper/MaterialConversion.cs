using System;
using System.Collections.Generic;
using System.IO;
using System.Linq;
using Grasshopper.Kernel.Types;
using Rhino;
using Rhino.Display;
using Rhino.DocObjects;
using Rhino.Render;
using RhinoTexture = Rhino.DocObjects.Texture;

namespace MicroTexture.Grasshopper
{
    /// <summary>A map file of a texture folder and the physically based material's slot it fills.</summary>
    internal sealed class MaterialMap
    {
        internal MaterialMap(string file, TextureType slot, bool required)
        {
            File = file;
            Slot = slot;
            Required = required;
        }

        internal string File { get; }
        internal TextureType Slot { get; }
        /// <summary>Every texture folder has it (an optional map goes in when the folder has it).</summary>
        internal bool Required { get; }
    }

    /// <summary>The Rhino materials of a texture folder's maps. Made on the UI thread (RDK
    /// objects); everything RhinoCommon makes on the way is disposed here — GH_Material keeps "an
    /// internal copy" of the material it is given.</summary>
    internal static class MaterialConversion
    {
        /// <summary>The maps and their slots in Rhino's physically based material: the albedo as
        /// base colour, the normal map (OpenGL, +Y up, as Rhino reads it) in the Bump / Normal
        /// slot — Rhino's PBR material has no other normal slot and tells a normal map from a bump
        /// map by its texture — and the 16-bit height as displacement (black and white at the
        /// heights Scan Material outputs); where the folder has the measured reflectance
        /// (reconstructed with Reflectance), roughness.png as roughness (glTF's number, which
        /// Rhino's is) and specular.png as specular (Rhino's convention: 0.5 at F₀ 0.04). A map
        /// added to texture folders later is one more row here; an optional one goes into the
        /// material when the folder has it.</summary>
        internal static readonly MaterialMap[] Maps =
        {
            new MaterialMap("albedo.png", TextureType.PBR_BaseColor, true),
            new MaterialMap("normals.png", TextureType.Bump, true),
            new MaterialMap("height.png", TextureType.PBR_Displacement, true),
            new MaterialMap("roughness.png", TextureType.PBR_Roughness, false),
            new MaterialMap("specular.png", TextureType.PBR_Specular, false),
        };

        /// <summary>The maps folder holds (paths by slot); a required one missing is an error
        /// naming it. Any thread.</summary>
        internal static List<KeyValuePair<TextureType, string>> MapsOf(string folder)
        {
            var found = new List<KeyValuePair<TextureType, string>>();
            foreach (MaterialMap map in Maps)
            {
                string path = Path.Combine(folder, map.File);
                if (File.Exists(path))
                {
                    found.Add(new KeyValuePair<TextureType, string>(map.Slot, path));
                }
                else if (map.Required)
                {
                    throw new FileNotFoundException(path + ": the texture folder has no " + map.File, path);
                }
            }
            return found;
        }

        /// <summary>Rhino's physically based render material of the maps. UI thread.</summary>
        internal static GH_Material ToRender(string name, IEnumerable<KeyValuePair<TextureType, string>> maps, RhinoDoc doc)
        {
            using (var material = new Material { Name = name })
            {
                material.ToPhysicallyBased();
                foreach (KeyValuePair<TextureType, string> map in maps)
                {
                    using (var texture = new RhinoTexture { FileName = map.Value })
                    {
                        material.PhysicallyBased.SetTexture(texture, map.Key);
                    }
                }
                using (RenderMaterial render = RenderMaterial.FromMaterial(material, doc))
                {
                    return new GH_Material(render);
                }
            }
        }

        /// <summary>A display material for Custom Preview: the albedo as texture, the height as bump
        /// (a display material's bump is a grey height image; it takes no normal map). UI thread.</summary>
        internal static GH_Material ToPreview(IEnumerable<KeyValuePair<TextureType, string>> maps)
        {
            Func<TextureType, string> path = slot => maps.First(m => m.Key == slot).Value;
            using (var display = new DisplayMaterial())
            {
                display.SetBitmapTexture(path(TextureType.PBR_BaseColor), true);
                display.SetBumpTexture(path(TextureType.PBR_Displacement), true);
                return new GH_Material(display);
            }
        }
    }
}
