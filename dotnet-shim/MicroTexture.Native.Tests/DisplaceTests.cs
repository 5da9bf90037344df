// Displacement through the wrapper against the CLI's: `microtexture displace samples/designs/box.stl
// --mapping box` (run by test-mono.sh) and Texture.Displace on the same STL's triangles, read here,
// give the same triangles bit for bit; the result is closed; misuse is named. The render-time form
// of the same request maps the box's own centre and extents and moves black and white by the
// tile's height range × the exaggeration.
using System;
using System.Collections.Generic;
using System.IO;
using NUnit.Framework;

namespace MicroTexture.Native.Tests
{
    [TestFixture]
    public class DisplaceTests
    {
        /// <summary>The corners of a binary STL's triangles, 9 floats each.</summary>
        private static float[] StlCorners(string path)
        {
            byte[] bytes = File.ReadAllBytes(path);
            int count = BitConverter.ToInt32(bytes, 80);
            Assert.AreEqual(84 + 50 * count, bytes.Length, path + " is a binary STL");
            var corners = new float[9 * count];
            for (int t = 0; t < count; ++t)
            {
                for (int k = 0; k < 9; ++k)
                {
                    // Each record: normal (3 floats), three corners (9 floats), 2 attribute bytes.
                    corners[9 * t + k] = BitConverter.ToSingle(bytes, 84 + 50 * t + 12 + 4 * k);
                }
            }
            return corners;
        }

        private static Design Box()
        {
            float[] corners = StlCorners(Path.Combine(TestData.Designs, "box.stl"));
            var design = new Design { Positions = new double[corners.Length], Triangles = new int[corners.Length / 3] };
            for (int i = 0; i < corners.Length; ++i)
            {
                design.Positions[i] = corners[i];
            }
            for (int i = 0; i < design.Triangles.Length; ++i)
            {
                design.Triangles[i] = i;
            }
            return design;
        }

        private static DisplaceOptions BoxOptions() => new DisplaceOptions
        {
            Mapping = DisplaceMapping.Box,
            TileWidthMm = 5,
            ReliefExaggeration = 10,
            MaxFaces = 50000,
        };

        [Test]
        public void TheRenderTimeBoxMappingIsCentredOnTheBoxAndMovesBlackAndWhiteByTheTilesRange()
        {
            Design box = Box();
            var lo = new[] { double.MaxValue, double.MaxValue, double.MaxValue };
            var hi = new[] { double.MinValue, double.MinValue, double.MinValue };
            for (int i = 0; i < box.Positions.Length; ++i)
            {
                lo[i % 3] = Math.Min(lo[i % 3], box.Positions[i]);
                hi[i % 3] = Math.Max(hi[i % 3], box.Positions[i]);
            }
            using (var texture = Texture.Open(TestData.CliOutput))
            using (RenderDisplacement render = texture.DisplaceAtRenderTime(box, BoxOptions()))
            {
                Assert.AreEqual(DisplaceMapping.Box, render.Mapping);
                for (int k = 0; k < 3; ++k)
                {
                    Assert.AreEqual(0.5 * (lo[k] + hi[k]), render.OriginMm[k], 1e-6, "the box's centre, axis " + k);
                }
                CollectionAssert.AreEqual(new[] { 1.0, 0.0, 0.0 }, render.XAxis);
                CollectionAssert.AreEqual(new[] { 0.0, 1.0, 0.0 }, render.YAxis);
                // One 5 mm tile per interval, its height by the texture's aspect ratio.
                double height = 5.0 * texture.Height / texture.Width;
                CollectionAssert.AreEqual(new[] { -2.5, 2.5 }, render.XIntervalMm);
                CollectionAssert.AreEqual(new[] { -2.5, 2.5 }, render.YIntervalMm);
                Assert.AreEqual(-0.5 * height, render.ZIntervalMm[0], 1e-12);
                Assert.AreEqual(0.5 * height, render.ZIntervalMm[1], 1e-12);
                Assert.AreEqual(texture.Width != texture.Height, !render.Exact, "a tile that is not square is squeezed on top");
                CollectionAssert.AreEqual(new[] { 1.0, 1.0 }, render.Repeat);
                CollectionAssert.AreEqual(new[] { 0.0, 0.0 }, render.Offset);
                Assert.AreEqual(texture.Width, render.Tile.Width);
                float[] tile = render.Tile.CopyHeightMm();
                float min = float.MaxValue, max = float.MinValue;
                foreach (float z in tile)
                {
                    min = Math.Min(min, z);
                    max = Math.Max(max, z);
                }
                Assert.AreEqual(10.0 * min, render.BlackMm, 1e-12);
                Assert.AreEqual(10.0 * max, render.WhiteMm, 1e-12);
                Assert.AreEqual(min, render.Tile.HeightMinMm, 0.0, "height.png's black is the tile's lowest height");
                var uv = BoxOptions();
                uv.Mapping = DisplaceMapping.Uv;
                var error = Assert.Throws<MicroTextureException>(() => texture.DisplaceAtRenderTime(box, uv).Dispose());
                StringAssert.Contains("uv needs texture coordinates", error.Message);
            }
        }

