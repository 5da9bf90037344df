// Compile-only stub of exactly the RhinoCommon API that MicroTexture.Grasshopper uses, so mcs
// can type-check it where no NuGet is reachable. Never shipped; every body throws.
// Names, parameter order and types checked against PyPI rhino-stubs-typed 8.20.25157
// (Rhino/__init__.pyi, Rhino/Geometry/__init__.pyi, Rhino/Geometry/Collections/__init__.pyi)
// and McNeel's RhinoCommon reference (developer.rhino3d.com/api/rhinocommon); "since" is the
// Rhino version that added a member (all are in Rhino 7 and 8).
using System;
using System.Collections.Generic;
using System.Drawing;

namespace Rhino
{
    /// <summary>rhino-stubs-typed: class UnitSystem(Enum), Millimeters = 2.</summary>
    public enum UnitSystem
    {
        None = 0,
        Millimeters = 2,
        Centimeters = 3,
        Meters = 4,
        Inches = 8,
        Feet = 9,
    }

    public static class RhinoMath
    {
        /// <summary>rhino-stubs-typed: UnitScale(from_: UnitSystem, to: UnitSystem) -> float.</summary>
        public static double UnitScale(UnitSystem from, UnitSystem to) { throw null; }
    }

    public sealed class RhinoDoc
    {
        /// <summary>rhino-stubs-typed: ActiveDoc(cls) -> RhinoDoc (static property).</summary>
        public static RhinoDoc ActiveDoc { get { throw null; } }

        /// <summary>rhino-stubs-typed: ModelUnitSystem(self) -> UnitSystem (property).</summary>
        public UnitSystem ModelUnitSystem { get { throw null; } set { } }
    }

    public static class RhinoApp
    {
        /// <summary>RhinoCommon: public static void InvokeOnUiThread(Delegate method, params
        /// object[] args), since 6.0.</summary>
        public static void InvokeOnUiThread(Delegate method, params object[] args) { }
    }
}

namespace Rhino.Geometry
{
    public abstract class GeometryBase
    {
        /// <summary>RhinoCommon: public bool Transform(Transform xform).</summary>
        public bool Transform(Transform xform) { throw null; }
    }

    /// <summary>RhinoCommon: struct Point3f(float x, float y, float z).</summary>
    public struct Point3f
    {
        public Point3f(float x, float y, float z) { throw null; }
    }

    /// <summary>RhinoCommon: struct Point2f(float x, float y).</summary>
    public struct Point2f
    {
        public Point2f(float x, float y) { throw null; }
    }

    /// <summary>RhinoCommon: struct MeshFace(int a, int b, int c), a triangle.</summary>
    public struct MeshFace
    {
        public MeshFace(int a, int b, int c) { throw null; }
    }

    /// <summary>RhinoCommon: struct Plane with static WorldXY and a ToString override;
    /// rhino-stubs-typed: ClosestParameter(self, testPoint: Point3d) -> tuple[bool, float, float]
    /// (C#: bool with out s, out t). RhinoCommon: public Plane(Point3d origin, Vector3d
    /// xDirection, Vector3d yDirection), since 5.0.</summary>
    public struct Plane
    {
        public Plane(Point3d origin, Vector3d xDirection, Vector3d yDirection) { throw null; }
        public static Plane WorldXY { get { throw null; } }
        public bool ClosestParameter(Point3d testPoint, out double s, out double t) { throw null; }
        public override string ToString() { throw null; }
    }

    /// <summary>rhino-stubs-typed: struct Point3d with properties X, Y, Z (float); RhinoCommon:
    /// public Point3d(double x, double y, double z), since 5.0.</summary>
    public struct Point3d
    {
        public Point3d(double x, double y, double z) { throw null; }
        public double X { get { throw null; } set { } }
        public double Y { get { throw null; } set { } }
        public double Z { get { throw null; } set { } }
    }

    /// <summary>RhinoCommon: struct Transform, static PlaneToPlane(Plane plane0, Plane plane1);
    /// static Transform Identity { get; }; double M00 … M33 { get; set; } (row, column), since 5.0.</summary>
    public struct Transform
    {
        public static Transform PlaneToPlane(Plane plane0, Plane plane1) { throw null; }
        public static Transform Identity { get { throw null; } }
        public double M00 { get { throw null; } set { } }
        public double M03 { get { throw null; } set { } }
        public double M11 { get { throw null; } set { } }
        public double M13 { get { throw null; } set { } }
    }

