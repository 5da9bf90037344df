// NUnit 2.6 tests of MicroTexture.Native against the real libmicrotexture. The environment
// names the shipped sample (MT_SAMPLE) and the folder where the CLI reconstructed it
// (MT_CLI_OUTPUT); dotnet-shim/test-mono.sh sets both.
using System;
using System.IO;
using System.Linq;
using System.Threading;
using MicroTexture.Native;
using NUnit.Framework;

namespace MicroTexture.Native.Tests
{
    [TestFixture]
    public class NativeTests
    {
        private static string Sample => TestData.Sample;
        private static string CliOutput => TestData.CliOutput;

        [Test]
        public void HeightEqualsTheClisHeightTiff()
        {
            float[] cli = BaselineTiff.ReadFloat32(Path.Combine(CliOutput, "height.tiff"), out int width, out int height);
            using (var capture = Capture.Open(Sample))
            using (var reconstruction = capture.Reconstruct())
            {
                Assert.AreEqual(width, reconstruction.Texture.Width);
                Assert.AreEqual(height, reconstruction.Texture.Height);
                float[] heights = reconstruction.Texture.CopyHeightMm();
                Assert.AreEqual(cli.Length, heights.Length);
                int differing = Enumerable.Range(0, cli.Length)
                    .Count(i => BitConverter.ToInt32(BitConverter.GetBytes(cli[i]), 0)
                                != BitConverter.ToInt32(BitConverter.GetBytes(heights[i]), 0));
                Assert.AreEqual(0, differing, "heights differing from the CLI's height.tiff");
                Assert.AreEqual(cli.Min(), reconstruction.Texture.HeightMinMm, 0.0);
                Assert.AreEqual(cli.Max(), reconstruction.Texture.HeightMaxMm, 0.0);
            }
        }

        [Test]
        public void ADeviceProfileDescribesTheSameImages()
        {
            string profile = TestData.ScratchPath() + ".json";
            try
            {
                File.WriteAllText(profile, File.ReadAllText(Path.Combine(Sample, "capture.json"))
                    .Replace("microtexture-capture/1", "microtexture-profile/1"));
                using (var viaManifest = Capture.Open(Sample))
                using (var viaProfile = Capture.OpenWithProfile(Sample, profile))
                using (var expected = viaManifest.Reconstruct())
                using (var actual = viaProfile.Reconstruct())
                {
                    CollectionAssert.AreEqual(expected.Texture.CopyHeightMm(), actual.Texture.CopyHeightMm());
                }
            }
            finally
            {
                File.Delete(profile);
            }
        }

        [Test]
        public void ASimulatedScanGivesACaptureThatReconstructs()
        {
            string scratch = TestData.ScratchPath();
            Directory.CreateDirectory(scratch);
            try
            {
                string profile = Path.Combine(scratch, "profile.json");
                File.WriteAllText(profile, File.ReadAllText(Path.Combine(Sample, "capture.json"))
                    .Replace("microtexture-capture/1", "microtexture-profile/1"));
                var options = new ScanOptions { SimulateSurface = "twill", SimulatedWidth = 160, SimulatedHeight = 120 };
                int progressCalls = 0;
                string folder = Path.Combine(scratch, "scan");
                using (var capture = Capture.Scan(profile, folder, options, (fraction, stage) => progressCalls++))
                using (var reconstruction = capture.Reconstruct())
                {
                    Assert.AreEqual(8, capture.ImageCount);
                    Assert.AreEqual(160, reconstruction.Texture.Width);
                    Assert.AreEqual(160 * 120, reconstruction.Texture.CopyHeightMm().Length);
                    Assert.Greater(reconstruction.Texture.HeightMaxMm, reconstruction.Texture.HeightMinMm);
                }
                Assert.AreEqual(9, progressCalls, "one call per image and one when done");
                Assert.IsTrue(File.Exists(Path.Combine(folder, "capture.json")));

                // Errors carry the library's message; a failed scan leaves no folder.
                options.SimulateSurface = "felt";
                string failed = Path.Combine(scratch, "failed");
                var error = Assert.Throws<MicroTextureException>(() => Capture.Scan(profile, failed, options));
                Assert.AreEqual(Status.Parameter, error.Status);
                StringAssert.Contains("unknown surface `felt`", error.Message);
                Assert.IsFalse(Directory.Exists(failed));
                var cancelled = new CancellationTokenSource();
                cancelled.Cancel();
                options.SimulateSurface = "twill";
                error = Assert.Throws<MicroTextureException>(
                    () => Capture.Scan(profile, failed, options, null, cancelled.Token));
                Assert.AreEqual(Status.Cancelled, error.Status);
                Assert.IsFalse(Directory.Exists(failed));
            }
            finally
            {
                Directory.Delete(scratch, true);
            }
        }

