// The pieces of definitions the tests wire: the shipped sample's reconstruction, a box design, the
// rendered calibration captures, copies of the CLI's material library; and the measurements the
// tests print (test-mono.sh shows them after the summary).
using System;
using System.Collections.Generic;
using System.IO;
using System.Linq;
using Grasshopper.Kernel;
using Grasshopper.Kernel.Special;
using MicroTexture.Grasshopper.Components;
using MicroTexture.Native;
using MicroTexture.Native.Tests;
using NUnit.Framework;
using Rhino.Geometry;

namespace MicroTexture.Grasshopper.Tests
{
    internal static class Definitions
    {
        /// <summary>A Reconstruct of the shipped sample writing into output (its own folder: the
        /// per-user cache is not the tests').</summary>
        internal static ReconstructComponent Reconstruct(Canvas canvas, string output)
        {
            ReconstructComponent reconstruct = canvas.Add(new ReconstructComponent());
            Canvas.Set(reconstruct, 0, TestData.Sample);
            Canvas.Set(reconstruct, 2, output);
            return reconstruct;
        }

        /// <summary>A Reconstruct of the shipped sample that fits the reflectance, writing into
        /// output.</summary>
        internal static ReconstructComponent ReconstructWithReflectance(Canvas canvas, string output)
        {
            ReconstructComponent reconstruct = Reconstruct(canvas, output);
            Canvas.Set(reconstruct, 14, true);
            return reconstruct;
        }

        /// <summary>The scan Reconstruct made (after a settled solution).</summary>
        internal static ScanGoo ScanOf(ReconstructComponent reconstruct)
        {
            ScanGoo scan = Canvas.Value<ScanGoo>(reconstruct, 0);
            Assert.IsNotNull(scan, "Reconstruct made no scan: " + Canvas.Messages(reconstruct));
            return scan;
        }

        /// <summary>A closed box of side mm, centred on the origin, as Rhino meshes it (12 triangles
        /// facing out).</summary>
        internal static Mesh Box(double side)
        {
            double h = side / 2;
            var mesh = new Mesh();
            var corners = new List<Point3f>();
            for (int k = 0; k < 8; ++k)
            {
                corners.Add(new Point3f((float)((k & 1) == 0 ? -h : h), (float)((k & 2) == 0 ? -h : h), (float)((k & 4) == 0 ? -h : h)));
            }
            mesh.Vertices.AddVertices(corners);
            int[][] quads = { new[] { 0, 2, 3, 1 }, new[] { 4, 5, 7, 6 }, new[] { 0, 1, 5, 4 }, new[] { 2, 6, 7, 3 }, new[] { 0, 4, 6, 2 }, new[] { 1, 3, 7, 5 } };
            mesh.Faces.AddFaces(quads.SelectMany(q => new[] { new MeshFace(q[0], q[1], q[2]), new MeshFace(q[0], q[2], q[3]) }));
            mesh.Normals.ComputeNormals();
            return mesh;
        }

        /// <summary>A Scan Sample of a simulated device (320 × 240) looking at surface, scanning into
        /// capture and reconstructing into maps when press is pressed.</summary>
        internal static ScanSampleComponent ScanSample(Canvas canvas, string surface, string capture, string maps, out GH_ButtonObject press)
        {
            ScanSampleComponent scan = canvas.Add(new ScanSampleComponent());
            press = canvas.Button();
            Canvas.Wire(press, scan, 0);
            Canvas.Set(scan, 1, Path.Combine(TestData.Sample, "..", "profiles", "ring.json"));
            if (capture != null)
            {
                Canvas.Set(scan, 2, capture);
            }
            Canvas.Set(scan, 3, maps);
            Canvas.Set(scan, 6, surface);
            Canvas.Set(scan, 9, "320x240");
            return scan;
        }

        /// <summary>component fed by a Reconstruct of the shipped sample into maps (at its input 0),
        /// solved and settled.</summary>
        internal static T Fed<T>(Canvas canvas, string maps, T component, out ReconstructComponent reconstruct) where T : GH_Component
        {
            reconstruct = Reconstruct(canvas, maps);
            canvas.Add(component);
            Canvas.Wire(reconstruct, 0, component, 0);
            canvas.Solve();
            canvas.Settle();
            return component;
        }

        internal static string Calibration(string name) => Path.Combine(TestData.Calibration, name);

        /// <summary>A copy of the CLI's library (cli.mtlib and its write-ahead log, if any) in folder.</summary>
        internal static string LibraryCopy(string folder)
        {
            string source = Path.Combine(TestData.Library, "cli.mtlib"), copy = Path.Combine(folder, "cli-" + Guid.NewGuid().ToString("N") + ".mtlib");
            File.Copy(source, copy);
            foreach (string suffix in new[] { "-wal", "-shm" })
            {
                if (File.Exists(source + suffix))
                {
                    File.Copy(source + suffix, copy + suffix);
                }
            }
            // Opened once, as after the CLI wrote it: the write-ahead log checkpointed, the file as
            // the components will see it from then on (their key is its stamp).
            MaterialLibrary.Open(copy).Dispose();
            return copy;
        }

        /// <summary>The smallest x of the mesh's vertices (model units): where a preview lies.</summary>
        internal static double MinX(Mesh mesh) => mesh.Vertices.ToPoint3dArray().Min(p => p.X);

        internal static Plane PlaneAt(double x) => new Plane(new Point3d(x, 0, 0), new Vector3d(1, 0, 0), new Vector3d(0, 1, 0));

        internal static IBackgroundWork Work(GH_Component component) => (IBackgroundWork)component;

        /// <summary>A measurement the report shows: printed, and appended to $MT_MEASUREMENTS.</summary>
        internal static void Measured(string line)
        {
            Console.WriteLine(line);
            string file = Environment.GetEnvironmentVariable("MT_MEASUREMENTS");
            if (!string.IsNullOrEmpty(file))
            {
                lock (typeof(Definitions))
                {
                    File.AppendAllText(file, line + Environment.NewLine);
                }
            }
        }

        internal static string Mb(long bytes) => (bytes / 1048576.0).ToString("0.0", System.Globalization.CultureInfo.InvariantCulture) + " MB";
    }
}
