// Remixing through the wrapper against the CLI's: `microtexture remix grow|match` (run by
// test-mono.sh on the CLI's reconstruction of the sample) and the wrapper's Texture.Grow / Match on
// that folder, read through mt_texture_open, give the same heights bit for bit; the results are
// Textures that analyse, write and read back like scans; misuse is named.
using System;
using System.IO;
using NUnit.Framework;

namespace MicroTexture.Native.Tests
{
    [TestFixture]
    public class RemixTests
    {
        private static Texture CliRemix(string name) => Texture.Open(Path.Combine(TestData.Remix, name));

        [TestCase(GrowMethod.RandomPhase, "random-phase")]
        [TestCase(GrowMethod.Quilting, "quilting")]
        [TestCase(GrowMethod.ByExample, "by-example")]
        public void GrowIsTheClisRemixGrow(GrowMethod method, string folder)
        {
            using (var source = Texture.Open(TestData.CliOutput))
            using (var grown = source.Grow(new GrowOptions { WidthMm = 6, HeightMm = 4.5, Method = method, Seed = 7 }))
            using (var cli = CliRemix(folder))
            {
                // 6 × 4.5 mm at the sample's 0.015 mm.
                Assert.AreEqual(400, grown.Width);
                Assert.AreEqual(300, grown.Height);
                Assert.AreEqual(source.PixelSizeMm, grown.PixelSizeMm);
                CollectionAssert.AreEqual(cli.CopyHeightMm(), grown.CopyHeightMm());
                using (var again = source.Grow(new GrowOptions { WidthMm = 6, HeightMm = 4.5, Method = method, Seed = 8 }))
                {
                    CollectionAssert.AreNotEqual(grown.CopyHeightMm(), again.CopyHeightMm(), "another seed");
                }
            }
        }

        [Test]
        public void MatchReachesTheTargetsAsTheCliDoes()
        {
            using (var source = Texture.Open(TestData.CliOutput))
            using (var matched = source.Match(new MatchTargets { SqUm = 5, Ssk = -0.3 }))
            using (var cli = CliRemix("match"))
            {
                CollectionAssert.AreEqual(cli.CopyHeightMm(), matched.CopyHeightMm());
                AnalysisParameters achieved = matched.Analyze();
                Assert.AreEqual(5.0, achieved["Sq_um"], 0.02 * 5.0);
                Assert.AreEqual(-0.3, achieved["Ssk"], 0.02 * 0.3);
            }
        }

        [Test]
        public void AReconstructionsTextureTilesBlendsAndWritesLikeAFolder()
        {
            string folder = TestData.ScratchPath();
            try
            {
                using (var capture = Capture.Open(TestData.Sample))
                using (var reconstruction = capture.Reconstruct())
                using (var preview = reconstruction.Texture.Downsample(4))
                using (var tile = preview.Tile(true, out double periodXMm, out double periodYMm))
                {
                    Assert.AreEqual(160, preview.Width);
                    Assert.AreEqual(4 * reconstruction.Texture.PixelSizeMm, preview.PixelSizeMm);
                    // The twill repeats along x: the tile holds whole periods of it.
                    Assert.Greater(periodXMm, 0.0);
                    double periods = tile.Width * tile.PixelSizeMm / periodXMm;
                    Assert.AreEqual(Math.Round(periods), periods, 0.5 * tile.PixelSizeMm / periodXMm);
                    var options = new BlendOptions { Method = BlendMethod.Histogram };
                    options.Attractors.Add(new Attractor(-1.0, 0.5, 1.5));
                    using (var blended = Texture.Blend(preview, tile, options, out BlendMethod used))
                    {
                        Assert.AreEqual(BlendMethod.Histogram, used);
                        blended.Write(folder, meshes: MeshFormats.None);
                        using (var readBack = Texture.Open(folder))
                        {
                            CollectionAssert.AreEqual(blended.CopyHeightMm(), readBack.CopyHeightMm());
                        }
                        Assert.IsFalse(File.Exists(Path.Combine(folder, "mesh.obj")));
                        StringAssert.Contains("\"method\": \"remix blend\"", File.ReadAllText(Path.Combine(folder, "report.json")));
                    }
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
        public void MisuseIsNamed()
        {
            using (var source = Texture.Open(TestData.CliOutput))
            {
                var error = Assert.Throws<MicroTextureException>(() => source.Grow(new GrowOptions { WidthMm = 0.05 }));
                Assert.AreEqual(Status.Parameter, error.Status);
                StringAssert.Contains("`options.width_mm` × `options.height_mm`", error.Message);
                error = Assert.Throws<MicroTextureException>(() => source.Grow(new GrowOptions { Method = (GrowMethod)9 }));
                Assert.AreEqual(Status.InvalidArgument, error.Status);
                var both = new BlendOptions { MaskPath = "/nonexistent/mask.png" };
                both.Attractors.Add(new Attractor(0, 0, 1));
                error = Assert.Throws<MicroTextureException>(() => Texture.Blend(source, source, both, out BlendMethod _));
                StringAssert.Contains("both given", error.Message);
                error = Assert.Throws<MicroTextureException>(() => source.Match(new MatchTargets { Stretch = 0 }));
                StringAssert.Contains("`targets.stretch`", error.Message);
                Assert.Throws<ArgumentOutOfRangeException>(() => source.Downsample(0));
                error = Assert.Throws<MicroTextureException>(() => Texture.Open("/nonexistent/texture"));
                Assert.AreEqual(Status.Io, error.Status);
            }
        }
    }
}