        [Test]
        public void AMissingFolderRaisesTheLibrarysMessage()
        {
            var error = Assert.Throws<MicroTextureException>(() => Capture.Open("/nonexistent/microtexture-capture"));
            Assert.AreEqual(Status.Io, error.Status);
            Assert.AreEqual("/nonexistent/microtexture-capture: capture folder not found", error.Message);
        }

        [Test]
        public void ACorruptManifestNamesTheField()
        {
            string folder = TestData.ScratchPath();
            Directory.CreateDirectory(folder);
            try
            {
                // The sample's manifest with one wrong field: fields are checked before images are read.
                File.WriteAllText(Path.Combine(folder, "capture.json"), File.ReadAllText(Path.Combine(Sample, "capture.json"))
                    .Replace("\"pixel_size_mm\": 0.015", "\"pixel_size_mm\": -2"));
                var error = Assert.Throws<MicroTextureException>(() => Capture.Open(folder));
                Assert.AreEqual(Status.Manifest, error.Status);
                StringAssert.Contains("field `pixel_size_mm`: expected a positive number in mm", error.Message);
            }
            finally
            {
                Directory.Delete(folder, true);
            }
        }

        [Test]
        public void MeshCountsAndExtentsFollowTheGrid()
        {
            using (var capture = Capture.Open(Sample))
            using (var reconstruction = capture.Reconstruct())
            {
                MeshData mesh = reconstruction.Texture.BuildMesh(new MeshOptions { Step = 4 });
                int w = reconstruction.Texture.Width, h = reconstruction.Texture.Height;
                int columns = (w - 1 + 3) / 4 + 1, rows = (h - 1 + 3) / 4 + 1;
                Assert.AreEqual(columns * rows, mesh.VertexCount);
                Assert.AreEqual(2 * (columns - 1) * (rows - 1), mesh.TriangleCount);
                Assert.AreEqual(mesh.VertexCount - 1, mesh.Triangles.Max());
                double halfWidthMm = (w / 2.0 - 0.5) * reconstruction.Texture.PixelSizeMm;
                float[] x = Enumerable.Range(0, mesh.VertexCount).Select(v => mesh.VerticesMm[3 * v]).ToArray();
                Assert.AreEqual(-halfWidthMm, x.Min(), 1e-6);
                Assert.AreEqual(halfWidthMm, x.Max(), 1e-6);
                // The scanner's pixels are square: the rows as far apart as the columns.
                Assert.AreEqual(reconstruction.Texture.PixelSizeMm, reconstruction.Texture.PixelSizeYMm);
                double halfHeightMm = (h / 2.0 - 0.5) * reconstruction.Texture.PixelSizeYMm;
                float[] y = Enumerable.Range(0, mesh.VertexCount).Select(v => mesh.VerticesMm[3 * v + 1]).ToArray();
                Assert.AreEqual(-halfHeightMm, y.Min(), 1e-6);
                Assert.AreEqual(halfHeightMm, y.Max(), 1e-6);
                Assert.AreEqual(3 * mesh.VertexCount, mesh.Colors.Length);
                Assert.IsTrue(mesh.Uvs.All(u => u > 0 && u < 1), "texel-centre UVs inside 0..1");
                Assert.Throws<MicroTextureException>(() => reconstruction.Texture.BuildMesh(new MeshOptions { ReliefExaggeration = 0 }));
            }
        }

