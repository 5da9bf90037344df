using MicroTexture.Native;
using Rhino.Geometry;

namespace MicroTexture.Grasshopper
{
    internal static class MeshConversion
    {
        /// <summary>A Rhino mesh of mesh, its vertices scaled from mm into model units.</summary>
        internal static Mesh ToRhino(MeshData mesh, double modelUnitsPerMm)
        {
            var rhino = new Mesh();
            for (int v = 0; v < mesh.VertexCount; ++v)
            {
                rhino.Vertices.Add(mesh.VerticesMm[3 * v] * modelUnitsPerMm, mesh.VerticesMm[3 * v + 1] * modelUnitsPerMm,
                    mesh.VerticesMm[3 * v + 2] * modelUnitsPerMm);
                rhino.TextureCoordinates.Add(mesh.Uvs[2 * v], mesh.Uvs[2 * v + 1]);
                rhino.VertexColors.Add(mesh.Colors[3 * v], mesh.Colors[3 * v + 1], mesh.Colors[3 * v + 2]);
            }
            for (int t = 0; t < mesh.TriangleCount; ++t)
            {
                rhino.Faces.AddFace(mesh.Triangles[3 * t], mesh.Triangles[3 * t + 1], mesh.Triangles[3 * t + 2]);
            }
            rhino.Normals.ComputeNormals();
            rhino.Compact();
            return rhino;
        }
    }
}
