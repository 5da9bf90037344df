// Remixing over the C ABI (mt_remix_*): seamless tiles, synthesis to any size in mm, blends of two
// textures and textures steered to target roughness (µm). Each returns a new Texture that meshes,
// analyses, writes and remixes like a scan.
using System;
using System.Collections.Generic;
using System.Linq;
using System.Runtime.InteropServices;

namespace MicroTexture.Native
{
    /// <summary>How Texture.Grow synthesises (mt_grow_method).</summary>
    public enum GrowMethod : uint
    {
        /// <summary>Random-phase noise: stochastic textures (sandpaper, leather).</summary>
        RandomPhase = 0,
        /// <summary>Image quilting with minimum-error cuts: structured textures (weaves, prints).</summary>
        Quilting = 1,
        /// <summary>By-example noise with histogram-preserving blending: any texture.</summary>
        ByExample = 2,
        /// <summary>Chosen by the source's measured structure: quilting for a repeat or for cells
        /// random phase would lose, random phase for a Gaussian-like source. The default.</summary>
        Auto = 3,
    }

    /// <summary>How Texture.Blend blends (mt_blend_method).</summary>
    public enum BlendMethod : uint
    {
        /// <summary>Histogram if either texture is structured, else spectral.</summary>
        Auto = 0,
        /// <summary>Log-PSD interpolation under a shared random phase (stochastic textures).</summary>
        Spectral = 1,
        /// <summary>Histogram-preserving mixing (structured textures).</summary>
        Histogram = 2,
    }

    /// <summary>The defaults are those of microtexture remix grow, with a 20 × 20 mm output.</summary>
    public sealed class GrowOptions
    {
        public double WidthMm { get; set; } = 20.0;
        public double HeightMm { get; set; } = 20.0;
        public GrowMethod Method { get; set; } = GrowMethod.Auto;
        /// <summary>The same seed gives the same texture.</summary>
        public ulong Seed { get; set; } = 1;
        /// <summary>Quilting block or by-example cell side, mm; 0 chooses from the source's size.</summary>
        public double PatchMm { get; set; }
    }

    /// <summary>A point pulling a blend towards B: weight 1 at it, falling smoothly to 0 at RadiusMm;
    /// on the sample plane (origin at the centre, y up), mm.</summary>
    public sealed class Attractor
    {
        public Attractor(double xMm, double yMm, double radiusMm)
        {
            XMm = xMm;
            YMm = yMm;
            RadiusMm = radiusMm;
        }

        public double XMm { get; }
        public double YMm { get; }
        public double RadiusMm { get; }
    }

    /// <summary>B's weight is, of MaskPath, Attractors and T, the first one given (a mask and
    /// attractors together are refused).</summary>
    public sealed class BlendOptions
    {
        /// <summary>Weight of B everywhere, 0..1 (0: A, 1: B).</summary>
        public double T { get; set; } = 0.5;
        /// <summary>A grey image of B's weight per pixel (black A, white B), the common window's size.</summary>
        public string MaskPath { get; set; }
        public IList<Attractor> Attractors { get; set; } = new List<Attractor>();
        public BlendMethod Method { get; set; } = BlendMethod.Auto;
        /// <summary>Seed of the shared random phase (spectral blends).</summary>
        public ulong Seed { get; set; } = 1;
    }

    /// <summary>Targets of Texture.Match; null keeps the source's value.</summary>
    public sealed class MatchTargets
    {
        public double? SqUm { get; set; }
        public double? Ssk { get; set; }
        public double? Sku { get; set; }
        /// <summary>Slope of the log–log radial PSD (negative).</summary>
        public double? PsdSlope { get; set; }
        /// <summary>Lateral scale of the features (2: twice as large).</summary>
        public double Scale { get; set; } = 1.0;
        /// <summary>Stretch along the lay direction.</summary>
        public double Stretch { get; set; } = 1.0;
        /// <summary>Rotation of the features, degrees counter-clockwise.</summary>
        public double RotateDeg { get; set; }