    /// <summary>RhinoCommon: public Vector3d(double x, double y, double z), since 5.0.</summary>
    public struct Vector3d
    {
        public Vector3d(double x, double y, double z) { throw null; }
    }

    /// <summary>RhinoCommon: public Interval(double t0, double t1), since 5.0.</summary>
    public struct Interval
    {
        public Interval(double t0, double t1) { throw null; }
    }

    /// <summary>RhinoCommon: public Circle(Plane plane, double radius), since 5.0.</summary>
    public struct Circle
    {
        public Circle(Plane plane, double radius) { throw null; }
    }

    /// <summary>RhinoCommon: public Cylinder(Circle baseCircle, double height), since 5.0.</summary>
    public struct Cylinder
    {
        public Cylinder(Circle baseCircle, double height) { throw null; }
    }

    /// <summary>RhinoCommon: public Sphere(Plane equatorialPlane, double radius), since 5.0.</summary>
    public struct Sphere
    {
        public Sphere(Plane equatorialPlane, double radius) { throw null; }
    }

    /// <summary>RhinoCommon (developer.rhino3d.com/api/rhinocommon/rhino.geometry.meshdisplacementinfo),
    /// since 6.0: public MeshDisplacementInfo(RenderTexture texture, TextureMapping mapping);
    /// public double Black { get; set; } "value considered lowest point in the displacement",
    /// White likewise; public double BlackMove { get; set; } "the amount of displacement for the
    /// black color in the texture", WhiteMove likewise; public int FaceLimit { get; set; }.</summary>
    public class MeshDisplacementInfo
    {
        public MeshDisplacementInfo(Render.RenderTexture texture, Render.TextureMapping mapping) { }
        public double Black { get { throw null; } set { } }
        public double White { get { throw null; } set { } }
        public double BlackMove { get { throw null; } set { } }
        public double WhiteMove { get { throw null; } set { } }
        public int FaceLimit { get { throw null; } set { } }
    }

    /// <summary>rhino-stubs-typed: class Mesh(GeometryBase) with __init__(self), properties
    /// Vertices, Faces, TextureCoordinates, VertexColors, Normals and Compact(self) -> bool.</summary>
    public class Mesh : GeometryBase
    {
        public Mesh() { }
        public Collections.MeshVertexList Vertices { get { throw null; } }
        public Collections.MeshFaceList Faces { get { throw null; } }
        public Collections.MeshTextureCoordinateList TextureCoordinates { get { throw null; } }
        public Collections.MeshVertexColorList VertexColors { get { throw null; } }
        public Collections.MeshVertexNormalList Normals { get { throw null; } }
        public bool Compact() { throw null; }
        /// <summary>RhinoCommon: public Mesh WithDisplacement(MeshDisplacementInfo displacement),
        /// since 6.0; throws InvalidOperationException when displacement fails.</summary>
        public Mesh WithDisplacement(MeshDisplacementInfo displacement) { throw null; }
    }
}

namespace Rhino.Geometry.Collections
{
    public class MeshVertexList
    {
        /// <summary>RhinoCommon: public void AddVertices(IEnumerable&lt;Point3f&gt; vertices), since 5.0.</summary>
        public void AddVertices(IEnumerable<Point3f> vertices) { }
        /// <summary>rhino-stubs-typed: Count (int), ToPoint3dArray(self) -> Iterable[Point3d] (C#: Point3d[]).</summary>
        public int Count { get { throw null; } }
        public Point3d[] ToPoint3dArray() { throw null; }
    }

    public class MeshFaceList
    {
        /// <summary>RhinoCommon: public int[] AddFaces(IEnumerable&lt;MeshFace&gt; faces), since 5.0.</summary>
        public int[] AddFaces(IEnumerable<MeshFace> faces) { throw null; }
        /// <summary>rhino-stubs-typed: ToIntArray(self, asTriangles: bool) -> Iterable[int] (C#: int[]; quads split).</summary>
        public int[] ToIntArray(bool asTriangles) { throw null; }
    }

    public class MeshTextureCoordinateList
    {
        /// <summary>RhinoCommon: public bool AddRange(Point2f[] textureCoordinates), since 5.0.</summary>
        public bool AddRange(Point2f[] textureCoordinates) { throw null; }
        /// <summary>rhino-stubs-typed: Count (int), ToFloatArray(self) -> Iterable[float] (C#: float[], u, v pairs).</summary>
        public int Count { get { throw null; } }
        public float[] ToFloatArray() { throw null; }
    }

