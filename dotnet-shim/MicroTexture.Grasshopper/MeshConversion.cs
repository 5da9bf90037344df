using System.Drawing;
using MicroTexture.Native;
using Rhino.Geometry;

namespace MicroTexture.Grasshopper
{
    internal static class MeshConversion
    {
        /// <summary>A Rhino mesh of mesh, its vertices scaled from mm into model units and placed
        /// on plane (the scan's x right, y up, z toward the camera → the plane's x, y, normal),
        /// with its UVs and colours where it has them. Built with the bulk list calls, so it may
        /// run off the UI thread in one pass.</summary>
        internal static Mesh ToRhino(MeshData mesh, double modelUnitsPerMm, Plane plane)
        {
            int vertices = mesh.VertexCount, triangles = mesh.TriangleCount;
            var points = new Point3f[vertices];
            var uvs = new Point2f[vertices];
            var colors = new Color[vertices];
            float scale = (float)modelUnitsPerMm;
            for (int v = 0; v < vertices; ++v)
            {
                points[v] = new Point3f(mesh.VerticesMm[3 * v] * scale, mesh.VerticesMm[3 * v + 1] * scale,
                    mesh.VerticesMm[3 * v + 2] * scale);
                if (mesh.Uvs.Length > 0)
                {
                    uvs[v] = new Point2f(mesh.Uvs[2 * v], mesh.Uvs[2 * v + 1]);
                }
                if (mesh.Colors.Length > 0)
                {
                    colors[v] = Color.FromArgb(mesh.Colors[3 * v], mesh.Colors[3 * v + 1], mesh.Colors[3 * v + 2]);
                }
            }
            var faces = new MeshFace[triangles];
            for (int t = 0; t < triangles; ++t)
            {
                faces[t] = new MeshFace(mesh.Triangles[3 * t], mesh.Triangles[3 * t + 1], mesh.Triangles[3 * t + 2]);
            }
            var rhino = new Mesh();
            rhino.Vertices.AddVertices(points);
            rhino.Faces.AddFaces(faces);
            if (mesh.Uvs.Length > 0)
            {
                rhino.TextureCoordinates.AddRange(uvs);
            }
            if (mesh.Colors.Length > 0)
            {
                rhino.VertexColors.AppendColors(colors);
            }
            rhino.Normals.ComputeNormals();
            rhino.Transform(Transform.PlaneToPlane(Plane.WorldXY, plane));
            rhino.Compact();
            return rhino;
        }
    }
}