        internal NativeMatchTargets ToNative()
        {
            var native = UnsafeNativeMethods.mt_match_targets_default();
            native.SqUm = SqUm ?? double.NaN;
            native.Ssk = Ssk ?? double.NaN;
            native.Sku = Sku ?? double.NaN;
            native.PsdSlope = PsdSlope ?? double.NaN;
            native.Scale = Scale;
            native.Stretch = Stretch;
            native.RotateDeg = RotateDeg;
            return native;
        }
    }

    public sealed partial class Texture
    {
        /// <summary>A seamless tile (periodic + smooth decomposition), cropped first to whole
        /// structural periods with wholePeriods; periodXMm/periodYMm are the periods found, mm
        /// (0 where the texture does not repeat).</summary>
        public Texture Tile(bool wholePeriods, out double periodXMm, out double periodYMm)
        {
            var options = UnsafeNativeMethods.mt_tile_options_default();
            options.WholePeriods = UnsafeNativeMethods.Flag(wholePeriods);
            MicroTextureException.Check(UnsafeNativeMethods.mt_remix_tile(Handle, ref options,
                out TextureHandle tile, out NativeTilePeriods periods));
            periodXMm = periods.XMm;
            periodYMm = periods.YMm;
            return Owned(tile);
        }

        /// <summary>A texture of options.WidthMm × options.HeightMm synthesised from this one at its
        /// pixel size, deterministic in options.Seed.</summary>
        public Texture Grow(GrowOptions options)
        {
            if (options == null)
            {
                throw new ArgumentNullException(nameof(options));
            }
            var native = UnsafeNativeMethods.mt_grow_options_default();
            native.WidthMm = options.WidthMm;
            native.HeightMm = options.HeightMm;
            native.Method = (uint)options.Method;
            native.Seed = options.Seed;
            native.PatchMm = options.PatchMm;
            MicroTextureException.Check(UnsafeNativeMethods.mt_remix_grow(Handle, ref native, out TextureHandle grown));
            return Owned(grown);
        }

        /// <summary>A blend of a (weight 0) and b (weight 1) of one pixel size on their common
        /// centred window; used is the method applied (spectral or histogram).</summary>
        public static Texture Blend(Texture a, Texture b, BlendOptions options, out BlendMethod used)
        {
            if (a == null || b == null || options == null)
            {
                throw new ArgumentNullException(a == null ? nameof(a) : b == null ? nameof(b) : nameof(options));
            }
            NativeAttractor[] attractors = (options.Attractors ?? new List<Attractor>())
                .Select(p => new NativeAttractor { XMm = p.XMm, YMm = p.YMm, RadiusMm = p.RadiusMm })
                .ToArray();
            var pinned = GCHandle.Alloc(attractors, GCHandleType.Pinned);
            try
            {
                using (var strings = new NativeStrings())
                {
                    var native = UnsafeNativeMethods.mt_blend_options_default();
                    native.T = options.T;
                    native.Mask = strings.Add(options.MaskPath);
                    native.Attractors = attractors.Length == 0 ? IntPtr.Zero : pinned.AddrOfPinnedObject();
                    native.AttractorCount = (UIntPtr)attractors.Length;
                    native.Method = (uint)options.Method;
                    native.Seed = options.Seed;
                    MicroTextureException.Check(UnsafeNativeMethods.mt_remix_blend(a.Handle, b.Handle, ref native,
                        out TextureHandle blended, out uint method));
                    used = (BlendMethod)method;
                    return Owned(blended);
                }
            }
            finally
            {
                pinned.Free();
            }
        }

        /// <summary>This texture steered to targets: the spectrum rescaled, stretched and rotated,
        /// then the heights remapped to the target Sq, Ssk, Sku and PSD slope (Analyze gives the
        /// achieved values).</summary>
        public Texture Match(MatchTargets targets)
        {
            var native = (targets ?? throw new ArgumentNullException(nameof(targets))).ToNative();
            MicroTextureException.Check(UnsafeNativeMethods.mt_remix_match(Handle, ref native, out TextureHandle matched));
            return Owned(matched);
        }
    }
}