        [Test]
        public void SolversAreNamedByTheLibraryAndAnUnknownNameIsRefused()
        {
            Assert.AreEqual("least-squares", Solvers.All[0].Name, "the baseline first");
            Assert.AreEqual(1, Solvers.All.Count(s => s.IsDefault), "one default");
            CollectionAssert.IsSubsetOf(new[] { "least-squares", "robust", "dichromatic", "auto" }, Solvers.All.Select(s => s.Name).ToArray());
            Assert.IsTrue(Solvers.All.All(s => s.Summary.Length > 0), "every solver summarised");
            using (var capture = Capture.Open(Sample))
            {
                using (var byDefault = capture.Reconstruct())
                using (var named = capture.Reconstruct(new ReconstructOptions { Solver = Solvers.Default }))
                using (var robust = capture.Reconstruct(new ReconstructOptions { Solver = "robust" }))
                {
                    // The default is the solver named default; robust differs from it somewhere.
                    CollectionAssert.AreEqual(byDefault.Texture.CopyNormals(), named.Texture.CopyNormals());
                    if (Solvers.Default != "robust")
                    {
                        CollectionAssert.AreNotEqual(byDefault.Texture.CopyNormals(), robust.Texture.CopyNormals());
                    }
                }
                var error = Assert.Throws<MicroTextureException>(() => capture.Reconstruct(new ReconstructOptions { Solver = "shiny" }));
                Assert.AreEqual(Status.InvalidArgument, error.Status);
                StringAssert.Contains("unknown solver `shiny`", error.Message);
            }
        }

        [Test]
        public void CancellingStopsBetweenStages()
        {
            using (var capture = Capture.Open(Sample))
            using (var cancel = new CancellationTokenSource())
            {
                var stages = new System.Collections.Generic.List<string>();
                var error = Assert.Throws<MicroTextureException>(() => capture.Reconstruct(null, (fraction, stage) =>
                {
                    stages.Add(stage);
                    cancel.Cancel();
                }, cancel.Token));
                Assert.AreEqual(Status.Cancelled, error.Status);
                CollectionAssert.AreEqual(new[] { "solve" }, stages);
            }
        }

        [Test]
        public void StatisticsDescribeTheHeightInMm()
        {
            using (var capture = Capture.Open(Sample))
            using (var reconstruction = capture.Reconstruct())
            {
                TextureStatistics stats = reconstruction.Texture.Statistics(TextureMap.HeightMm);
                float[] heights = reconstruction.Texture.CopyHeightMm();
                double mean = heights.Select(v => (double)v).Average();
                Assert.AreEqual(mean, stats.Mean, 1e-12);
                Assert.AreEqual(heights.Min(), stats.HistogramMin, 0.0);
                Assert.AreEqual((ulong)heights.Length, stats.Histogram.Aggregate(0UL, (a, b) => a + b));
                Assert.That(stats.EntropyBits, Is.InRange(0.0, 8.0));
            }
        }

        [Test]
        public void OutputsAreNotReplacedUnlessAsked()
        {
            string folder = TestData.ScratchPath();
            try
            {
                using (var capture = Capture.Open(Sample))
                using (var reconstruction = capture.Reconstruct())
                {
                    var coarse = new MeshOptions { Step = 8 };
                    reconstruction.WriteOutputs(folder, mesh: coarse);
                    Assert.IsTrue(File.Exists(Path.Combine(folder, "height.png")));
                    var error = Assert.Throws<MicroTextureException>(() => reconstruction.WriteOutputs(folder, mesh: coarse));
                    Assert.AreEqual(Status.OutputExists, error.Status);
                    reconstruction.WriteOutputs(folder, mesh: coarse, replace: true);
                }
            }
            finally
            {
                if (Directory.Exists(folder))
                {
                    Directory.Delete(folder, true);
                }
            }
        }

