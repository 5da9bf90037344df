// Materials and textures (Rhino.DocObjects, Rhino.Render, Rhino.Display) as far as
// MicroTexture.Grasshopper uses them, simulated: a material remembers which file is in which
// texture slot, a render material is a snapshot of its material's slots, and every disposable
// object counts itself while it is alive (Disposables.Live), so the tests see what is left
// undisposed. RDK objects must be made on the UI thread (RhinoApp.RequireUiThread).
using System;
using System.Collections.Generic;
using System.Threading;
using SdkSimulation.RhinoCommon;

namespace SdkSimulation.RhinoCommon
{
    /// <summary>The simulated SDK's IDisposable objects alive now, by type name.</summary>
    internal static class Disposables
    {
        private static readonly Dictionary<string, int> live = new Dictionary<string, int>();

        internal static void Made(object o) => Change(o, +1);
        internal static void Disposed(object o) => Change(o, -1);

        private static void Change(object o, int by)
        {
            lock (live)
            {
                Type type = o.GetType();
                string name = type.Name == "Simulated" ? type.BaseType.Name : type.Name;
                live.TryGetValue(name, out int n);
                live[name] = n + by;
            }
        }

        internal static int Live(string typeName)
        {
            lock (live)
            {
                live.TryGetValue(typeName, out int n);
                return n;
            }
        }
    }
}

namespace Rhino.DocObjects
{
    /// <summary>RhinoCommon, since 5.6. The names are the reference's; the values of PBR_Specular
    /// (14) and PBR_Roughness (16) are its, that of PBR_Displacement is not checked (a build against the real SDK takes
    /// the real values).</summary>
    [Since("5.6", Docs.RhinoCommon73)]
    public enum TextureType
    {
        None = 0,
        Diffuse = 1,
        PBR_BaseColor = 1,
        /// <summary>"bump map": the Bump / Normal slot of a physically based material.</summary>
        Bump = 2,
        Opacity = 3,
        /// <summary>"specular (greyscale)": Blender's convention, 0.5 at F₀ 0.04.</summary>
        PBR_Specular = 14,
        PBR_Roughness = 16,
        PBR_Displacement = 29,
    }

    [Since("5.0", Docs.RhinoCommon)]
    public class Texture : IDisposable
    {
        private bool disposed;

        [Since("5.0", Docs.RhinoCommon)]
        public Texture()
        {
            Disposables.Made(this);
        }

        [Since("5.0", Docs.RhinoCommon)]
        public string FileName { get; set; }

        [Since("5.0", Docs.RhinoCommon)]
        public void Dispose()
        {
            if (!disposed)
            {
                disposed = true;
                Disposables.Disposed(this);
            }
        }
    }

    [Since("5.0", Docs.RhinoCommon)]
    public class Material : IDisposable
    {
        private bool disposed;

        [Since("5.0", Docs.RhinoCommon)]
        public Material()
        {
            Disposables.Made(this);
        }

        [Since("5.0", Docs.RhinoCommon)]
        public string Name { get; set; }

        internal bool IsPhysicallyBased { get; private set; }

        [Since("7.0", Docs.RhinoCommon73)]
        public void ToPhysicallyBased()
        {
            IsPhysicallyBased = true;
        }

        [Since("7.0", Docs.RhinoCommon73)]
        public PhysicallyBasedMaterial PhysicallyBased => IsPhysicallyBased ? (physicallyBased ?? (physicallyBased = new PhysicallyBasedMaterial())) : null;

        private PhysicallyBasedMaterial physicallyBased;

        [Since("5.0", Docs.RhinoCommon)]
        public void Dispose()
        {
            if (!disposed)
            {
                disposed = true;
                Disposables.Disposed(this);
            }
        }
    }

    [Since("7.0", Docs.RhinoCommon73)]
    public class PhysicallyBasedMaterial
    {
        internal PhysicallyBasedMaterial() { }

        internal readonly Dictionary<TextureType, string> Slots = new Dictionary<TextureType, string>();

        /// <summary>"Set the texture that corresponds with the specified texture type for this material."</summary>
        [Since("7.0", Docs.RhinoCommon73)]
        public bool SetTexture(Texture texture, TextureType which)
        {
            if (texture?.FileName == null)
            {
                return false;
            }
            Slots[which] = texture.FileName;
            return true;
        }
    }
}

namespace Rhino.Render
{
    /// <summary>RenderContent is IDisposable; so are its RenderMaterial and RenderTexture.</summary>
    [Since("5.1", Docs.RhinoCommon)]
    public abstract class RenderContent : IDisposable
    {
        internal RenderContent()
        {
            RhinoApp.RequireUiThread(GetType().Name);
            Disposables.Made(this);
        }

        internal bool IsDisposed { get; private set; }

        [Since("5.1", Docs.RhinoCommon)]
        public void Dispose()
        {
            if (!IsDisposed)
            {
                IsDisposed = true;
                Disposables.Disposed(this);
            }
        }
    }

    [Since("5.1", Docs.RhinoCommon)]
    public abstract class RenderMaterial : RenderContent
    {
        internal RenderMaterial() { }