        [Test]
        public void ABoxIsDisplacedAsTheCliDisplacesItAndStaysClosed()
        {
            using (var texture = Texture.Open(TestData.CliOutput))
            {
                MeshData mesh = texture.Displace(Box(), BoxOptions(), out DisplaceReport report);
                Assert.AreEqual(0, mesh.Uvs.Length);
                Assert.AreEqual(0, mesh.Colors.Length);
                Assert.Greater(mesh.TriangleCount, 1000);
                Assert.LessOrEqual(mesh.TriangleCount, 50000);
                Assert.Greater(report.OffsetMaxMm, report.OffsetMinMm);
                float[] cli = StlCorners(Path.Combine(TestData.Remix, "box-displaced.stl"));
                Assert.AreEqual(9 * mesh.TriangleCount, cli.Length);
                for (int t = 0; t < mesh.TriangleCount; ++t)
                {
                    for (int corner = 0; corner < 3; ++corner)
                    {
                        int v = mesh.Triangles[3 * t + corner];
                        for (int k = 0; k < 3; ++k)
                        {
                            Assert.AreEqual(cli[9 * t + 3 * corner + k], mesh.VerticesMm[3 * v + k], "triangle " + t);
                        }
                    }
                }
                // Closed and oriented: every directed edge once, its reverse once.
                var edges = new HashSet<long>();
                for (int t = 0; t < mesh.TriangleCount; ++t)
                {
                    for (int k = 0; k < 3; ++k)
                    {
                        long a = mesh.Triangles[3 * t + k], b = mesh.Triangles[3 * t + (k + 1) % 3];
                        Assert.IsTrue(edges.Add(a * mesh.VertexCount + b), "directed edge used twice");
                    }
                }
                foreach (long edge in edges)
                {
                    Assert.IsTrue(edges.Contains(edge % mesh.VertexCount * mesh.VertexCount + edge / mesh.VertexCount), "open edge");
                }
            }
        }

        [Test]
        public void MisuseIsNamedAndCancellingStops()
        {
            using (var texture = Texture.Open(TestData.CliOutput))
            {
                var options = BoxOptions();
                options.TileWidthMm = 0;
                var error = Assert.Throws<MicroTextureException>(() => texture.Displace(Box(), options, out DisplaceReport _));
                Assert.AreEqual(Status.Parameter, error.Status);
                StringAssert.Contains("`options.tile_width_mm`", error.Message);
                options = BoxOptions();
                options.Mapping = DisplaceMapping.Uv;
                error = Assert.Throws<MicroTextureException>(() => texture.Displace(Box(), options, out DisplaceReport _));
                StringAssert.Contains("uv needs texture coordinates", error.Message);
                Assert.Throws<ArgumentException>(() => texture.Displace(new Design { Positions = new double[4], Triangles = new int[3] }, BoxOptions(), out DisplaceReport _));
                using (var cancel = new System.Threading.CancellationTokenSource())
                {
                    cancel.Cancel();
                    error = Assert.Throws<MicroTextureException>(() => texture.Displace(Box(), BoxOptions(), out DisplaceReport _, null, cancel.Token));
                    Assert.AreEqual(Status.Cancelled, error.Status);
                }
            }
        }
    }
}