    public class MeshVertexColorList
    {
        /// <summary>RhinoCommon: public bool AppendColors(Color[] colors), since 5.0.</summary>
        public bool AppendColors(Color[] colors) { throw null; }
    }

    public class MeshVertexNormalList
    {
        /// <summary>rhino-stubs-typed: ComputeNormals(self) -> bool.</summary>
        public bool ComputeNormals() { throw null; }
    }
}

namespace Rhino.DocObjects
{
    /// <summary>RhinoCommon: enum TextureType. PBR_Displacement's value is not checked: the
    /// components use the names only.</summary>
    public enum TextureType
    {
        None = 0,
        PBR_BaseColor = 1,
        Bump = 2,
        PBR_Displacement = 29,
    }

    /// <summary>RhinoCommon: class Texture, constructor Texture(), property string FileName.</summary>
    public class Texture
    {
        public string FileName { get { throw null; } set { } }
    }

    /// <summary>RhinoCommon: class Material, constructor Material(), property string Name,
    /// void ToPhysicallyBased() (since 7.0), property PhysicallyBasedMaterial PhysicallyBased.</summary>
    public class Material
    {
        public string Name { get { throw null; } set { } }
        public void ToPhysicallyBased() { }
        public PhysicallyBasedMaterial PhysicallyBased { get { throw null; } }
    }

    /// <summary>RhinoCommon: bool SetTexture(Texture texture, TextureType which), since 7.0.</summary>
    public class PhysicallyBasedMaterial
    {
        public bool SetTexture(Texture texture, TextureType which) { throw null; }
    }
}

namespace Rhino.Render
{
    /// <summary>RhinoCommon: static RenderMaterial FromMaterial(Material material, RhinoDoc doc),
    /// since 7.1: a Physically Based material when the material is.</summary>
    public abstract class RenderMaterial
    {
        public static RenderMaterial FromMaterial(DocObjects.Material material, RhinoDoc doc) { throw null; }
    }

    /// <summary>RhinoCommon: public static RenderTexture NewBitmapTexture(SimulatedTexture
    /// texture, RhinoDoc doc), since 6.4: "constructs a new basic texture from a SimulatedTexture".</summary>
    public abstract class RenderTexture
    {
        public static RenderTexture NewBitmapTexture(SimulatedTexture texture, RhinoDoc doc) { throw null; }
    }

    /// <summary>RhinoCommon: public SimulatedTexture(RhinoDoc doc), since 7.6; public string
    /// Filename { get; set; }, since 5.1.</summary>
    public class SimulatedTexture
    {
        public SimulatedTexture(RhinoDoc doc) { }
        public string Filename { get { throw null; } set { } }
    }

    /// <summary>RhinoCommon, since 5.0: static CreatePlaneMapping(Plane plane, Interval dx,
    /// Interval dy, Interval dz), CreateBoxMapping(Plane plane, Interval dx, Interval dy, Interval
    /// dz, bool capped), CreateCylinderMapping(Cylinder cylinder, bool capped),
    /// CreateSphereMapping(Sphere sphere), CreateSurfaceParameterMapping(); Transform
    /// UvwTransform { get; set; } (since 5.10) "applied to mapping coordinate (u,v,w) to convert
    /// it into a texture coordinate".</summary>
    public class TextureMapping
    {
        public static TextureMapping CreatePlaneMapping(Geometry.Plane plane, Geometry.Interval dx, Geometry.Interval dy,
            Geometry.Interval dz) { throw null; }
        public static TextureMapping CreateBoxMapping(Geometry.Plane plane, Geometry.Interval dx, Geometry.Interval dy,
            Geometry.Interval dz, bool capped) { throw null; }
        public static TextureMapping CreateCylinderMapping(Geometry.Cylinder cylinder, bool capped) { throw null; }
        public static TextureMapping CreateSphereMapping(Geometry.Sphere sphere) { throw null; }
        public static TextureMapping CreateSurfaceParameterMapping() { throw null; }
        public Geometry.Transform UvwTransform { get { throw null; } set { } }
    }
}

namespace Rhino.Display
{
    /// <summary>RhinoCommon: constructor DisplayMaterial(); bool SetBitmapTexture(string
    /// filename, bool front) and SetBumpTexture(string filename, bool front).</summary>
    public class DisplayMaterial
    {
        public bool SetBitmapTexture(string filename, bool front) { throw null; }
        public bool SetBumpTexture(string filename, bool front) { throw null; }
    }
}
