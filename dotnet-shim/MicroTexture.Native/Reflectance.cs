// A texture's measured reflectance over the C ABI (mt_texture_reflectance_info,
// mt_texture_copy_reflectance): which maps it has and copies of them. The base colour is the
// albedo (Texture.CopyAlbedo).
using System;

namespace MicroTexture.Native
{
    /// <summary>One map of a texture's measured reflectance (mt_reflectance_map).</summary>
    public enum ReflectanceMap : uint
    {
        /// <summary>glTF's perceptual roughness (GGX α = r²), 0.03–1: Rhino's and Blender's
        /// Roughness, the same number.</summary>
        Roughness = 0,
        /// <summary>F₀, the specular reflectance at normal incidence, 0–1 (Rhino's and Blender's
        /// Specular is F₀ / 0.08).</summary>
        Specular = 1,
        /// <summary>How far each pixel's own observations determined its lobe, 0–1; only a
        /// measured texture has it.</summary>
        Confidence = 2,
    }

    public sealed partial class Texture
    {
        /// <summary>The texture has roughness and specular maps: a reconstruction with
        /// ReconstructOptions.Reflectance, a folder with reflectance.tiff, a remix of either.</summary>
        public bool HasReflectance => ReflectanceInfo().HasMaps != 0;

        /// <summary>The texture also has the fit's confidence (a measured texture).</summary>
        public bool HasReflectanceConfidence => ReflectanceInfo().HasConfidence != 0;

        private NativeReflectanceInfo ReflectanceInfo()
        {
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_texture_reflectance_info(Handle, out NativeReflectanceInfo info));
            return info;
        }

        /// <summary>One reflectance map, Width × Height values; a map the texture does not have
        /// is a MicroTextureException naming it.</summary>
        public float[] CopyReflectance(ReflectanceMap map)
        {
            var values = new float[Width * Height];
            MicroTextureException.Check(
                UnsafeNativeMethods.mt_texture_copy_reflectance(Handle, (uint)map, values, (UIntPtr)values.Length));
            return values;
        }
    }
}