        [Test]
        public void OnlyTheMeshFilesAskedForAreWritten()
        {
            string folder = TestData.ScratchPath();
            try
            {
                using (var capture = Capture.Open(Sample))
                using (var reconstruction = capture.Reconstruct())
                {
                    var coarse = new MeshOptions { Step = 8 };
                    reconstruction.WriteOutputs(folder, mesh: coarse, meshes: MeshFormats.None);
                    string[] files = Directory.GetFiles(folder).Select(Path.GetFileName).ToArray();
                    Assert.IsFalse(files.Any(f => f.StartsWith("mesh.")), string.Join(" ", files));
                    CollectionAssert.IsSubsetOf(new[] { "height.tiff", "height.png", "normals.png", "albedo.png", "report.json" }, files);
                    string report = File.ReadAllText(Path.Combine(folder, "report.json"));
                    StringAssert.Contains("\"mesh\": null", report);
                    foreach (string file in files)
                    {
                        StringAssert.Contains("\"" + file + "\"", report, "report.json lists " + file);
                    }

                    // STL only replaces the set: the new mesh, no other.
                    reconstruction.WriteOutputs(folder, mesh: coarse, replace: true, meshes: MeshFormats.Parse("stl"));
                    files = Directory.GetFiles(folder).Select(Path.GetFileName).ToArray();
                    CollectionAssert.AreEqual(new[] { "mesh.stl" }, files.Where(f => f.StartsWith("mesh.")).ToArray());

                    // The command line's --outputs selection, narrowed by the mesh formats.
                    reconstruction.WriteOutputs(folder, mesh: coarse, replace: true, meshes: MeshFormats.Parse("obj"),
                        outputs: "height.tiff,meshes,-analysis");
                    files = Directory.GetFiles(folder).Select(Path.GetFileName).OrderBy(f => f, StringComparer.Ordinal).ToArray();
                    CollectionAssert.AreEqual(new[] { "height.tiff", "mesh.mtl", "mesh.obj", "report.json" }, files);
                    StringAssert.Contains("\"analysis\": null", File.ReadAllText(Path.Combine(folder, "report.json")));
                    var refused = Assert.Throws<MicroTextureException>(() =>
                        reconstruction.WriteOutputs(folder, replace: true, outputs: "maps,fbx"));
                    StringAssert.Contains("`options.outputs` `fbx` in `maps,fbx`", refused.Message);
                }
                Assert.AreEqual("obj,stl", MeshFormats.Parse("stl, obj").ToString());
                Assert.AreEqual("none", MeshFormats.Parse("none").ToString());
                Assert.AreEqual("obj,ply,stl", MeshFormats.All.ToString());
                var error = Assert.Throws<ArgumentException>(() => MeshFormats.Parse("obj,fbx"));
                StringAssert.StartsWith("`obj,fbx`: expected none or mesh formats among obj, ply, stl", error.Message);
            }
            finally
            {
                if (Directory.Exists(folder))
                {
                    Directory.Delete(folder, true);
                }
            }
        }

        [Test]
        public void DisposingFreesTheNativeMemory()
        {
            // Each round holds ~20 MB of native memory (images, maps, mesh): without the frees
            // 100 rounds would grow the process by 2 GB.
            long afterWarmUp = 0;
            for (int round = 0; round < 100; ++round)
            {
                using (var capture = Capture.Open(Sample))
                using (var reconstruction = capture.Reconstruct())
                {
                    reconstruction.Texture.BuildMesh(new MeshOptions { Step = 4 });
                }
                if (round == 4)
                {
                    afterWarmUp = TestData.ResidentBytes();
                }
            }
            long growth = TestData.ResidentBytes() - afterWarmUp;
            Assert.Less(growth, 40L << 20, "resident memory grew by " + (growth >> 20) + " MiB over 95 rounds");

            var disposed = Capture.Open(Sample);
            disposed.Dispose();
            Assert.Throws<ObjectDisposedException>(() => disposed.Reconstruct());
        }
    }
}
