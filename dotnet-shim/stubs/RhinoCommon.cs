// Compile-only stub of exactly the RhinoCommon API that MicroTexture.Grasshopper uses, so mcs
// can type-check it where no NuGet is reachable. Never shipped; every body throws.
// Names, parameter order and types checked against PyPI rhino-stubs-typed 8.20.25157
// (Rhino/__init__.pyi, Rhino/Geometry/__init__.pyi, Rhino/Geometry/Collections/__init__.pyi).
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
}

namespace Rhino.Geometry
{
    public abstract class GeometryBase { }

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
    }
}

namespace Rhino.Geometry.Collections
{
    public class MeshVertexList
    {
        /// <summary>rhino-stubs-typed: Add(self, x: float, y: float, z: float) -> int.</summary>
        public int Add(double x, double y, double z) { throw null; }
    }

    public class MeshFaceList
    {
        /// <summary>rhino-stubs-typed: AddFace(self, vertex1: int, vertex2: int, vertex3: int) -> int.</summary>
        public int AddFace(int vertex1, int vertex2, int vertex3) { throw null; }
    }

    public class MeshTextureCoordinateList
    {
        /// <summary>rhino-stubs-typed: Add(self, s: float, t: float) -> int.</summary>
        public int Add(double s, double t) { throw null; }
    }

    public class MeshVertexColorList
    {
        /// <summary>rhino-stubs-typed: Add(self, red: int, green: int, blue: int) -> int.</summary>
        public int Add(int red, int green, int blue) { throw null; }
    }

    public class MeshVertexNormalList
    {
        /// <summary>rhino-stubs-typed: ComputeNormals(self) -> bool.</summary>
        public bool ComputeNormals() { throw null; }
    }
}