        internal string Name;
        internal bool IsPhysicallyBased;
        internal Dictionary<DocObjects.TextureType, string> Slots;

        private sealed class Simulated : RenderMaterial { }

        /// <summary>"Constructs a new material from a Material": physically based when the
        /// material is (since 7.1). The self-test build marks it newer than the 7.x the net48
        /// build references, so that sdk-check must fail it (SdkCheckTests.cs).</summary>
#if SDK_CHECK_SELF_TEST
        [Since("7.4", "self-test: marked newer than the net48 build's SDK")]
#else
        [Since("7.1", Docs.RhinoCommon)]
#endif
        public static RenderMaterial FromMaterial(DocObjects.Material material, RhinoDoc doc)
        {
            return new Simulated
            {
                Name = material?.Name,
                IsPhysicallyBased = material != null && material.IsPhysicallyBased,
                Slots = material?.PhysicallyBased == null
                    ? new Dictionary<DocObjects.TextureType, string>()
                    : new Dictionary<DocObjects.TextureType, string>(material.PhysicallyBased.Slots),
            };
        }
    }

    [Since("5.1", Docs.RhinoCommon)]
    public abstract class RenderTexture : RenderContent
    {
        internal RenderTexture() { }

        internal string Filename;

        private sealed class Simulated : RenderTexture { }

        /// <summary>"Constructs a new basic texture from a SimulatedTexture" (since 6.4).</summary>
        [Since("6.4", Docs.RhinoCommon)]
        public static RenderTexture NewBitmapTexture(SimulatedTexture texture, RhinoDoc doc)
        {
            return new Simulated { Filename = texture.Filename };
        }
    }

    [Since("5.1", Docs.RhinoCommon)]
    public class SimulatedTexture : IDisposable
    {
        private bool disposed;

        /// <summary>Since 5.1; obsolete from 7.6 (use SimulatedTexture(RhinoDoc)).</summary>
        [Since("5.1", Docs.RhinoCommon, Deprecated = "7.6")]
        public SimulatedTexture()
        {
            Disposables.Made(this);
        }

        [Since("7.6", Docs.RhinoCommon)]
        public SimulatedTexture(RhinoDoc doc)
        {
            Disposables.Made(this);
        }

        [Since("5.1", Docs.RhinoCommon)]
        public string Filename { get; set; }

        [Since("5.1", Docs.RhinoCommon)]
        public void Dispose()
        {
            if (!disposed)
            {
                disposed = true;
                Disposables.Disposed(this);
            }
        }
    }

    [Since("5.0", Docs.RhinoCommon)]
    public class TextureMapping
    {
        internal TextureMapping() { }

        internal string Kind;
        internal object[] Parameters;

        private static TextureMapping Make(string kind, params object[] parameters)
        {
            return new TextureMapping { Kind = kind, Parameters = parameters };
        }

        [Since("5.0", Docs.RhinoCommon)]
        public static TextureMapping CreatePlaneMapping(Geometry.Plane plane, Geometry.Interval dx, Geometry.Interval dy,
            Geometry.Interval dz) => Make("plane", plane, dx, dy, dz);

        [Since("5.0", Docs.RhinoCommon)]
        public static TextureMapping CreateBoxMapping(Geometry.Plane plane, Geometry.Interval dx, Geometry.Interval dy,
            Geometry.Interval dz, bool capped) => Make("box", plane, dx, dy, dz, capped);

        [Since("5.0", Docs.RhinoCommon)]
        public static TextureMapping CreateCylinderMapping(Geometry.Cylinder cylinder, bool capped) =>
            Make("cylinder", cylinder, capped);

        [Since("5.0", Docs.RhinoCommon)]
        public static TextureMapping CreateSphereMapping(Geometry.Sphere sphere) => Make("sphere", sphere);

        [Since("5.0", Docs.RhinoCommon)]
        public static TextureMapping CreateSurfaceParameterMapping() => Make("surface");

        /// <summary>"Applied to mapping coordinate (u,v,w) to convert it into a texture coordinate" (since 5.10).</summary>
        [Since("5.10", Docs.RhinoCommon)]
        public Geometry.Transform UvwTransform { get; set; } = Geometry.Transform.Identity;
    }
}

namespace Rhino.Display
{
    /// <summary>A display (viewport) material: a bitmap texture and a bump texture, as files.</summary>
    [Since("5.0", Docs.RhinoCommon)]
    public class DisplayMaterial : IDisposable
    {
        private bool disposed;

        [Since("5.0", Docs.RhinoCommon)]
        public DisplayMaterial()
        {
            Disposables.Made(this);
        }

        internal string BitmapTexture, BumpTexture;

        [Since("5.0", Docs.RhinoCommon)]
        public bool SetBitmapTexture(string filename, bool front)
        {
            BitmapTexture = filename;
            return true;
        }

        [Since("5.0", Docs.RhinoCommon)]
        public bool SetBumpTexture(string filename, bool front)
        {
            BumpTexture = filename;
            return true;
        }

        [Since("5.0", Docs.RhinoCommon)]
        public void Dispose()
        {
            if (!disposed)
            {
                disposed = true;
                Disposables.Disposed(this);
            }
        }
    }
}
